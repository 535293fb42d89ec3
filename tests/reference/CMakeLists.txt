# semfuse_reference: plain CPU twins of every GPU stage, and the analytic
# scenes and renderer the tests and benchmark tools generate data with.
# Two parts of it are libraries of their own that need only the engine, so
# that the portable benchmarks (tools/CMakeLists.txt), built for GPU
# machines without the Debian packages, link no OpenCV: the CRF's twins, and
# the analytic scenes with their RGB-D renderer.
add_library(semfuse_crf_reference STATIC "${CMAKE_CURRENT_SOURCE_DIR}/crf_reference.cpp")
add_library(semfuse_scene_reference STATIC "${CMAKE_CURRENT_SOURCE_DIR}/analytic_scene.cpp"
            "${CMAKE_CURRENT_SOURCE_DIR}/rgbd_renderer.cpp")
foreach(lib semfuse_crf_reference semfuse_scene_reference)
  target_include_directories(${lib} PUBLIC "${PROJECT_SOURCE_DIR}")
  target_link_libraries(${lib} PUBLIC semfuse_engine)
endforeach()

file(GLOB reference_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(REMOVE_ITEM reference_sources "${CMAKE_CURRENT_SOURCE_DIR}/crf_reference.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/analytic_scene.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/rgbd_renderer.cpp")
add_library(semfuse_reference STATIC ${reference_sources})
target_include_directories(semfuse_reference PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_reference PUBLIC semfuse_engine semfuse_crf_reference semfuse_scene_reference
                      semfuse_atomic_file ${OpenCV_LIBS})
target_include_directories(semfuse_reference SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
