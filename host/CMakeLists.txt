# semfuse_host: scan sources, exporters, reports and the command line, on top
# of the engine. The semfuse binary is host/cli plus this library.
#
# Writing files atomically is a library of its own, needing only the C++
# library, so that the simulated scans' writer (host/simulation) uses it too.
add_library(semfuse_atomic_file STATIC "${CMAKE_CURRENT_SOURCE_DIR}/runtime/atomic_file.cpp")
target_include_directories(semfuse_atomic_file PUBLIC "${PROJECT_SOURCE_DIR}")

# Simulated input with a known truth, for tests and tools: libraries of their
# own, which the portable benchmarks link without this one (semfuse synth's
# camera path in host/synth aims its camera with their look_at).
add_subdirectory(simulation)

file(GLOB_RECURSE host_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(FILTER host_sources EXCLUDE REGEX ".*/cli/main\\.cpp$|.*/runtime/atomic_file\\.cpp$|.*/simulation/.*")
add_library(semfuse_host STATIC ${host_sources})
target_include_directories(semfuse_host PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_host PUBLIC semfuse_engine semfuse_atomic_file nlohmann_json::nlohmann_json
                      CLI11::CLI11 ${OpenCV_LIBS} ZLIB::ZLIB PkgConfig::MINIZIP PkgConfig::LIBDEFLATE)
target_link_libraries(semfuse_host PRIVATE semfuse_simulation)
target_include_directories(semfuse_host SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# Debian ships tinygltf as a shared library (libtinygltf.so, built with its
# stb image support), so no TINYGLTF_IMPLEMENTATION translation unit and no
# stb headers are needed here; the glTF code keeps it out of public headers.
find_package(TinyGLTF REQUIRED)
target_link_libraries(semfuse_host PRIVATE TinyGLTF::TinyGLTF)

add_executable(semfuse cli/main.cpp)
target_link_libraries(semfuse PRIVATE semfuse_host)

# The ONNX sidecar's script is found in the source tree this was built from
# (host/sidecar/sidecar_client.cpp), unless SEMFUSE_SIDECAR_SCRIPT says otherwise.
set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/sidecar/sidecar_client.cpp" PROPERTIES
                            COMPILE_DEFINITIONS "SEMFUSE_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
# class_scores.cpp's exponential loop only vectorises when GCC may assume
# floating-point operations do not trap (it then if-converts the clamp);
# results are unchanged, the loop takes 4 values at a time.
set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/segmenters/class_scores.cpp" PROPERTIES
                            COMPILE_OPTIONS "-fno-trapping-math")
