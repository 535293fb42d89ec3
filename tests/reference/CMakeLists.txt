# semfuse_reference: plain CPU twins of every GPU stage, and the analytic
# scenes and renderer the tests and benchmark tools generate data with.
file(GLOB reference_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(semfuse_reference STATIC ${reference_sources})
target_include_directories(semfuse_reference PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_reference PUBLIC semfuse_engine ${OpenCV_LIBS})
target_include_directories(semfuse_reference SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
