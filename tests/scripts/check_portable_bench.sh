#!/bin/sh
# crf.bench_portable: semfuse-crf-bench-portable, which scripts/device-check.sh
# runs on GPU machines without the Debian packages, may need only the C
# library and the Vulkan loader, and must run. Usage: check_portable_bench.sh BINARY
set -eu
bench=$1
others=$(readelf -d "$bench" | sed -n 's/.*Shared library: \[\(.*\)\]/\1/p' |
  grep -v -E '^(ld-linux[-_a-z0-9.]*|libc\.so\.6|libm\.so\.6|libvulkan\.so\.1)$' || true)
if [ -n "$others" ]; then
  echo "$bench needs libraries a bare GPU machine lacks: $others"
  exit 1
fi
"$bench" --vertices 5000 --iterations 1 --rounds 1 |
  python3 -c "import json, sys; r = json.loads(sys.stdin.read()); print('portable', 'same' if r['same_label'] >= 0.99 else 'different')"
