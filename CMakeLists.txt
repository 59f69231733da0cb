cmake_minimum_required(VERSION 3.18)
project(vo2sim VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Energetic muscle simulation: predicting metabolic energy and oxygen uptake")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Simbody's headers change the layout of State internals with NDEBUG (debug-only members in
# SimTKcommon/internal/StateImpl.h), so every file that includes them must agree with how the
# installed Simbody was compiled. Debian builds it without NDEBUG; a Release build that adds
# -DNDEBUG crashes inside realizeTopology. Match the installed library; keep Eigen's run-time
# checks off in optimized builds.
option(VO2SIM_SIMBODY_BUILT_WITH_NDEBUG "The installed Simbody was compiled with -DNDEBUG" OFF)
if(NOT VO2SIM_SIMBODY_BUILT_WITH_NDEBUG)
  foreach(config RELEASE RELWITHDEBINFO MINSIZEREL)
    string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_${config} "${CMAKE_CXX_FLAGS_${config}}")
  endforeach()
  add_compile_definitions($<$<NOT:$<CONFIG:Debug>>:EIGEN_NO_DEBUG>)
endif()

# A build under sanitizers, for CI (scripts/test_sanitizers.sh), not for use: every target is
# compiled and linked with them, and the first report ends the program
# (-fno-sanitize-recover), so a test that triggers one fails.
set(VO2SIM_SANITIZE "" CACHE STRING "Sanitizers to build with: a list of address and undefined (empty: none)")
if(VO2SIM_SANITIZE)
  foreach(s IN LISTS VO2SIM_SANITIZE)
    if(NOT s MATCHES "^(address|undefined)$")
      message(FATAL_ERROR "VO2SIM_SANITIZE: invalid sanitizer '${s}' (use address, undefined or both, separated by ';')")
    endif()
  endforeach()
  string(REPLACE ";" "," _vo2sim_sanitizers "${VO2SIM_SANITIZE}")
  add_compile_options(-fsanitize=${_vo2sim_sanitizers} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${_vo2sim_sanitizers})
endif()

option(VO2SIM_BUILD_TESTS "Build the C++ tests (ctest)" ON)
option(VO2SIM_BUILD_PYTHON "Build the pybind11 module" OFF)
option(VO2SIM_BUILD_EXAMPLES "Build the C++ examples" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Simbody REQUIRED)
# SUNDIALS 6 (Debian 12 ships 6.4.1): version 7 changed the context and error-handler APIs.
find_package(SUNDIALS 6...<7 REQUIRED COMPONENTS cvode)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_subdirectory(plugin)

if(VO2SIM_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

if(VO2SIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
