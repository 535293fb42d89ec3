#!/usr/bin/env bash
# `make fuzz`: every fuzz harness for SECONDS, one after another, from fresh
# seeds, then one table of executions, coverage and findings.
#
#   tests/fuzz/fuzz_all.sh BUILD SECONDS [OUT] [HARNESS...]
#
# BUILD holds the main build (semfuse, semfuse-make-analytic-scan) and the
# harnesses in BUILD/fuzz/; OUT (default out/fuzz) gets each harness's
# corpus, log and findings (run_fuzzer.sh) and summary.txt. HARNESS names
# (ply, sens, ...) pick some; default all. Exits 1 when anything was found.
set -uo pipefail

if [[ $# -lt 2 ]]; then
  echo "usage: fuzz_all.sh BUILD SECONDS [OUT] [HARNESS...]" >&2
  exit 2
fi
build=$1 seconds=$2 out=${3:-out/fuzz}
shift $(( $# < 3 ? $# : 3 ))
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
python=${PYTHON:-/usr/bin/python3}

if ! ls "$build"/fuzz/fuzz_* >/dev/null 2>&1; then
  echo "fuzz: no harnesses in $build/fuzz (the build needs clang-14 and libclang-rt-14-dev:" \
       "scripts/install-deps.sh; see SEMFUSE_FUZZ in tests/fuzz/fuzz.cmake)" >&2
  exit 1
fi
mkdir -p "$out"
"$python" "$here/make_seeds.py" --semfuse "$build/semfuse" --analytic-scan "$build/semfuse-make-analytic-scan" \
  --source "$root" --out "$build/fuzz-seeds" || exit 1

harnesses=("$@")
if [[ ${#harnesses[@]} -eq 0 ]]; then
  for h in "$build"/fuzz/fuzz_*; do
    [[ -x "$h" && -f "$h" ]] && harnesses+=("$(basename "$h" | sed 's/^fuzz_//')")
  done
fi

summary="$out/summary.txt"
: >"$summary"
: >"$out/details.txt"
failed=0
for reader in "${harnesses[@]}"; do
  result=$("$here/run_fuzzer.sh" "$build/fuzz/fuzz_$reader" "$seconds" "$out/$reader" "$build/fuzz-seeds/$reader" \
    "$root/tests/data/fuzz/$reader")
  [[ $? -eq 0 ]] || failed=1
  echo "$result" >>"$out/details.txt"
  echo "$result" | head -1 | tee -a "$summary"
done

echo
printf '%-26s %12s %8s %8s %9s\n' harness executions cov ft findings
awk '{ gsub(/[,:]/, ""); printf "%-26s %12s %8s %8s %9s\n", $1, $2, $8, $10, $14 }' "$summary"
[[ $failed -eq 0 ]] || echo "fuzz: findings; reports and reproducers in $out/<harness>/ (all reports: $out/details.txt)"
exit $failed
