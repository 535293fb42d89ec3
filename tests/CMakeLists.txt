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
  target_link_libraries(${name} PRIVATE semfuse_test_support semfuse_reference semfuse_simulation
                        semfuse_simulation_scan_writer semfuse_host)
  set(timeout ${default_timeout})
  if(DEFINED timeout_${name})
    set(timeout ${timeout_${name}})
  endif()
  # gtest_add_tests reads the TEST/TEST_F names from the source at configure
  # time, so the properties below are set with proper CMake lists.
  gtest_add_tests(TARGET ${name} SOURCES "${src}" TEST_LIST tests_of_${name})
  list(APPEND gtest_entries ${tests_of_${name}})
  # A test that calls GTEST_SKIP (say, ../shared absent) is reported as
  # skipped, not passed.
  set_tests_properties(${tests_of_${name}} PROPERTIES TIMEOUT ${timeout} ENVIRONMENT "${test_env}"
                       SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\] 1 test")
endforeach()

# The pass declarations' check reflects the shaders' SPIR-V with spirv-cross
# (Debian libspirv-cross-c-shared-dev ships its C++ libraries).
find_path(SPIRV_CROSS_INCLUDE spirv_cross/spirv_cross.hpp REQUIRED)
find_library(SPIRV_CROSS_CORE spirv-cross-core REQUIRED)
target_include_directories(test_pass_declarations SYSTEM PRIVATE "${SPIRV_CROSS_INCLUDE}")
target_link_libraries(test_pass_declarations PRIVATE "${SPIRV_CROSS_CORE}")

# The GPU suites once more with device memory left unmapped, as on a discrete
# GPU: every upload and readback goes through its staging path, which
# lavapipe (whose memory is all host-visible) would otherwise never run.
foreach(name test_vk_smoke test_hash_stress test_tsdf_fusion test_fusion_accuracy test_semantic_fusion
             test_marching_cubes test_crf test_renderer test_scan_reconstruct test_memory_budget)
  add_test(NAME ${name}.unmapped_device_memory COMMAND ${name} --gtest_brief=1)
  list(APPEND gtest_entries ${name}.unmapped_device_memory)
  set(timeout ${default_timeout})
  if(DEFINED timeout_${name})
    set(timeout ${timeout_${name}})
  endif()
  set_tests_properties(${name}.unmapped_device_memory PROPERTIES TIMEOUT ${timeout}
                       ENVIRONMENT "${test_env};SEMFUSE_UNMAPPED_DEVICE_MEMORY=1")
endforeach()

# The command line: help, and one clear error line for bad input.
add_test(NAME cli.help COMMAND semfuse reconstruct --help)
set_tests_properties(cli.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse reconstruct" TIMEOUT 30)
add_test(NAME cli.missing_scan COMMAND semfuse reconstruct /nonexistent/scan -o ${CMAKE_CURRENT_BINARY_DIR}/cli-out)
set_tests_properties(cli.missing_scan PROPERTIES WILL_FAIL TRUE TIMEOUT 30)
add_test(NAME cli.missing_scan_message COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct /nonexistent/scan -o x 2>&1; true")
set_tests_properties(cli.missing_scan_message PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/scan: no such file" TIMEOUT 30)
add_test(NAME cli.bad_option COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct x -o y --voxel-size 7 2>&1; echo exit=$?")
set_tests_properties(cli.bad_option PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse reconstruct: --voxel-size: 7 not in range 0\\.005 \\.\\. 0\\.1 \\(see --help\\)\nexit=2")
# Every command's --help is generated from its declarations: the usage line,
# then (among the rest) an option with its range or default; exit status 0.
foreach(entry "info|--json +print the same as one JSON object"
              "reconstruct|--voxel-size M +voxel edge in metres \\(0\\.005 \\.\\. 0\\.1; default 0\\.02\\)"
              "synth|--jpeg-quality Q +colour JPEG quality \\(1 \\.\\. 100; default 90\\)"
              "render-labels|--every K +render every K-th frame \\(1 \\.\\. 1000000; default 10\\)"
              "fit-depth-weight|--semantics SPEC +the 2D source \\(as for reconstruct\\) \\(required\\)"
              "eval|--max-distance M +label transfer bound in metres \\(\\(0, 10\\]; default 0\\.05\\)"
              "crf|-o, --output OUT +output folder, created if needed; not IN \\(required\\)")
  string(FIND "${entry}" "|" bar)
  string(SUBSTRING "${entry}" 0 ${bar} command)
  math(EXPR bar "${bar} + 1")
  string(SUBSTRING "${entry}" ${bar} -1 option)
  add_test(NAME cli.help_generated_${command} COMMAND sh -c "$<TARGET_FILE:semfuse> ${command} --help; echo exit=$?")
  set_tests_properties(cli.help_generated_${command} PROPERTIES TIMEOUT 30
                       PASS_REGULAR_EXPRESSION "^usage: semfuse ${command} .*\n  ${option}\n(.*\n)?exit=0")
endforeach()
# A usage error is one line naming the command and the option, and exit
# status 2: a value out of range, not a number, a whole number written as
# a real one (1e20 used to become 0), a negative count (used to wrap to
# 4294967295), an unknown option, a missing required one, an unknown command.
# The decode thread counts of issue 21 (-1, 1e12, 100000 and 50000 aborted
# in std::terminate, 30000 did not return) are each refused so.
foreach(entry "range|reconstruct x -o y --voxel-size 0.5|semfuse reconstruct: --voxel-size: 0\\.5 not in range 0\\.005 \\.\\. 0\\.1"
              "number|synth --out x --seed abc|semfuse synth: --seed: 'abc' is not a whole number"
              "real|reconstruct x -o y --gc-every 1e20|semfuse reconstruct: --gc-every: '1e20' is not a whole number"
              "gc_negative|reconstruct x -o y --gc-every -1|semfuse reconstruct: --gc-every: -1 not in range 0 \\.\\. 1000000"
              "negative|reconstruct x -o y --decode-threads -1|semfuse reconstruct: --decode-threads: -1 not in range 0 \\.\\. 64"
              "threads_real|reconstruct x -o y --decode-threads 1e12|semfuse reconstruct: --decode-threads: '1e12' is not a whole number"
              "threads_100000|reconstruct x -o y --decode-threads 100000|semfuse reconstruct: --decode-threads: 100000 not in range 0 \\.\\. 64"
              "threads_50000|reconstruct x -o y --decode-threads 50000|semfuse reconstruct: --decode-threads: 50000 not in range 0 \\.\\. 64"
              "threads_30000|reconstruct x -o y --decode-threads 30000|semfuse reconstruct: --decode-threads: 30000 not in range 0 \\.\\. 64"
              "unknown|eval x --gt y --bogus 3|semfuse eval: The following arguments were not expected: 3 --bogus"
              "required|reconstruct x|semfuse reconstruct: --output is required"
              "command|reconstrukt x|semfuse: unknown command 'reconstrukt'")
  string(REGEX MATCH "^([^|]*)\\|([^|]*)\\|(.*)$" entry "${entry}")
  set(name "${CMAKE_MATCH_1}")
  set(arguments "${CMAKE_MATCH_2}")
  set(message "${CMAKE_MATCH_3}")
  add_test(NAME cli.usage_error_${name} COMMAND sh -c "$<TARGET_FILE:semfuse> ${arguments} 2>&1; echo exit=$?")
  set_tests_properties(cli.usage_error_${name} PROPERTIES TIMEOUT 30
                       PASS_REGULAR_EXPRESSION "^${message} \\(see --help\\)\nexit=2")
endforeach()

# Exports read by other programs: the Khronos glTF-Validator (node,
# tools/gltf-validator, installed by scripts/install-deps.sh) and Open3D
# (Debian python3-open3d for /usr/bin/python3). A tiny synthetic scan goes
# through the semfuse CLI once (fixtures), semfuse_gltf_samples writes the
# glTF cases a reconstruction does not produce, and each check reads those
# files. A check whose program is missing exits 77 and is reported SKIPPED,
# never passed.
set(export_dir "${CMAKE_CURRENT_BINARY_DIR}/export-check")
add_test(NAME export.make_scan
         COMMAND semfuse-make-analytic-scan --out "${export_dir}/scan" --frames 6 --size 160x120 --noise 1 --force --quiet)
set_tests_properties(export.make_scan PROPERTIES FIXTURES_SETUP export_scan TIMEOUT 60)
add_test(NAME export.reconstruct COMMAND semfuse reconstruct "${export_dir}/scan" -o "${export_dir}/out" --quiet)
set_tests_properties(export.reconstruct PROPERTIES FIXTURES_REQUIRED export_scan FIXTURES_SETUP export_mesh
                     TIMEOUT 120 ENVIRONMENT "${test_env}")
# A selection of no frames is one error naming the scan's frame count,
# exit 2, before any work (issue 21: 0 frames fused, exit 0).
foreach(entry "past_end|6:" "backwards|5:2")
  string(REGEX MATCH "^([^|]*)\\|(.*)$" entry "${entry}")
  set(frames "${CMAKE_MATCH_2}")
  add_test(NAME cli.frames_select_none_${CMAKE_MATCH_1}
           COMMAND sh -c "out=$($<TARGET_FILE:semfuse> reconstruct '${export_dir}/scan' -o '${export_dir}/none_${CMAKE_MATCH_1}' \
--frames ${frames} 2>&1); rc=$?; printf '%s\\n' \"$out\" | awk 'END { print NR \": \" $0 }'; echo exit=$rc")
  set_tests_properties(cli.frames_select_none_${CMAKE_MATCH_1} PROPERTIES FIXTURES_REQUIRED export_scan TIMEOUT 60
                       PASS_REGULAR_EXPRESSION "^1: semfuse reconstruct: --frames '${frames}' selects none of the scan's 6 frames \\(positions 0 \\.\\. 5\\) \\(see --help\\)\nexit=2")
endforeach()
add_executable(semfuse_gltf_samples tools/gltf_samples.cpp)
target_link_libraries(semfuse_gltf_samples PRIVATE semfuse_host)
add_test(NAME export.gltf_samples COMMAND semfuse_gltf_samples "${export_dir}/samples")
set_tests_properties(export.gltf_samples PROPERTIES FIXTURES_SETUP export_samples TIMEOUT 30)

find_program(SEMFUSE_NODE node)
set(validate_mjs "${PROJECT_SOURCE_DIR}/tools/gltf-validator/validate.mjs")
if(SEMFUSE_NODE)
  set(node_command "${SEMFUSE_NODE}" "${validate_mjs}")
else()
  set(node_command sh -c "echo 'node not found: skipped' && exit 77" validate)
endif()
add_test(NAME gltf.validator
         COMMAND ${node_command} "${export_dir}/out/mesh.glb" "${export_dir}/samples/empty.glb"
                 "${export_dir}/samples/repaired.glb" "${export_dir}/samples/classes.glb"
                 "${export_dir}/samples/labelled/mesh.glb" "${export_dir}/samples/labelled-rgb.glb"
                 "${export_dir}/samples/labelled-empty.glb")
set_tests_properties(gltf.validator PROPERTIES FIXTURES_REQUIRED "export_mesh;export_samples"
                     SKIP_RETURN_CODE 77 TIMEOUT 60)
# The harness itself: a file with non-unit normals (written by GltfBuilder,
# which leaves repair to write_glb) must make the validator fail.
add_test(NAME gltf.validator_reports_errors COMMAND ${node_command} "${export_dir}/samples/non-unit-normals.glb")
set_tests_properties(gltf.validator_reports_errors PROPERTIES FIXTURES_REQUIRED export_samples
                     SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "error ACCESSOR_VECTOR3_NON_UNIT" TIMEOUT 60)

find_program(SEMFUSE_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SEMFUSE_SYSTEM_PYTHON)
  set(python_command "${SEMFUSE_SYSTEM_PYTHON}")
else()
  set(python_command sh -c "echo '/usr/bin/python3 not found: skipped' && exit 77" check)
endif()
add_test(NAME ply.open3d
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_ply_open3d.py"
                 "${export_dir}/out/mesh.ply" "${export_dir}/out/report.json")
set_tests_properties(ply.open3d PROPERTIES FIXTURES_REQUIRED export_mesh SKIP_RETURN_CODE 77 TIMEOUT 60)
# --export-probs: numpy loads the labelled sample's mesh.probs.npy (float32
# and float16) with the dtype and shape its JSON gives, the rows' argmax is
# the label mesh.ply stores, and float16 rounds as numpy rounds. Skipped
# (exit 77) without numpy.
add_test(NAME probs.numpy
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_probs_numpy.py"
                 "${export_dir}/samples/labelled" "${export_dir}/samples/labelled-f16")
set_tests_properties(probs.numpy PROPERTIES FIXTURES_REQUIRED export_samples SKIP_RETURN_CODE 77 TIMEOUT 60)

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

# semfuse synth: help, one clear error for bad options, and Ctrl-C leaving
# nothing behind (SIGINT after the first frames; exit 130, no scene folder).
add_test(NAME cli.synth_help COMMAND semfuse synth --help)
set_tests_properties(cli.synth_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse synth --out DIR" TIMEOUT 30)
add_test(NAME cli.synth_bad_size COMMAND sh -c "$<TARGET_FILE:semfuse> synth --out x --size 64by48 2>&1; echo exit=$?")
set_tests_properties(cli.synth_bad_size PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse synth: --size: expects WxH, e.g. 640x480, not '64by48' \\(see --help\\)\nexit=2")
# ScanNet's sizes and length by default; --size (one camera) excludes the two cameras' sizes.
add_test(NAME cli.synth_scannet_defaults COMMAND semfuse synth --help)
set_tests_properties(cli.synth_scannet_defaults PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "default[ \n]+1500\\).*--depth-size WxH[^\n]*\n?[^\n]*default[ \n]+640x480\\).*--color-size WxH.*default[ \n]+1296x968\\)")
add_test(NAME cli.synth_size_excludes_camera_sizes
         COMMAND sh -c "$<TARGET_FILE:semfuse> synth --out x --size 64x48 --color-size 160x120 2>&1; echo exit=$?")
set_tests_properties(cli.synth_size_excludes_camera_sizes PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse synth: --(size|color-size) excludes --(size|color-size) \\(see --help\\)\nexit=2")
add_test(NAME cli.synth_needs_out COMMAND semfuse synth --frames 3)
set_tests_properties(cli.synth_needs_out PROPERTIES WILL_FAIL TRUE TIMEOUT 30)
set(synth_interrupt_dir "${CMAKE_CURRENT_BINARY_DIR}/synth-interrupt")
add_test(NAME cli.synth_interrupt
         COMMAND sh -c "rm -rf '${synth_interrupt_dir}' && \
$<TARGET_FILE:semfuse> synth --out '${synth_interrupt_dir}' --frames 2000 --size 160x120 --quiet & pid=$!; \
sleep 3; kill -INT $pid; wait $pid; rc=$?; \
echo exit=$rc; ls -A '${synth_interrupt_dir}' 2>/dev/null | wc -l | sed 's/^/left=/'")
set_tests_properties(cli.synth_interrupt PROPERTIES PASS_REGULAR_EXPRESSION "exit=130[^0-9]*left=0" TIMEOUT 60
                     ENVIRONMENT "${test_env}")

# semfuse reconstruct: Ctrl-C mid-scan exits 130 and writes no output file.
set(reconstruct_interrupt_dir "${CMAKE_CURRENT_BINARY_DIR}/reconstruct-interrupt")
add_test(NAME cli.reconstruct_interrupt_scan
         COMMAND semfuse-make-analytic-scan --out "${reconstruct_interrupt_dir}/scan" --frames 150 --size 320x240
                 --noise 1 --force --quiet)
set_tests_properties(cli.reconstruct_interrupt_scan PROPERTIES FIXTURES_SETUP interrupt_scan TIMEOUT 120)
add_test(NAME cli.reconstruct_interrupt
         COMMAND sh -c "rm -rf '${reconstruct_interrupt_dir}/out' && \
$<TARGET_FILE:semfuse> reconstruct '${reconstruct_interrupt_dir}/scan' -o '${reconstruct_interrupt_dir}/out' \
--decode-threads 0 --quiet & pid=$!; sleep 1.5; kill -INT $pid; wait $pid; rc=$?; \
echo exit=$rc; ls -A '${reconstruct_interrupt_dir}/out' 2>/dev/null | wc -l | sed 's/^/left=/'")
set_tests_properties(cli.reconstruct_interrupt PROPERTIES FIXTURES_REQUIRED interrupt_scan
                     PASS_REGULAR_EXPRESSION "exit=130[^0-9]*left=0" TIMEOUT 120 ENVIRONMENT "${test_env}")

# Output folders published whole or not at all (host/runtime/output_folder.h),
# through the CLI on a 12-frame 80x60 synthetic scan: one folder, one run at
# a time; a run removes what an earlier one wrote and it does not; a bad OUT
# is refused before any work; a failure (a full disk too) or a second
# Ctrl-C while writing leaves OUT as it was, one during publishing leaves it
# whole. tests/scripts/check_output_folder.sh describes each case. The
# interrupt_on_rename library, preloaded, sends the two Ctrl-Cs right after
# a given rename.
add_library(semfuse_interrupt_on_rename SHARED tools/interrupt_on_rename.cpp)
target_link_libraries(semfuse_interrupt_on_rename PRIVATE ${CMAKE_DL_LIBS})
set(publish_dir "${CMAKE_CURRENT_BINARY_DIR}/publish")
add_test(NAME publish.make_scan
         COMMAND semfuse synth --out "${publish_dir}" --frames 12 --size 80x60 --force --quiet)
set_tests_properties(publish.make_scan PROPERTIES FIXTURES_SETUP publish_scan TIMEOUT 60 ENVIRONMENT "${test_env}")
foreach(case locked concurrent stale late_failure disk_full file_size_limit read_only crf_checks_first
             double_interrupt render_labels_stale)
  add_test(NAME publish.${case}
           COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_output_folder.sh" ${case} $<TARGET_FILE:semfuse>
                   "${publish_dir}/scene0000_00" "${publish_dir}/${case}" $<TARGET_FILE:semfuse_interrupt_on_rename>)
  set_tests_properties(publish.${case} PROPERTIES FIXTURES_REQUIRED publish_scan TIMEOUT 120
                       ENVIRONMENT "${test_env}" SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "ok ${case}")
endforeach()

# semfuse eval: help, one clear error (and a non-zero exit) for a missing
# prediction, a PLY without labels and a scan without ground truth, and a
# synthetic scan's ground-truth labels scored against themselves (mIoU 1).
add_test(NAME cli.eval_help COMMAND semfuse eval --help)
set_tests_properties(cli.eval_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse eval OUT --gt SCAN" TIMEOUT 30)
add_test(NAME cli.usage_lists_eval COMMAND semfuse --help)
set_tests_properties(cli.usage_lists_eval PROPERTIES PASS_REGULAR_EXPRESSION "eval OUT --gt SCAN" TIMEOUT 30)
add_test(NAME cli.eval_needs_gt COMMAND semfuse eval /nonexistent/out)
set_tests_properties(cli.eval_needs_gt PROPERTIES WILL_FAIL TRUE TIMEOUT 30)
add_test(NAME cli.eval_missing_prediction COMMAND semfuse eval /nonexistent/out --gt /nonexistent/scan)
set_tests_properties(cli.eval_missing_prediction PROPERTIES WILL_FAIL TRUE TIMEOUT 30)
add_test(NAME cli.eval_missing_prediction_message
         COMMAND sh -c "$<TARGET_FILE:semfuse> eval /nonexistent/out --gt /nonexistent/scan 2>&1 | awk 'END { print NR \": \" $0 }'")
set_tests_properties(cli.eval_missing_prediction_message PROPERTIES
                     PASS_REGULAR_EXPRESSION "^1: semfuse: /nonexistent/out/mesh.ply: no such file" TIMEOUT 30)
set(eval_dir "${CMAKE_CURRENT_BINARY_DIR}/eval-check")
add_test(NAME eval.make_scan
         COMMAND semfuse synth --out "${eval_dir}" --frames 20 --frame-step 75 --size 160x120 --seed 3 --force --quiet)
set_tests_properties(eval.make_scan PROPERTIES FIXTURES_SETUP eval_scan TIMEOUT 60 ENVIRONMENT "${test_env}")
set(eval_scene "${eval_dir}/scene0000_00")
add_test(NAME cli.eval_ground_truth_scores_one
         COMMAND semfuse eval "${eval_dir}/out" --gt "${eval_scene}"
                 --pred "${eval_scene}/scene0000_00_vh_clean_2.labels.ply")
set_tests_properties(cli.eval_ground_truth_scores_one PROPERTIES FIXTURES_REQUIRED eval_scan RESOURCE_LOCK eval_check_out TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "ScanNet benchmark: mIoU 1.000 over 20 classes")
add_test(NAME cli.eval_no_label
         COMMAND sh -c "$<TARGET_FILE:semfuse> eval '${eval_dir}/out' --gt '${eval_scene}' --pred '${eval_scene}/scene0000_00_vh_clean_2.ply' 2>&1; echo exit=$?")
set_tests_properties(cli.eval_no_label PROPERTIES FIXTURES_REQUIRED eval_scan RESOURCE_LOCK eval_check_out TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "vh_clean_2.ply: no vertex property 'label'[^\n]*\nexit=1")
add_test(NAME cli.eval_no_ground_truth
         COMMAND sh -c "mkdir -p '${eval_dir}/empty' && $<TARGET_FILE:semfuse> eval '${eval_dir}/out' --gt '${eval_dir}/empty' --pred '${eval_scene}/scene0000_00_vh_clean_2.labels.ply' 2>&1; echo exit=$?")
set_tests_properties(cli.eval_no_ground_truth PROPERTIES FIXTURES_REQUIRED eval_scan RESOURCE_LOCK eval_check_out TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "empty: no ground-truth mesh[^\n]*\nexit=1")
add_test(NAME cli.eval_bad_distance COMMAND sh -c "$<TARGET_FILE:semfuse> eval x --gt y --max-distance -1 2>&1; echo exit=$?")
set_tests_properties(cli.eval_bad_distance PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse eval: --max-distance: -1 not in range \\(0, 10\\] \\(see --help\\)\nexit=2")
# The benchmark file and IoUs against ScanNet's evaluate_semantic_label.py,
# transcribed to numpy (skipped without numpy for /usr/bin/python3).
add_test(NAME eval.scannet_script
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_eval_scannet.py"
                 $<TARGET_FILE:semfuse> "${eval_scene}" "${eval_dir}/script-check")
set_tests_properties(eval.scannet_script PROPERTIES FIXTURES_REQUIRED eval_scan SKIP_RETURN_CODE 77 TIMEOUT 60)

# Semantic reconstruction end to end through the CLI: a tiny synthetic scan
# (40 frames, every 30th of a 1,200-frame walk, so the whole room is seen),
# fused with its own 2D ground truth (`--semantics labels`, the upper bound),
# then scored by `semfuse eval`: on the voxels both cover (seed 002's
# protocol, independent of how much of the room 40 frames see) the fused
# labels must reproduce the ground truth they were built from, mIoU >= 0.8.
set(semantic_e2e_dir "${CMAKE_CURRENT_BINARY_DIR}/semantic-e2e")
add_test(NAME semantic.synth
         COMMAND semfuse synth --out "${semantic_e2e_dir}" --name scene0000_00 --frames 40 --frame-step 30 --size 320x240
                 --seed 3 --force --quiet)
set_tests_properties(semantic.synth PROPERTIES FIXTURES_SETUP semantic_scan TIMEOUT 120 ENVIRONMENT "${test_env}")
add_test(NAME semantic.reconstruct_labels
         COMMAND semfuse reconstruct "${semantic_e2e_dir}/scene0000_00" -o "${semantic_e2e_dir}/out"
                 --semantics labels --voxel-size 0.03 --export-probs --quiet)
set_tests_properties(semantic.reconstruct_labels PROPERTIES FIXTURES_REQUIRED semantic_scan
                     FIXTURES_SETUP semantic_mesh TIMEOUT 120 ENVIRONMENT "${test_env}")
add_test(NAME semantic.eval_labels
         COMMAND semfuse eval "${semantic_e2e_dir}/out" --gt "${semantic_e2e_dir}/scene0000_00")
set_tests_properties(semantic.eval_labels PROPERTIES FIXTURES_REQUIRED semantic_mesh RESOURCE_LOCK semantic_e2e_out TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "seed 002 voxels [^\n]* mIoU (0\\.[89]|1\\.0)")
add_test(NAME semantic.reconstruct_bad_spec
         COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct '${semantic_e2e_dir}/scene0000_00' -o '${semantic_e2e_dir}/bad' --semantics nonsense 2>&1; true")
set_tests_properties(semantic.reconstruct_bad_spec PROPERTIES FIXTURES_REQUIRED semantic_scan TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "semfuse reconstruct: .*nonsense")
# render-labels: the complete room's labelled mesh rendered into the scan's
# cameras reproduces the scan's own 2D labels, which are rendered from the
# complete room too (the ground-truth mesh holds only what the depth sensor
# observed, so it lacks surface beyond the fused depth range that label-filt
# shows); the fused mesh renders and scores next to its 2D input.
add_test(NAME semantic.render_labels_ground_truth
         COMMAND sh -c "mkdir -p '${semantic_e2e_dir}/gt' && \
cp '${semantic_e2e_dir}/scene0000_00/scene0000_00_complete.labels.ply' '${semantic_e2e_dir}/gt/mesh.ply' && \
$<TARGET_FILE:semfuse> render-labels '${semantic_e2e_dir}/gt' '${semantic_e2e_dir}/scene0000_00' \
-o '${semantic_e2e_dir}/gt-render' --every 5 --quiet")
set_tests_properties(semantic.render_labels_ground_truth PROPERTIES FIXTURES_REQUIRED semantic_scan TIMEOUT 120
                     ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "projected from 3D +(0\\.99[0-9]|1\\.000)")
add_test(NAME semantic.render_labels_fused
         COMMAND semfuse render-labels "${semantic_e2e_dir}/out" "${semantic_e2e_dir}/scene0000_00"
                 -o "${semantic_e2e_dir}/render" --every 5 --semantics simulated --quiet)
set_tests_properties(semantic.render_labels_fused PROPERTIES FIXTURES_REQUIRED semantic_mesh RESOURCE_LOCK semantic_e2e_out TIMEOUT 120
                     ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "projected from 3D .*raw 2D input")
add_test(NAME cli.render_labels_help COMMAND semfuse render-labels --help)
set_tests_properties(cli.render_labels_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse render-labels" TIMEOUT 30)
# fit-depth-weight: with the 2D ground truth as the source every depth bin
# is right, so the fitted curve is the constant 1.
add_test(NAME semantic.fit_depth_weight_labels
         COMMAND semfuse fit-depth-weight "${semantic_e2e_dir}/scene0000_00" --semantics labels --every 4
                 --json "${semantic_e2e_dir}/depth-weight.json" --quiet)
set_tests_properties(semantic.fit_depth_weight_labels PROPERTIES FIXTURES_REQUIRED semantic_scan TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "W\\^D coefficients \\(c0..c4, metres\\): (1|0\\.99999[0-9]*|1\\.0000[0-9]*),")
# reconstruct --depth-weight fit / FILE.json: the run's fit is
# fit-depth-weight's, a file's curve fuses the same mesh, errors name the file.
add_test(NAME semantic.depth_weight_fit
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_depth_weight.py" $<TARGET_FILE:semfuse>
                 "${semantic_e2e_dir}/scene0000_00" "${export_dir}/scan" "${semantic_e2e_dir}/depth-weight-check")
set_tests_properties(semantic.depth_weight_fit PROPERTIES FIXTURES_REQUIRED "semantic_scan;export_scan" TIMEOUT 180
                     ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "depth weight ok")
add_test(NAME cli.fit_depth_weight_needs_semantics COMMAND sh -c "$<TARGET_FILE:semfuse> fit-depth-weight x 2>&1; echo exit=$?")
set_tests_properties(cli.fit_depth_weight_needs_semantics PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse fit-depth-weight: --semantics is required \\(see --help\\)\nexit=2")

# The CRF through the CLI: reconstruct --crf on the semantic scan (simulated
# 2D input, so there is something to repair), the report's CRF section,
# `semfuse crf` on an --export-probs --color rgb folder (the same labels as
# reconstruct --crf, byte for byte: the CRF is deterministic), the CRF not
# lowering the voxel mIoU, and one clear error for each bad input.
set(crf_e2e_dir "${CMAKE_CURRENT_BINARY_DIR}/crf-e2e")
add_test(NAME crf.reconstruct
         COMMAND semfuse reconstruct "${semantic_e2e_dir}/scene0000_00" -o "${crf_e2e_dir}/fused"
                 --semantics simulated --voxel-size 0.08 --frames 0:40:2 --export-probs --color rgb --quiet)
set_tests_properties(crf.reconstruct PROPERTIES FIXTURES_REQUIRED semantic_scan FIXTURES_SETUP crf_fused
                     TIMEOUT 120 ENVIRONMENT "${test_env}")
add_test(NAME crf.reconstruct_crf
         COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct '${semantic_e2e_dir}/scene0000_00' -o '${crf_e2e_dir}/direct' \
--semantics simulated --voxel-size 0.08 --frames 0:40:2 --export-probs --color rgb --crf --quiet && \
python3 -c \"import json; r = json.load(open('${crf_e2e_dir}/direct/report.json'))['crf']; \
print('iterations', r['iterations'], 'lattice', r['lattice_points']['total'] > 0, 'ms', r['time_ms']['total'] > 0, \
'floor', r['floor_prior']['plane_found'])\"")
set_tests_properties(crf.reconstruct_crf PROPERTIES FIXTURES_REQUIRED semantic_scan FIXTURES_SETUP crf_direct
                     TIMEOUT 180 ENVIRONMENT "${test_env}"
                     PASS_REGULAR_EXPRESSION "iterations 5 lattice True ms True floor True")
# The same reconstruction with device memory unmapped (the discrete-GPU
# staging paths) writes the same mesh.glb and probabilities to the byte: the
# glb holds no timings, and no stage reads memory it did not upload.
add_test(NAME crf.unmapped_device_memory
         COMMAND sh -c "SEMFUSE_UNMAPPED_DEVICE_MEMORY=1 $<TARGET_FILE:semfuse> reconstruct '${semantic_e2e_dir}/scene0000_00' \
-o '${crf_e2e_dir}/unmapped' --semantics simulated --voxel-size 0.08 --frames 0:40:2 --export-probs --color rgb --crf --quiet && \
cmp '${crf_e2e_dir}/unmapped/mesh.glb' '${crf_e2e_dir}/direct/mesh.glb' && \
cmp '${crf_e2e_dir}/unmapped/mesh.probs.npy' '${crf_e2e_dir}/direct/mesh.probs.npy' && echo same-glb-and-probs")
set_tests_properties(crf.unmapped_device_memory PROPERTIES FIXTURES_REQUIRED "semantic_scan;crf_direct"
                     TIMEOUT 180 ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "same-glb-and-probs")
add_test(NAME crf.refine_folder
         COMMAND sh -c "$<TARGET_FILE:semfuse> crf '${crf_e2e_dir}/fused' -o '${crf_e2e_dir}/refined' --quiet && \
cmp '${crf_e2e_dir}/refined/mesh.probs.npy' '${crf_e2e_dir}/direct/mesh.probs.npy' && echo same-probs && \
python3 -c \"import json; m = json.load(open('${crf_e2e_dir}/refined/report.json'))['memory']; \
print('memory', m['peak_host_bytes'] > 0 and m['peak_device_bytes'] > 0)\"")
set_tests_properties(crf.refine_folder PROPERTIES FIXTURES_REQUIRED "crf_fused;crf_direct" FIXTURES_SETUP crf_refined
                     TIMEOUT 180 ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "same-probs[\r\n]+memory True")
add_test(NAME crf.not_worse
         COMMAND sh -c "$<TARGET_FILE:semfuse> eval '${crf_e2e_dir}/fused' --gt '${semantic_e2e_dir}/scene0000_00' --quiet && \
$<TARGET_FILE:semfuse> eval '${crf_e2e_dir}/refined' --gt '${semantic_e2e_dir}/scene0000_00' --quiet && \
python3 -c \"import json; a = json.load(open('${crf_e2e_dir}/fused/eval.json'))['voxel']['miou']; \
b = json.load(open('${crf_e2e_dir}/refined/eval.json'))['voxel']['miou']; print('voxel mIoU', a, '->', b, \
'not-worse' if b >= a - 1e-9 else 'worse')\"")
set_tests_properties(crf.not_worse PROPERTIES FIXTURES_REQUIRED crf_refined TIMEOUT 120 PASS_REGULAR_EXPRESSION "not-worse")
# The CRF benchmark on a real labelled mesh (--input): both mean fields run
# on the fused folder, each in both rounds, and agree on the labels. Its
# phase table has the five phases, each side's timed; the CPU's phases lie
# within its total and cover most of it, the GPU's stages within its total.
add_test(NAME crf.bench_input
         COMMAND sh -c "$<TARGET_FILE:semfuse-crf-bench> --input '${crf_e2e_dir}/fused' --iterations 2 | \
python3 -c \"import json, sys; r = json.loads(sys.stdin.read()); p = r['phases']; \
cpu = sum(v['cpu_ms'] for v in p.values()); gpu = sum(v['gpu_ms'] for v in p.values()); \
print('vertices', r['vertices'] > 0, 'same', r['same_label'] >= 0.99, \
'rounds', [sorted(t) for t in r['rounds']] == [['cpu_ms', 'gpu_ms']] * 2, \
'phases', sorted(p) == ['blur', 'build', 'slice', 'splat', 'update'] and \
all(v['cpu_ms'] > 0 and v['gpu_ms'] > 0 for v in p.values()) and \
0.5 * r['cpu_ms'] <= cpu <= r['cpu_ms'] and gpu <= r['gpu_ms'])\"")
set_tests_properties(crf.bench_input PROPERTIES FIXTURES_REQUIRED crf_fused TIMEOUT 120 ENVIRONMENT "${test_env}"
                     PASS_REGULAR_EXPRESSION "vertices True same True rounds True phases True")
# The portable benchmarks (scripts/device-check.sh, for a GPU machine
# without the Debian packages) need only the C library and the Vulkan
# loader, and run: the CRF's agrees with its CPU twin on the labels, the
# fusion one's mesh of a few frames lies within 0.5 voxel of the surface.
add_test(NAME crf.bench_portable
         COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_portable.sh" $<TARGET_FILE:semfuse-crf-bench-portable>
                 --vertices 5000 --iterations 1 --rounds 1)
set_tests_properties(crf.bench_portable PROPERTIES TIMEOUT 60 ENVIRONMENT "${test_env}"
                     PASS_REGULAR_EXPRESSION "libraries ok.*\"same_label\":(1|0\\.99)")
add_test(NAME fusion.bench_portable
         COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_portable.sh" $<TARGET_FILE:semfuse-fusion-bench>
                 --frames 8 --size 160x120 --rounds 1)
set_tests_properties(fusion.bench_portable PROPERTIES TIMEOUT 60 ENVIRONMENT "${test_env}"
                     PASS_REGULAR_EXPRESSION "libraries ok.*\"mean_distance_voxels\":0\\.[0-4][0-9e.-]*,.*\"vertices\":[1-9]")
# Ctrl-C between the CRF's steps (SIGINT once the first step is reported):
# `semfuse crf` and `reconstruct --crf` exit 130 and write nothing. A mesh
# of about 140k vertices, so that the CRF runs for a second or two. Each
# test has its own log, removed first: a stale line would send the signal
# before semfuse's handler is in place, and a background job of sh ignores
# SIGINT until then.
macro(crf_interrupt_wait log)
  set(crf_interrupt_wait "i=0; while [ $i -lt 600 ] && ! grep -q 'CRF 1/' '${log}' 2>/dev/null; do sleep 0.05; i=$((i+1)); done")
endmacro()
add_test(NAME crf.interrupt_input
         COMMAND semfuse reconstruct "${semantic_e2e_dir}/scene0000_00" -o "${crf_e2e_dir}/interrupt-input"
                 --semantics simulated --voxel-size 0.03 --frames 0:40:2 --export-probs --color rgb --quiet)
set_tests_properties(crf.interrupt_input PROPERTIES FIXTURES_REQUIRED semantic_scan FIXTURES_SETUP crf_interrupt_input
                     TIMEOUT 120 ENVIRONMENT "${test_env}")
crf_interrupt_wait("${crf_e2e_dir}/interrupt-crf.log")
add_test(NAME crf.interrupt
         COMMAND sh -c "rm -rf '${crf_e2e_dir}/interrupted' '${crf_e2e_dir}/interrupt-crf.log'; \
$<TARGET_FILE:semfuse> crf '${crf_e2e_dir}/interrupt-input' -o '${crf_e2e_dir}/interrupted' \
2> '${crf_e2e_dir}/interrupt-crf.log' & pid=$!; ${crf_interrupt_wait}; kill -INT $pid; wait $pid; echo exit=$?; \
ls -A '${crf_e2e_dir}/interrupted' 2>/dev/null | wc -l | sed 's/^/left=/'")
set_tests_properties(crf.interrupt PROPERTIES FIXTURES_REQUIRED crf_interrupt_input
                     PASS_REGULAR_EXPRESSION "exit=130[^0-9]*left=0" TIMEOUT 120 ENVIRONMENT "${test_env}")
crf_interrupt_wait("${crf_e2e_dir}/interrupt-reconstruct.log")
add_test(NAME crf.reconstruct_interrupt
         COMMAND sh -c "rm -rf '${crf_e2e_dir}/interrupted-reconstruct' '${crf_e2e_dir}/interrupt-reconstruct.log'; \
$<TARGET_FILE:semfuse> reconstruct '${semantic_e2e_dir}/scene0000_00' -o '${crf_e2e_dir}/interrupted-reconstruct' \
--semantics simulated --voxel-size 0.03 --frames 0:40:2 --crf 2> '${crf_e2e_dir}/interrupt-reconstruct.log' & \
pid=$!; ${crf_interrupt_wait}; kill -INT $pid; wait $pid; echo exit=$?; \
ls -A '${crf_e2e_dir}/interrupted-reconstruct' 2>/dev/null | wc -l | sed 's/^/left=/'")
set_tests_properties(crf.reconstruct_interrupt PROPERTIES FIXTURES_REQUIRED semantic_scan
                     PASS_REGULAR_EXPRESSION "exit=130[^0-9]*left=0" TIMEOUT 120 ENVIRONMENT "${test_env}")
add_test(NAME cli.crf_help COMMAND semfuse crf --help)
set_tests_properties(cli.crf_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: semfuse crf IN -o OUT" TIMEOUT 30)
add_test(NAME cli.crf_missing_input COMMAND sh -c "$<TARGET_FILE:semfuse> crf /nonexistent/out -o x 2>&1; echo exit=$?")
set_tests_properties(cli.crf_missing_input PROPERTIES TIMEOUT 30
                     PASS_REGULAR_EXPRESSION "/nonexistent/out: no such folder[^\n]*\nexit=1")
add_test(NAME cli.crf_needs_rgb
         COMMAND sh -c "$<TARGET_FILE:semfuse> crf '${semantic_e2e_dir}/out' -o '${crf_e2e_dir}/bad' 2>&1; echo exit=$?")
set_tests_properties(cli.crf_needs_rgb PROPERTIES FIXTURES_REQUIRED semantic_mesh RESOURCE_LOCK semantic_e2e_out TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "mesh.glb: its vertex colours are the classes palette[^\n]*--color rgb[^\n]*\nexit=1")
add_test(NAME cli.crf_bad_setting COMMAND sh -c "$<TARGET_FILE:semfuse> crf x -o y --crf-set w_z=3 2>&1; echo exit=$?")
set_tests_properties(cli.crf_bad_setting PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse crf: --crf-set: unknown name 'w_z' [^\n]*\nexit=2")
add_test(NAME cli.reconstruct_crf_needs_semantics COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct x -o y --crf 2>&1; echo exit=$?")
set_tests_properties(cli.reconstruct_crf_needs_semantics PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "^semfuse reconstruct: --crf requires --semantics \\(see --help\\)\nexit=2")

# The memory budget through the CLI (docs/design.md, "Memory budget"): an
# 8000x8000 label image refused from its header (it took 5.7 GB and 19 s),
# a budget too small for the frames in flight refused before the first
# frame, and the CRF's host arrays, then its device buffers, refused past
# --max-memory; each one line and exit 1.
set(memory_dir "${CMAKE_CURRENT_BINARY_DIR}/memory-budget")
add_test(NAME memory.synth
         COMMAND semfuse synth --out "${memory_dir}" --name scene0000_00 --frames 12 --size 80x60 --force --quiet)
set_tests_properties(memory.synth PROPERTIES FIXTURES_SETUP memory_scan TIMEOUT 60 ENVIRONMENT "${test_env}")
add_test(NAME memory.label_image_over_budget
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_memory_budget.py" label-image
                 $<TARGET_FILE:semfuse> "${memory_dir}/scene0000_00" "${memory_dir}/big-label")
set_tests_properties(memory.label_image_over_budget PROPERTIES FIXTURES_REQUIRED memory_scan TIMEOUT 120
                     ENVIRONMENT "${test_env}" SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "memory budget ok")
add_test(NAME memory.frames_in_flight_over_budget
         COMMAND sh -c "$<TARGET_FILE:semfuse> reconstruct '${memory_dir}/scene0000_00' -o '${memory_dir}/small' \
--semantics labels --max-memory 1M --quiet 2>&1; echo exit=$?")
set_tests_properties(memory.frames_in_flight_over_budget PROPERTIES FIXTURES_REQUIRED memory_scan TIMEOUT 60
                     ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION
                     "^semfuse: the queue of frames in flight needs [0-9.]+ MiB \\(7 frames of [^)]*\\), over the memory budget of 1\\.0 MiB \\(--max-memory\\); raise --max-memory, or decode in turn with fusion \\(--decode-threads 0\\) to hold fewer frames\nexit=1")
add_test(NAME memory.crf_over_budget
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_memory_budget.py" crf
                 $<TARGET_FILE:semfuse> "${crf_e2e_dir}/fused" "${memory_dir}/crf")
set_tests_properties(memory.crf_over_budget PROPERTIES FIXTURES_REQUIRED crf_fused TIMEOUT 120
                     ENVIRONMENT "${test_env}" SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "memory budget ok")

# The ONNX sidecar's tests (test_sidecar.cpp) run the fake sidecar for the
# failures and find the committed models and tools/sidecar in the source tree.
add_executable(semfuse_fake_sidecar tools/fake_sidecar.cpp)
target_link_libraries(semfuse_fake_sidecar PRIVATE semfuse_host)
add_dependencies(test_sidecar semfuse_fake_sidecar)
target_compile_definitions(test_sidecar PRIVATE SEMFUSE_FAKE_SIDECAR="$<TARGET_FILE:semfuse_fake_sidecar>"
                           SEMFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# --semantics onnx:MODEL through the CLI. Failures with the fake sidecar
# (SEMFUSE_SIDECAR replaces `node sidecar.mjs`): it crashes at the fourth
# frame, hangs past SEMFUSE_SIDECAR_TIMEOUT, or cannot be started; each time
# one error line names the model and the frame, the exit status is 1 and
# OUT holds nothing.
set(fake_model "${CMAKE_CURRENT_SOURCE_DIR}/data/fake-model/model.onnx")
set(onnx_fail_dir "${CMAKE_CURRENT_BINARY_DIR}/onnx-failures")
foreach(case crash hang nostart)
  if(case STREQUAL "crash")
    set(env_prefix "SEMFUSE_SIDECAR='$<TARGET_FILE:semfuse_fake_sidecar> --crash-after 3'")
    set(expect "^1: semfuse: onnx model [^\n]*fake-model/model.onnx \\(semantic\\), frame 3 \\(position 3\\): the ONNX sidecar [^\n]*killed by signal 6 \\(SIGABRT\\)[^\n]*\nexit=1 left=0")
  elseif(case STREQUAL "hang")
    set(env_prefix "SEMFUSE_SIDECAR_TIMEOUT=0.5 SEMFUSE_SIDECAR='$<TARGET_FILE:semfuse_fake_sidecar> --hang-after 2'")
    set(expect "^1: semfuse: onnx model [^\n]*fake-model/model.onnx \\(semantic\\), frame 2 \\(position 2\\): [^\n]*within 0.5 s; it was killed by signal 15 \\(SIGTERM\\)[^\n]*\nexit=1 left=0")
  else()
    set(env_prefix "SEMFUSE_SIDECAR='/nonexistent/node sidecar.mjs'")
    set(expect "^1: semfuse: [^\n]*fake-model/model.onnx: cannot start the ONNX sidecar \\(/nonexistent/node sidecar.mjs\\)[^\n]*\nexit=1 left=0")
  endif()
  add_test(NAME semantic.onnx_${case}
           COMMAND sh -c "rm -rf '${onnx_fail_dir}/${case}'; \
${env_prefix} $<TARGET_FILE:semfuse> reconstruct '${semantic_e2e_dir}/scene0000_00' -o '${onnx_fail_dir}/${case}' \
--semantics 'onnx:${fake_model}' --frames 0:8 --quiet > '${onnx_fail_dir}-${case}.log' 2>&1; rc=$?; \
awk 'END { print NR \": \" $0 }' '${onnx_fail_dir}-${case}.log'; \
echo exit=$rc left=$(ls -A '${onnx_fail_dir}/${case}' 2>/dev/null | wc -l)")
  set_tests_properties(semantic.onnx_${case} PROPERTIES FIXTURES_REQUIRED semantic_scan TIMEOUT 60
                       ENVIRONMENT "${test_env}" PASS_REGULAR_EXPRESSION "${expect}")
endforeach()

# The shipped semantic model end to end: reconstruct the semantic e2e scan
# with --semantics onnx:tools/models/rdfnet_lite.onnx (the real sidecar),
# report.json carries the per-frame inference, ipc and gpu_idle series, and
# eval scores the labelled mesh. Skipped (77) without node and
# tools/sidecar/node_modules (scripts/install-deps.sh installs them).
set(shipped_model "${PROJECT_SOURCE_DIR}/tools/models/rdfnet_lite.onnx")
set(need_sidecar "command -v node >/dev/null && [ -f '${PROJECT_SOURCE_DIR}/tools/sidecar/node_modules/onnxruntime-node/package.json' ] || { echo 'node or onnxruntime-node missing: skipped'; exit 77; }")
add_test(NAME semantic.onnx_model_reconstruct
         COMMAND sh -c "${need_sidecar}; rm -rf '${semantic_e2e_dir}/onnx-out' && \
$<TARGET_FILE:semfuse> reconstruct '${semantic_e2e_dir}/scene0000_00' -o '${semantic_e2e_dir}/onnx-out' \
--semantics 'onnx:${shipped_model}' --voxel-size 0.03 --quiet")
set_tests_properties(semantic.onnx_model_reconstruct PROPERTIES FIXTURES_REQUIRED semantic_scan
                     FIXTURES_SETUP onnx_mesh TIMEOUT 180 ENVIRONMENT "${test_env}" SKIP_RETURN_CODE 77)
add_test(NAME semantic.onnx_model_report
         COMMAND sh -c "${need_sidecar}; ${SEMFUSE_SYSTEM_PYTHON} -c \"import json, sys; \
r = json.load(open('${semantic_e2e_dir}/onnx-out/report.json')); t = r['timings_ms']; \
n = r['frames']['total']; \
ok = all(t[k]['count'] == n for k in ('segment', 'inference', 'ipc', 'convert', 'gpu_idle')); \
print('source', r['semantics']['source'], 'frames', n, 'inference', t['inference']['median'], 'ipc', t['ipc']['median'], 'ok' if ok else 'MISSING')\"")
set_tests_properties(semantic.onnx_model_report PROPERTIES FIXTURES_REQUIRED onnx_mesh TIMEOUT 60
                     SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "source onnx model [^\n]*rdfnet_lite.onnx \\(semantic\\) frames 40 [^\n]* ok")
# The shipped model was trained on synth's earlier camera path (level views
# from a loop round the room's middle): on the scan of today's walk, which
# pitches down at the floor and up over the furniture, its voxel mIoU is
# 0.185 (0.317 on the earlier path's scan); 0.15 is the floor until it is
# retrained on such scans.
add_test(NAME semantic.onnx_model_eval
         COMMAND sh -c "${need_sidecar}; $<TARGET_FILE:semfuse> eval '${semantic_e2e_dir}/onnx-out' --gt '${semantic_e2e_dir}/scene0000_00'")
set_tests_properties(semantic.onnx_model_eval PROPERTIES FIXTURES_REQUIRED onnx_mesh TIMEOUT 120 SKIP_RETURN_CODE 77
                     PASS_REGULAR_EXPRESSION "seed 002 voxels [^\n]* mIoU 0\\.(1[5-9]|[2-9])")
# Ctrl-C during an ONNX run: exit 130 and nothing written, as without the
# sidecar (which runs in its own process group and is shut down in order).
add_test(NAME semantic.onnx_interrupt
         COMMAND sh -c "rm -rf '${reconstruct_interrupt_dir}/onnx-out' && \
SEMFUSE_SIDECAR='$<TARGET_FILE:semfuse_fake_sidecar>' $<TARGET_FILE:semfuse> reconstruct '${reconstruct_interrupt_dir}/scan' \
-o '${reconstruct_interrupt_dir}/onnx-out' --semantics 'onnx:${fake_model}' --decode-threads 0 --quiet & pid=$!; \
sleep 2; kill -INT $pid; wait $pid; rc=$?; \
echo exit=$rc; ls -A '${reconstruct_interrupt_dir}/onnx-out' 2>/dev/null | wc -l | sed 's/^/left=/'")
set_tests_properties(semantic.onnx_interrupt PROPERTIES FIXTURES_REQUIRED interrupt_scan
                     PASS_REGULAR_EXPRESSION "exit=130[^0-9]*left=0" TIMEOUT 120 ENVIRONMENT "${test_env}")

# No two entries that ctest may run at once write one output folder (the
# CI run of 0d40f23 failed on two that did).
add_test(NAME ctest.outputs_not_shared
         COMMAND ${python_command} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_test_outputs.py" "${CMAKE_CTEST_COMMAND}"
                 "${PROJECT_BINARY_DIR}")
set_tests_properties(ctest.outputs_not_shared PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "test outputs ok"
                     SKIP_RETURN_CODE 77)

# The readers under libFuzzer: fuzz.seeds and one fuzz.<reader> per harness.
include("${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz.cmake")

# The command-line entries fail on any report of the Vulkan validation
# layer (their programs print "Vulkan validation: ..."), also those judged by
# their output alone, whose exit status ctest does not look at. The
# GoogleTest suites fail such a test themselves, and VkSmoke provokes one.
get_property(all_tests DIRECTORY PROPERTY TESTS)
foreach(name IN LISTS all_tests)
  if(NOT name IN_LIST gtest_entries)
    set_tests_properties(${name} PROPERTIES FAIL_REGULAR_EXPRESSION "Vulkan validation: ")
  endif()
endforeach()
