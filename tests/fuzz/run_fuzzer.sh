#!/usr/bin/env bash
# Runs one fuzz harness for a while and says how it went, in one line:
#
#   fuzz_ply: 123456 runs in 61 s, cov 1234 ft 5678, corpus 321, findings 0
#
#   run_fuzzer.sh HARNESS SECONDS WORKDIR SEEDDIR...
#
# FUZZ_RUNS=N in the environment also stops it after N executions (libFuzzer's
# -runs), whichever comes first. WORKDIR/ is made afresh: corpus/ (the inputs libFuzzer adds, starting from
# the seed folders, which it only reads), log.txt (its output), and any
# finding it saves: crash-*, leak-*, timeout-*, oom-* (libFuzzer stops at the
# first). A finding, or libFuzzer failing, exits 1 with the report's first
# lines; otherwise 0. One process at a time (-jobs is left at 1): the
# machine's cores are shared.
set -uo pipefail

if [[ $# -lt 4 ]]; then
  echo "usage: run_fuzzer.sh HARNESS SECONDS WORKDIR SEEDDIR..." >&2
  exit 2
fi
harness=$1 seconds=$2 work=$3
shift 3
name=$(basename "$harness")
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

rm -rf "$work"
mkdir -p "$work/corpus"
seeds=()
for dir in "$@"; do
  [[ -d "$dir" ]] && seeds+=("$dir")
done
dict=()
[[ -f "$here/dicts/${name#fuzz_}.dict" ]] && dict=("-dict=$here/dicts/${name#fuzz_}.dict")

# Leaks are findings (libFuzzer checks after each input that allocated more
# than it freed); every UBSan report stops the run (-fno-sanitize-recover).
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
if [[ -z "${ASAN_SYMBOLIZER_PATH:-}" ]]; then
  for s in /usr/bin/llvm-symbolizer-14 /usr/lib/llvm-14/bin/llvm-symbolizer; do
    [[ -x "$s" ]] && export ASAN_SYMBOLIZER_PATH=$s && break
  done
fi

# 10 s for one input is a hang; 2 GB of memory, or one allocation of more
# than 1 GB, is a reader trusting a size it read.
runs_limit=()
[[ -n "${FUZZ_RUNS:-}" ]] && runs_limit=("-runs=$FUZZ_RUNS")
started=$SECONDS
"$harness" -max_total_time="$seconds" "${runs_limit[@]}" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
  -print_final_stats=1 -error_exitcode=1 -timeout_exitcode=1 -artifact_prefix="$work/" "${dict[@]}" \
  "$work/corpus" "${seeds[@]}" >"$work/log.txt" 2>&1
rc=$?
elapsed=$((SECONDS - started))

runs=$(awk '/^stat::number_of_executed_units:/ { print $2 }' "$work/log.txt")
# libFuzzer's last status line: cov (code edges reached) and ft (features).
last=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$work/log.txt" | tail -1)
cov=$(echo "$last" | awk '{ print $2 }')
ft=$(echo "$last" | awk '{ print $4 }')
corpus=$(find "$work/corpus" -type f | wc -l)
artifacts() {
  find "$work" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) "$@"
}
findings=$(artifacts | wc -l)
if [[ $rc -ne 0 && $findings -eq 0 ]]; then findings=1; fi
echo "$name: ${runs:-?} runs in $elapsed s, cov ${cov:-?} ft ${ft:-?}, corpus $corpus, findings $findings"
if [[ $findings -ne 0 ]]; then
  echo "--- $name: exit status $rc; the report (all of it in $work/log.txt):"
  grep -m 1 -B 2 -A 30 -E '==[0-9]+== ?ERROR:|runtime error:|semfuse fuzz finding' "$work/log.txt" | cut -c 1-240 ||
    tail -40 "$work/log.txt"
  artifacts -printf 'reproducer: %p\n'
  exit 1
fi
exit 0
