# pybind11 extension module vo2sim._core; the pure-Python package is bindings/vo2sim.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.11 CONFIG REQUIRED)

pybind11_add_module(_core MODULE src/module.cpp src/muscle_bindings.cpp src/knee_bindings.cpp src/task_bindings.cpp src/energetics_bindings.cpp)
target_link_libraries(_core PRIVATE vo2sim::vo2sim)
# The public headers' field documentation, carried into the docstrings (one source:
# bindings/src/header_docs.py writes it, bindings.h's VO2SIM_DOC reads it).
file(GLOB VO2SIM_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/plugin/include/vo2sim/*.h)
set(VO2SIM_HEADER_DOCS ${CMAKE_CURRENT_BINARY_DIR}/generated/header_docs.h)
add_custom_command(OUTPUT ${VO2SIM_HEADER_DOCS}
  COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/src/header_docs.py --out ${VO2SIM_HEADER_DOCS}
          ${VO2SIM_PUBLIC_HEADERS}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/header_docs.py ${VO2SIM_PUBLIC_HEADERS}
  COMMENT "Carrying the public headers' field documentation into the bindings")
target_sources(_core PRIVATE ${VO2SIM_HEADER_DOCS})
target_include_directories(_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
if(VO2SIM_SANITIZE)
  target_compile_options(_core PRIVATE -O0)  # as the C++ tests (tests/cpp/CMakeLists.txt)
endif()
target_compile_definitions(_core PRIVATE VO2SIM_VERSION="${PROJECT_VERSION}")
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN" BUILD_WITH_INSTALL_RPATH OFF)
install(TARGETS _core LIBRARY DESTINATION vo2sim)
# The data files, so Python users can read and copy them.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION vo2sim/models
  FILES_MATCHING PATTERN "*.json" PATTERN "*.csv" PATTERN "*.md")
