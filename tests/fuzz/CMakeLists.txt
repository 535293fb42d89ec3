# semfuse's readers under libFuzzer (clang, -fsanitize=fuzzer,address,undefined).
#
# A project of its own, built with clang by the main build (fuzz.cmake here
# adds it as an ExternalProject in build/fuzz/) while everything else is built
# with g++: only the readers' sources and what they need are compiled here,
# all instrumented, and each fuzz_<reader>.cpp becomes one harness. None of
# them touches Vulkan, so the engine is not built: the few engine headers the
# readers use (camera, mesh, stopwatch) are header-only.
cmake_minimum_required(VERSION 3.20)
project(semfuse_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")
get_filename_component(semfuse_root "${PROJECT_SOURCE_DIR}/../.." ABSOLUTE)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()

# -O1 -g as libFuzzer's documentation advises: fast enough, and stack traces
# that name lines. Every UBSan report aborts (a finding, not a warning), and
# libstdc++'s own checks (operator[] out of range, front() of an empty
# vector) abort too. The readers' sources are instrumented for coverage
# (fuzzer-no-link); the harnesses link libFuzzer's main.
set(sanitizers address,undefined)
add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,${sanitizers}
                    -fno-sanitize-recover=all -D_GLIBCXX_ASSERTIONS -ffp-contract=off)
# libFuzzer's convention: a reader may skip checksums no mutation gets right
# (host/scan/gray_png.cpp does).
add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
add_link_options(-fsanitize=${sanitizers})

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(ZLIB REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET minizip)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)

# The readers and the host sources they call, nothing else. A reader that
# comes to need another host source fails to link here: add it to the list.
set(reader_sources
    host/io/gltf_reader.cpp host/io/ply_mesh_reader.cpp host/io/vertex_labels.cpp
    host/runtime/atomic_file.cpp host/runtime/mapped_file.cpp
    host/scan/camera_checks.cpp host/scan/camera_files.cpp host/scan/class_names.cpp host/scan/frame_folder_source.cpp host/scan/frame_number.cpp
    host/scan/gray_png.cpp
    host/scan/image_signature.cpp host/scan/message_text.cpp
    host/scan/ply_reader.cpp host/scan/scannet_annotations.cpp host/scan/scannet_label_map.cpp
    host/scan/sens_file.cpp host/scan/zip_archive.cpp
    host/segmenters/model_contract.cpp host/segmenters/npy_file.cpp
    host/semantics/class_set.cpp host/semantics/depth_weight_file.cpp host/semantics/reliability.cpp
    host/sidecar/protocol.cpp)
list(TRANSFORM reader_sources PREPEND "${semfuse_root}/")
add_library(semfuse_fuzz_readers STATIC ${reader_sources} fuzz_support.cpp)
target_include_directories(semfuse_fuzz_readers PUBLIC "${semfuse_root}" "${PROJECT_SOURCE_DIR}")
target_include_directories(semfuse_fuzz_readers SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(semfuse_fuzz_readers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS}
                      ZLIB::ZLIB PkgConfig::MINIZIP PkgConfig::LIBDEFLATE TinyGLTF::TinyGLTF Threads::Threads)

file(GLOB harness_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/fuzz_*.cpp")
list(REMOVE_ITEM harness_sources "${PROJECT_SOURCE_DIR}/fuzz_support.cpp")
foreach(src IN LISTS harness_sources)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} "${src}")
  target_link_libraries(${name} PRIVATE semfuse_fuzz_readers)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
