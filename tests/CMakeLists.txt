# GoogleTest suite. Every test_<name>.cpp becomes one executable; every test
# in it is a ctest entry with a TIMEOUT. GPU tests run on lavapipe, with the
# Khronos validation layer when it is installed (a validation message fails
# the test, see support/test_main.cpp).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(semfuse_test_support STATIC support/test_main.cpp support/gpu.cpp)
target_link_libraries(semfuse_test_support PUBLIC semfuse_engine GTest::gtest)

find_file(SEMFUSE_LAVAPIPE_ICD lvp_icd.x86_64.json lvp_icd.json
          PATHS /usr/share/vulkan/icd.d /etc/vulkan/icd.d NO_DEFAULT_PATH)
find_file(SEMFUSE_VALIDATION_LAYER VkLayer_khronos_validation.json
          PATHS /usr/share/vulkan/explicit_layer.d /etc/vulkan/explicit_layer.d NO_DEFAULT_PATH)
set(SEMFUSE_TEST_ON_LAVAPIPE ON CACHE BOOL "Run GPU tests on lavapipe even when a GPU is present")

set(test_env "SEMFUSE_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared" "LP_NUM_THREADS=2")
if(SEMFUSE_TEST_ON_LAVAPIPE AND SEMFUSE_LAVAPIPE_ICD)
  list(APPEND test_env "VK_DRIVER_FILES=${SEMFUSE_LAVAPIPE_ICD}" "VK_ICD_FILENAMES=${SEMFUSE_LAVAPIPE_ICD}")
endif()
if(SEMFUSE_VALIDATION_LAYER)
  list(APPEND test_env "SEMFUSE_VALIDATION=1")
  message(STATUS "semfuse tests run with the Khronos validation layer")
else()
  message(STATUS "semfuse tests run without the validation layer (install vulkan-validationlayers)")
endif()

# Per-file test timeouts in seconds; the default suits small lavapipe runs.
set(default_timeout 300)
set(timeout_test_hash_stress 600)
set(timeout_test_fusion_accuracy 900)

file(GLOB test_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
foreach(src IN LISTS test_sources)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} "${src}")
  target_link_libraries(${name} PRIVATE semfuse_test_support semfuse_reference semfuse_host)
  set(timeout ${default_timeout})
  if(DEFINED timeout_${name})
    set(timeout ${timeout_${name}})
  endif()
  # gtest_add_tests reads the TEST/TEST_F names from the source at configure
  # time, so the properties below are set with proper CMake lists.
  gtest_add_tests(TARGET ${name} SOURCES "${src}" TEST_LIST tests_of_${name})
  set_tests_properties(${tests_of_${name}} PROPERTIES TIMEOUT ${timeout} ENVIRONMENT "${test_env}")
endforeach()

# The command line: help, and one clear error line for bad input.
add_test(NAME cli.help COMMAND semfuse reconstruct --help)
set_tests_properties(cli.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse reconstruct" TIMEOUT 30)
add_test(NAME cli.missing_scan COMMAND semfuse reconstruct /nonexistent/scan -o ${CMAKE_CURRENT_BINARY_DIR}/cli-out)
set_tests_properties(cli.missing_scan PROPERTIES WILL_FAIL TRUE TIMEOUT 30)
add_test(NAME cli.missing_scan_message COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct /nonexistent/scan -o x 2>&1; true")
set_tests_properties(cli.missing_scan_message PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/scan: no such file" TIMEOUT 30)
add_test(NAME cli.bad_option COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct x -o y --voxel-size 7 2>&1; true")
set_tests_properties(cli.bad_option PROPERTIES PASS_REGULAR_EXPRESSION "voxel size .* outside" TIMEOUT 30)

# semfuse info: help, and one error line (and a non-zero exit) for a missing scan.
add_test(NAME cli.info_help COMMAND semfuse info --help)
set_tests_properties(cli.info_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse info SCAN" TIMEOUT 30)
add_test(NAME cli.info_missing_scan COMMAND semfuse info /nonexistent/scan)
set_tests_properties(cli.info_missing_scan PROPERTIES WILL_FAIL TRUE TIMEOUT 30)
add_test(NAME cli.info_missing_scan_message
         COMMAND sh -c "$<TARGET_FILE:semfuse> info /nonexistent/scan 2>&1 | awk 'END { print NR \": \" $0 }'")
set_tests_properties(cli.info_missing_scan_message PROPERTIES
                     PASS_REGULAR_EXPRESSION "^1: semfuse: /nonexistent/scan: no such file or folder" TIMEOUT 30)
add_test(NAME cli.usage_lists_info COMMAND semfuse --help)
set_tests_properties(cli.usage_lists_info PROPERTIES PASS_REGULAR_EXPRESSION "info SCAN" TIMEOUT 30)
