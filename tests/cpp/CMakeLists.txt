find_package(GTest REQUIRED)
include(GoogleTest)

set(VO2SIM_CPP_TESTS
  test_data_files
  test_invalid_input
  test_muscle_spec_sanity_values
  test_lumped_vs_discrete
  test_energy_rates
  test_energy_balance
  test_reference_integration
  test_energetics_options
  test_recruitment_edges
  test_knee_model_files
  test_json_reader
  test_muscle_force
  test_knee_task
  test_knee_joint_dynamics
  test_effective_excitation
  test_energetics_models
  test_pulse_layout
  test_block_solver
  test_cvode_roots
  test_nested_arrowhead)
foreach(t IN LISTS VO2SIM_CPP_TESTS)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE vo2sim::vo2sim GTest::gtest GTest::gtest_main)
  # plugin/src too: some tests check internal numerics (e.g. the exponential integral).
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/plugin/src)
  target_compile_definitions(${t} PRIVATE VO2SIM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  if(t STREQUAL test_block_solver OR t STREQUAL test_nested_arrowhead)
    target_link_libraries(${t} PRIVATE Eigen3::Eigen)  # the internal solver's headers use Eigen
  endif()
  if(VO2SIM_SANITIZE)
    # Under the sanitizers (a CI job) the tests' own code is compiled unoptimized: it compiles in
    # about half the time, and the library, where the work is, keeps its optimization.
    target_compile_options(${t} PRIVATE -O0)
  endif()
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The installed CMake package works for a consumer: install into a scratch prefix, then build
# and run the example against it with find_package(vo2sim).
set(_prefix ${CMAKE_BINARY_DIR}/test-install)
add_test(NAME install_package
  COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${_prefix})
set_tests_properties(install_package PROPERTIES FIXTURES_SETUP installed)
add_test(NAME find_package_consumer
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR}/plugin/examples
          -DBUILD=${CMAKE_BINARY_DIR}/consumer -DPREFIX=${_prefix}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/BuildConsumer.cmake)
set_tests_properties(find_package_consumer PROPERTIES FIXTURES_REQUIRED installed TIMEOUT 600)
