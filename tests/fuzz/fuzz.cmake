# The fuzz harnesses in the main build and in ctest (included by
# tests/CMakeLists.txt). The harnesses need clang with libFuzzer, the rest of
# semfuse builds with g++, so tests/fuzz is a project of its own that this
# build configures and builds in build/fuzz/ (an ExternalProject, rebuilt
# whenever the main build runs: a reader's change reaches its harness).
#
# ctest: fuzz.seeds makes the seed corpora from synthetic scans
# (tests/fuzz/make_seeds.py, into build/fuzz-seeds/), then each fuzz.<reader>
# runs its harness for SEMFUSE_FUZZ_SECONDS on those seeds and on the
# committed ones (tests/data/fuzz/<reader>/: small hand-made inputs and every
# finding's reproducer); any finding fails the entry. Without clang and
# libFuzzer the entries are skipped and say why. `make fuzz` runs them for
# longer (tests/fuzz/fuzz_all.sh).
set(SEMFUSE_FUZZ AUTO CACHE STRING
    "Build the fuzz harnesses (tests/fuzz): AUTO (when clang with libFuzzer is found), ON or OFF")
set_property(CACHE SEMFUSE_FUZZ PROPERTY STRINGS AUTO ON OFF)
set(SEMFUSE_FUZZ_CXX "" CACHE FILEPATH "clang++ for the fuzz harnesses (default: clang++-14, else clang++)")
set(SEMFUSE_FUZZ_SECONDS 4 CACHE STRING "Seconds each fuzz.* ctest entry fuzzes for")

set(fuzz_skip_reason "")
if(SEMFUSE_FUZZ STREQUAL "OFF")
  set(fuzz_skip_reason "the fuzz harnesses are off (SEMFUSE_FUZZ=OFF)")
else()
  if(NOT SEMFUSE_FUZZ_CXX)
    find_program(SEMFUSE_FUZZ_CLANG NAMES clang++-14 clang++)
    set(fuzz_cxx "${SEMFUSE_FUZZ_CLANG}")
  else()
    set(fuzz_cxx "${SEMFUSE_FUZZ_CXX}")
  endif()
  if(NOT fuzz_cxx)
    set(fuzz_skip_reason
        "no clang++ for the fuzz harnesses (scripts/install-deps.sh installs clang-14 and libclang-rt-14-dev)")
  else()
    # libFuzzer and the sanitizer runtimes come in libclang-rt-<version>-dev.
    set(fuzz_runtime_ok TRUE)
    foreach(runtime fuzzer asan ubsan_standalone)
      execute_process(COMMAND "${fuzz_cxx}" "-print-file-name=libclang_rt.${runtime}-${CMAKE_SYSTEM_PROCESSOR}.a"
                      OUTPUT_VARIABLE runtime_path OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
      if(NOT rc EQUAL 0 OR NOT IS_ABSOLUTE "${runtime_path}" OR NOT EXISTS "${runtime_path}")
        set(fuzz_runtime_ok FALSE)
      endif()
    endforeach()
    if(NOT fuzz_runtime_ok)
      set(fuzz_skip_reason "${fuzz_cxx} has no libFuzzer or sanitizer runtime (install libclang-rt-14-dev)")
    endif()
  endif()
  if(fuzz_skip_reason AND SEMFUSE_FUZZ STREQUAL "ON")
    message(FATAL_ERROR "SEMFUSE_FUZZ=ON, but ${fuzz_skip_reason}")
  endif()
endif()

file(GLOB fuzz_harness_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_*.cpp")
list(REMOVE_ITEM fuzz_harness_sources "${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_support.cpp")
set(fuzz_seeds_dir "${PROJECT_BINARY_DIR}/fuzz-seeds")

if(fuzz_skip_reason)
  message(STATUS "fuzz harnesses: skipped: ${fuzz_skip_reason}")
  foreach(src IN LISTS fuzz_harness_sources)
    get_filename_component(harness "${src}" NAME_WE)
    string(REGEX REPLACE "^fuzz_" "" reader "${harness}")
    add_test(NAME fuzz.${reader} COMMAND sh -c "echo 'skipped: ${fuzz_skip_reason}'; exit 77")
    set_tests_properties(fuzz.${reader} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 30)
  endforeach()
  return()
endif()

message(STATUS "fuzz harnesses: built with ${fuzz_cxx} in ${PROJECT_BINARY_DIR}/fuzz")
include(ExternalProject)
set(fuzz_cmake_args "-DCMAKE_CXX_COMPILER=${fuzz_cxx}")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  list(APPEND fuzz_cmake_args "-DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")
endif()
ExternalProject_Add(semfuse_fuzzers
  SOURCE_DIR "${PROJECT_SOURCE_DIR}/tests/fuzz"
  BINARY_DIR "${PROJECT_BINARY_DIR}/fuzz"
  PREFIX "${PROJECT_BINARY_DIR}/fuzz-project"
  CMAKE_ARGS ${fuzz_cmake_args}
  BUILD_ALWAYS TRUE
  INSTALL_COMMAND "")

add_test(NAME fuzz.seeds
         COMMAND ${python_command} "${PROJECT_SOURCE_DIR}/tests/fuzz/make_seeds.py" --semfuse $<TARGET_FILE:semfuse>
                 --analytic-scan $<TARGET_FILE:semfuse-make-analytic-scan> --source "${PROJECT_SOURCE_DIR}"
                 --out "${fuzz_seeds_dir}")
set_tests_properties(fuzz.seeds PROPERTIES FIXTURES_SETUP fuzz_seeds TIMEOUT 120 ENVIRONMENT "${test_env}"
                     SKIP_RETURN_CODE 77)
foreach(src IN LISTS fuzz_harness_sources)
  get_filename_component(harness "${src}" NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" reader "${harness}")
  add_test(NAME fuzz.${reader}
           COMMAND "${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzzer.sh" "${PROJECT_BINARY_DIR}/fuzz/${harness}"
                   ${SEMFUSE_FUZZ_SECONDS} "${PROJECT_BINARY_DIR}/fuzz-run/${reader}" "${fuzz_seeds_dir}/${reader}"
                   "${PROJECT_SOURCE_DIR}/tests/data/fuzz/${reader}")
  set_tests_properties(fuzz.${reader} PROPERTIES FIXTURES_REQUIRED fuzz_seeds TIMEOUT 120)
endforeach()
