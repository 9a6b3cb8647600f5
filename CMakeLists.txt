cmake_minimum_required(VERSION 3.18)
project(prt_normalmap VERSION 0.1.0 LANGUAGES C CXX)

# Release unless told otherwise: the SH kernels, the LH update and the baker are useless at -O0.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PRT_BUILD_TESTS "Build the C++ unit tests (GoogleTest, run by ctest)" OFF)
option(PRT_BUILD_PYTHON "Build the pybind11 extension module" ON)
option(PRT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/fuzz-bundle.sh)" OFF)

if(PRT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(PRT_BUILD_PYTHON)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
else()
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter)  # runs the glad generator
endif()

add_subdirectory(runtime)
add_subdirectory(pipeline/raytrace)
add_subdirectory(pipeline/baker)
add_subdirectory(pipeline/ground_truth)

# cook-assets: every assets/scenes/*.toml into <build>/assets with the Python cooker
# (the interpreter this build was configured with, which has the prt package).
if(PRT_BUILD_PYTHON)
  include(cmake/PrtCookAssets.cmake)
  file(GLOB PRT_SCENES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/assets/scenes/*.toml")
  file(GLOB_RECURSE PRT_COOKER_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pipeline/prt/*.py")
  prt_cook_assets(TARGET cook-assets OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/assets"
                  COOKER "${Python_EXECUTABLE}" -m prt.cli.cook SCENES ${PRT_SCENES}
                  TOOL_DEPENDS ${PRT_COOKER_SOURCES} _baker _runtime)
endif()

if(PRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
