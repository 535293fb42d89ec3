#!/bin/sh
# Output folders published whole or not at all (host/runtime/output_folder.h),
# through the semfuse CLI, one case per ctest entry. Each case builds what it
# needs in WORK (removed first) from SCAN, a small synthetic scan
# (`semfuse synth --frames 12 --size 80x60`), prints "ok CASE" or
# "FAIL (CASE): why" and exits 0 or 1; 77 (skipped) where the case needs a
# tmpfs mount it cannot make.
#
# Usage: check_output_folder.sh CASE SEMFUSE SCAN WORK [INTERRUPT_ON_RENAME_LIBRARY]
#   locked            every command into a folder another process has locked
#                     (flock(1), the lock semfuse takes) fails at once, one line
#   concurrent        a second reconstruct into a folder a first one is writing
#                     fails at once; the folder is the first run's, consistent
#   stale             a run removes what an earlier run wrote and it does not:
#                     mesh.probs.npy, eval results; crf then refuses the folder
#   late_failure      OUT/preview.png a folder: refused before fusing, OUT unchanged
#   disk_full         a full file system (tmpfs) while writing: OUT unchanged
#   file_size_limit   writes failing with EFBIG (ulimit -f): OUT unchanged
#   read_only         a read-only OUT is refused before any work
#   crf_checks_first  crf refuses an OUT it cannot create before the CRF
#   double_interrupt  a second Ctrl-C while the outputs are written (during
#                     writing: OUT unchanged; during publishing: OUT complete)
#   render_labels_stale  render-labels leaves no PNG of an earlier run
set -u
case_name=$1 semfuse=$2 scan=$3 work=$4 preload=${5:-}
here=$(dirname "$0")
fail() { echo "FAIL ($case_name): $*"; exit 1; }
ok() { echo "ok $case_name"; exit 0; }

# A mount a killed earlier run of this case left.
for mount_point in "$work/disk" "$work/ro"; do umount "$mount_point" 2>/dev/null; done
rm -rf "$work"
mkdir -p "$work"
log="$work/stderr.log"

# Runs semfuse with stderr in $log; $rc is its exit status.
run() {
  "$semfuse" "$@" 2> "$log"
  rc=$?
}
# The run failed (status 1) with exactly one line on stderr holding $1.
expect_one_line() {
  [ "$rc" -eq 1 ] || fail "exit status $rc, expected 1: $(cat "$log")"
  [ "$(wc -l < "$log")" -eq 1 ] || fail "expected one line before any work, got: $(cat "$log")"
  grep -q -- "$1" "$log" || fail "expected a line with '$1', got: $(cat "$log")"
}
# Checksums of every file in a folder (the staging folder left out).
sums() { (cd "$1" && find . -path ./.semfuse-staging -prune -o -type f -print | sort | xargs -r sha1sum); }
consistent() {
  python3 "$here/check_mesh_folder.py" "$1" > "$work/check.log" || fail "$1: $(cat "$work/check.log")"
}

case "$case_name" in
locked)
  out="$work/out"
  run reconstruct "$scan" -o "$out" --voxel-size 0.05 --semantics simulated --export-probs --color rgb --quiet
  [ "$rc" -eq 0 ] || fail "the first run failed: $(cat "$log")"
  before=$(sums "$out")
  # flock(1) holds the lock semfuse takes; each command then fails at once.
  flock "$out" sh -c "touch '$work/held'; while [ ! -e '$work/release' ]; do sleep 0.05; done" > /dev/null 2>&1 &
  holder=$!
  i=0
  while [ ! -e "$work/held" ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i+1)); done
  run reconstruct "$scan" -o "$out" --voxel-size 0.05
  expect_one_line "$out: in use by another semfuse run"
  run crf "$out" -o "$work/refined"
  expect_one_line "another semfuse run is writing this folder"
  run crf "$work/other" -o "$out"
  expect_one_line "$out: in use by another semfuse run"
  run eval "$out" --gt "$scan"
  expect_one_line "$out: in use by another semfuse run"
  run render-labels "$out" "$scan" -o "$work/render"
  expect_one_line "another semfuse run is writing this folder"
  run synth --out "$out" --frames 2 --size 80x60 --name other
  expect_one_line "$out: in use by another semfuse run"
  touch "$work/release"
  wait "$holder"
  [ "$(sums "$out")" = "$before" ] || fail "the locked folder changed"
  for folder in refined render; do
    [ ! -e "$work/$folder" ] || fail "a refused run left $work/$folder"
  done
  ok
  ;;

concurrent)
  out="$work/out"
  # The first run stopped (SIGSTOP) while it fuses, so the second certainly
  # starts while the first holds OUT.
  "$semfuse" reconstruct "$scan" -o "$out" --voxel-size 0.03 2> "$work/first.log" &
  first=$!
  i=0
  while ! grep -q "Vulkan device" "$work/first.log" 2>/dev/null && [ $i -lt 600 ]; do sleep 0.05; i=$((i+1)); done
  kill -STOP "$first"
  run reconstruct "$scan" -o "$out" --voxel-size 0.05
  kill -CONT "$first"
  wait "$first"
  first_rc=$?
  expect_one_line "$out: in use by another semfuse run"
  [ "$first_rc" -eq 0 ] || fail "the first run failed: $(cat "$work/first.log")"
  consistent "$out"
  grep -q '"voxel_size": 0.0299' "$out/report.json" || fail "report.json is not the first run's"
  # Started together, again and again: each run succeeds or is refused at
  # once, and the folder is always one run's.
  for trial in 1 2 3 4; do
    "$semfuse" reconstruct "$scan" -o "$out" --voxel-size 0.04 --quiet 2> "$work/a.log" &
    a=$!
    "$semfuse" reconstruct "$scan" -o "$out" --voxel-size 0.06 --quiet 2> "$work/b.log" &
    b=$!
    wait $a; a_rc=$?
    wait $b; b_rc=$?
    for r in "a $a_rc" "b $b_rc"; do
      set -- $r
      if [ "$2" -ne 0 ]; then
        grep -q "in use by another semfuse run" "$work/$1.log" || fail "trial $trial: run $1: $(cat "$work/$1.log")"
      fi
    done
    consistent "$out"
  done
  ok
  ;;

stale)
  out="$work/out"
  run reconstruct "$scan" -o "$out" --voxel-size 0.05 --semantics simulated --export-probs --color rgb --quiet
  [ "$rc" -eq 0 ] || fail "the first run failed: $(cat "$log")"
  run eval "$out" --gt "$scan" --quiet
  [ "$rc" -eq 0 ] && [ -f "$out/eval.json" ] && [ -d "$out/eval" ] || fail "eval failed: $(cat "$log")"
  run reconstruct "$scan" -o "$out" --voxel-size 0.05 --semantics simulated --color rgb --quiet
  [ "$rc" -eq 0 ] || fail "the second run failed: $(cat "$log")"
  for stale in mesh.probs.npy mesh.probs.json mesh.reliability.npy eval.json eval; do
    [ ! -e "$out/$stale" ] || fail "$stale of the first run is left beside the second run's mesh"
  done
  consistent "$out"
  run crf "$out" -o "$work/refined" --quiet
  [ "$rc" -eq 1 ] && grep -q "mesh.probs.npy: no such file" "$log" || fail "crf took the folder: exit $rc, $(cat "$log")"
  [ ! -e "$work/refined" ] || fail "the refused crf left its OUT"
  ok
  ;;

late_failure)
  out="$work/out"
  run reconstruct "$scan" -o "$out" --voxel-size 0.05 --quiet
  [ "$rc" -eq 0 ] || fail "the first run failed: $(cat "$log")"
  before=$(sums "$out")
  mkdir "$out/preview.png"
  run reconstruct "$scan" -o "$out" --voxel-size 0.06 --preview
  expect_one_line "$out/preview.png: a folder, where semfuse reconstruct writes a file"
  [ "$(sums "$out")" = "$before" ] || fail "the failed run changed OUT"
  [ ! -e "$out/.semfuse-staging" ] || fail "the failed run left its staging folder"
  ok
  ;;

disk_full)
  # A tmpfs just large enough for mesh.ply and mesh.glb: report.json (and,
  # with an earlier run's files there, mesh.glb) finds the disk full.
  run reconstruct "$scan" -o "$work/ref" --voxel-size 0.05 --quiet
  [ "$rc" -eq 0 ] || fail "the reference run failed: $(cat "$log")"
  pages=$(( ($(stat -c %s "$work/ref/mesh.ply") + 4095) / 4096 + ($(stat -c %s "$work/ref/mesh.glb") + 4095) / 4096 ))
  disk="$work/disk"
  mkdir "$disk"
  mount -t tmpfs -o size=$((pages * 4))k tmpfs "$disk" 2>/dev/null || { echo "cannot mount a tmpfs: skipped"; exit 77; }
  trap 'umount "$disk"' EXIT
  run reconstruct "$scan" -o "$disk/out" --voxel-size 0.05 --quiet
  [ "$rc" -eq 1 ] && grep -q -E "write failed|cannot open" "$log" || fail "exit $rc: $(cat "$log")"
  [ ! -e "$disk/out" ] || fail "a run that found the disk full left: $(ls -A "$disk/out")"
  run reconstruct "$scan" -o "$disk/old" --voxel-size 0.1 --quiet
  [ "$rc" -eq 0 ] || fail "the small run failed: $(cat "$log")"
  before=$(sums "$disk/old")
  run reconstruct "$scan" -o "$disk/old" --voxel-size 0.05 --quiet
  [ "$rc" -eq 1 ] && grep -q -E "write failed|cannot open" "$log" || fail "exit $rc over the earlier run: $(cat "$log")"
  [ "$(sums "$disk/old")" = "$before" ] || fail "a run that found the disk full changed the earlier run's files"
  consistent "$disk/old"
  ok
  ;;

file_size_limit)
  # Writes past RLIMIT_FSIZE fail with EFBIG (SIGXFSZ ignored): the preview
  # fits, the meshes do not.
  out="$work/out"
  run reconstruct "$scan" -o "$out" --voxel-size 0.08 --quiet
  [ "$rc" -eq 0 ] || fail "the first run failed: $(cat "$log")"
  before=$(sums "$out")
  (trap '' XFSZ; ulimit -f 1024; exec "$semfuse" reconstruct "$scan" -o "$out" --voxel-size 0.03 --preview --quiet) 2> "$log"
  rc=$?
  [ "$rc" -eq 1 ] && grep -q -E "write failed|cannot open" "$log" || fail "exit $rc: $(cat "$log")"
  [ "$(sums "$out")" = "$before" ] || fail "the failed run changed OUT"
  ok
  ;;

read_only)
  out="$work/ro"
  mkdir "$out"
  chmod 555 "$out"
  if touch "$out/probe" 2>/dev/null; then
    # root writes anyway: a read-only mount instead
    rm -f "$out/probe"
    mount -t tmpfs -o ro,size=64k tmpfs "$out" 2>/dev/null || { echo "cannot make a read-only folder: skipped"; exit 77; }
    trap 'umount "$out"' EXIT
  fi
  run reconstruct "$scan" -o "$out" --voxel-size 0.05
  expect_one_line "$out: cannot write in the folder"
  run reconstruct "$scan" -o "$out/sub" --voxel-size 0.05
  expect_one_line "$out/sub: cannot create the folder"
  ok
  ;;

crf_checks_first)
  in="$work/in"
  run reconstruct "$scan" -o "$in" --voxel-size 0.05 --semantics simulated --export-probs --color rgb --quiet
  [ "$rc" -eq 0 ] || fail "the input run failed: $(cat "$log")"
  touch "$work/file"
  run crf "$in" -o "$work/file/out"
  expect_one_line "$work/file/out: cannot create the folder"
  run crf "$in" -o "$work/file"
  expect_one_line "$work/file: not a folder"
  ok
  ;;

double_interrupt)
  [ -n "$preload" ] || fail "needs the interrupt_on_rename library"
  run reconstruct "$scan" -o "$work/ref" --voxel-size 0.05 --quiet
  [ "$rc" -eq 0 ] || fail "the reference run failed: $(cat "$log")"
  interrupted() {  # OUT COUNT: Ctrl-C twice after the COUNTth rename to a mesh.ply
    INTERRUPT_ON_RENAME=mesh.ply INTERRUPT_ON_RENAME_COUNT=$2 LD_PRELOAD="$preload" \
      "$semfuse" reconstruct "$scan" -o "$1" --voxel-size 0.05 --quiet 2> "$log"
    rc=$?
  }
  # While writing (mesh.ply staged, mesh.glb not yet): nothing in OUT.
  interrupted "$work/fresh" 1
  [ "$rc" -eq 130 ] || fail "exit $rc, expected 130: $(cat "$log")"
  [ -z "$(ls "$work/fresh" 2>/dev/null)" ] || fail "a second Ctrl-C while writing left: $(ls "$work/fresh")"
  # ... over an earlier run's folder: that folder as it was.
  run reconstruct "$scan" -o "$work/old" --voxel-size 0.08 --quiet
  before=$(sums "$work/old")
  interrupted "$work/old" 1
  [ "$rc" -eq 130 ] || fail "exit $rc, expected 130: $(cat "$log")"
  [ "$(sums "$work/old")" = "$before" ] || fail "a second Ctrl-C while writing changed the earlier run's files"
  # During publishing (mesh.ply renamed into OUT): the step ends first, OUT
  # is the new run's, whole, the same bytes as an uninterrupted run's.
  interrupted "$work/old" 2
  [ "$rc" -eq 130 ] || fail "exit $rc, expected 130: $(cat "$log")"
  consistent "$work/old"
  for f in mesh.ply mesh.glb; do cmp -s "$work/old/$f" "$work/ref/$f" || fail "$f is not the new run's"; done
  [ ! -e "$work/old/.semfuse-staging" ] || fail "the staging folder is left after publishing"
  ok
  ;;

render_labels_stale)
  out="$work/out"
  run reconstruct "$scan" -o "$out" --voxel-size 0.05 --semantics simulated --quiet
  [ "$rc" -eq 0 ] || fail "reconstruct failed: $(cat "$log")"
  run render-labels "$out" "$scan" -o "$work/render" --every 2 --quiet > /dev/null
  [ "$rc" -eq 0 ] || fail "render-labels failed: $(cat "$log")"
  run render-labels "$out" "$scan" -o "$work/render" --every 5 --quiet > /dev/null
  [ "$rc" -eq 0 ] || fail "render-labels failed again: $(cat "$log")"
  labels=$(ls "$work/render/label" | sort -n | tr '\n' ' ')
  colors=$(ls "$work/render/color" | sort -n | tr '\n' ' ')
  [ "$labels" = "0.png 5.png 10.png " ] && [ "$colors" = "$labels" ] ||
    fail "label/ holds $labels, color/ $colors; the second run rendered frames 0, 5 and 10"
  ok
  ;;

*)
  fail "unknown case"
  ;;
esac
