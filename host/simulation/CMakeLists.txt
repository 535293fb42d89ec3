# semfuse_simulation: input with a known truth, for tests and benchmark tools
# (docs/design.md, "Tests and their CPU twins"): analytic scenes, the CPU
# RGB-D camera that renders them, the camera model and paths, and distances
# to a true surface mesh; semfuse synth's walk (host/synth, in semfuse_host)
# poses its camera with the same look_at. It needs Eigen and the C++ library
# only, so that the portable benchmarks (tools/CMakeLists.txt) link it
# without OpenCV or semfuse_host.
add_library(semfuse_simulation STATIC "${CMAKE_CURRENT_SOURCE_DIR}/analytic_scene.cpp"
            "${CMAKE_CURRENT_SOURCE_DIR}/camera.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/handheld_trajectory.cpp"
            "${CMAKE_CURRENT_SOURCE_DIR}/rgbd_renderer.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/mesh_distance.cpp")
target_include_directories(semfuse_simulation PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_simulation PUBLIC Eigen3::Eigen Threads::Threads)

# Rendered frames written as a scan folder semfuse reads: PNGs by OpenCV.
add_library(semfuse_simulation_scan_writer STATIC "${CMAKE_CURRENT_SOURCE_DIR}/rgbd_scan_writer.cpp")
target_link_libraries(semfuse_simulation_scan_writer PUBLIC semfuse_simulation PRIVATE semfuse_atomic_file
                      ${OpenCV_LIBS})
target_include_directories(semfuse_simulation_scan_writer SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
