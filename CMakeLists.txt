cmake_minimum_required(VERSION 3.20)
project(semfuse VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The binary lands at build/semfuse, as the README promises.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")

# GPU stages are compared bit-for-bit against CPU twins; fused multiply-add
# would make the CPU side round differently from the shader's plain mul/add.
add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers -ffp-contract=off)

find_package(Vulkan REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(ZLIB REQUIRED)
# CLI11 (header-only, Debian libcli11-dev) declares the command lines.
find_package(CLI11 2.1 CONFIG REQUIRED)
# minizip reads ScanNet's 2-D label archives (no CMake package on Debian).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET minizip)
# libdeflate inflates .sens depth frames, three times faster than zlib here.
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)

include(cmake/Shaders.cmake)
semfuse_add_shaders(semfuse_shaders "${PROJECT_SOURCE_DIR}/shaders")

add_subdirectory(engine)
add_subdirectory(host)
# The CPU twins of the GPU stages, for the tests and the CRF benchmark tool.
add_subdirectory(tests/reference)
add_subdirectory(tools)

option(SEMFUSE_BUILD_TESTS "Build the GoogleTest suite" ON)
if(SEMFUSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
