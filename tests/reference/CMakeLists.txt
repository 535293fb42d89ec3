# semfuse_reference: plain CPU twins of every GPU stage, and the analytic
# scenes and renderer the tests and benchmark tools generate data with.
# The CRF's twins are a library of their own that needs only the engine, so
# that semfuse-crf-bench-portable (tools/CMakeLists.txt) links no OpenCV.
add_library(semfuse_crf_reference STATIC "${CMAKE_CURRENT_SOURCE_DIR}/crf_reference.cpp")
target_include_directories(semfuse_crf_reference PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_crf_reference PUBLIC semfuse_engine)

file(GLOB reference_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(REMOVE_ITEM reference_sources "${CMAKE_CURRENT_SOURCE_DIR}/crf_reference.cpp")
add_library(semfuse_reference STATIC ${reference_sources})
target_include_directories(semfuse_reference PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(semfuse_reference PUBLIC semfuse_engine semfuse_crf_reference ${OpenCV_LIBS})
target_include_directories(semfuse_reference SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
