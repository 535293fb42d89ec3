#!/bin/sh
# The portable benchmarks (semfuse-crf-bench-portable, semfuse-fusion-bench),
# which scripts/device-check.sh runs on GPU machines without the Debian
# packages, may need only the C library and the Vulkan loader; then the
# command runs and its output is left for the test to match.
# Usage: check_portable.sh BINARY [ARGS...]
set -eu
others=$(readelf -d "$1" | sed -n 's/.*Shared library: \[\(.*\)\]/\1/p' |
  grep -v -E '^(ld-linux[-_a-z0-9.]*|libc\.so\.6|libm\.so\.6|libvulkan\.so\.1)$' || true)
if [ -n "$others" ]; then
  echo "$1 needs libraries a bare GPU machine lacks:" $others
  exit 1
fi
echo "libraries ok"
exec "$@"
