# semfuse_engine: the GPU library. It knows Vulkan and nothing of files,
# formats or the command line.
file(GLOB_RECURSE engine_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(semfuse_engine STATIC ${engine_sources})
target_include_directories(semfuse_engine PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_engine PUBLIC Vulkan::Vulkan Threads::Threads Eigen3::Eigen
                      PRIVATE semfuse_shaders)
