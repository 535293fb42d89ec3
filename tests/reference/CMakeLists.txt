# semfuse_reference: plain CPU twins of every GPU stage, needing only the
# engine, so that the portable CRF benchmark (tools/CMakeLists.txt), built for
# GPU machines without the Debian packages, links it without OpenCV. The
# scenes and frames the twins are run on come from host/simulation.
file(GLOB reference_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(semfuse_reference STATIC ${reference_sources})
target_include_directories(semfuse_reference PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_reference PUBLIC semfuse_engine)
