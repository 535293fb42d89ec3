# Separate programs: benchmark helpers and sequence generators. Each folder
# with a main.cpp becomes build/<folder-name>, linked with the host library,
# the CPU twins (tests/reference) and the simulated input (host/simulation).
file(GLOB tool_mains CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*/main.cpp")
foreach(main IN LISTS tool_mains)
  get_filename_component(dir "${main}" DIRECTORY)
  get_filename_component(name "${dir}" NAME)
  file(GLOB tool_sources CONFIGURE_DEPENDS "${dir}/*.cpp")
  add_executable(semfuse-${name} ${tool_sources})
  target_link_libraries(semfuse-${name} PRIVATE semfuse_host semfuse_reference semfuse_simulation
                        semfuse_simulation_scan_writer)
endforeach()

# semfuse-crf-bench again, needing nothing but the C library and the Vulkan
# loader at run time (the C++ runtime linked in, no host library, so no
# --input), for a machine with a GPU but none of the Debian packages:
# scripts/device-check.sh runs it there (`make device-check`).
add_executable(semfuse-crf-bench-portable crf-bench/main.cpp
               "${PROJECT_SOURCE_DIR}/host/runtime/memory_reuse.cpp")
target_compile_definitions(semfuse-crf-bench-portable PRIVATE SEMFUSE_CRF_BENCH_PORTABLE=1)
target_link_libraries(semfuse-crf-bench-portable PRIVATE semfuse_reference nlohmann_json::nlohmann_json
                      -static-libstdc++ -static-libgcc)

# TSDF fusion and meshing on frames rendered in memory, needing only the C
# library and the Vulkan loader, like the CRF one above (no main.cpp, so the
# loop at the top does not build it a second time against the host library).
add_executable(semfuse-fusion-bench fusion-bench/fusion_bench.cpp
               "${PROJECT_SOURCE_DIR}/host/runtime/memory_reuse.cpp")
target_link_libraries(semfuse-fusion-bench PRIVATE semfuse_engine semfuse_simulation nlohmann_json::nlohmann_json
                      -static-libstdc++ -static-libgcc)
