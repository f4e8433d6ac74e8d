#!/usr/bin/env bash
# Firmware figures: Xtensa code size of the core, instructions per control
# period under callgrind, heap allocations after init. Run via `make firmware-bench`.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/firmware"
echo "== core cross-compiled for Xtensa (gcc-xtensa-lx106, picolibc, -Os -fno-exceptions -fno-rtti)"
"$root/firmware/xtensa/build.sh" "$root/build/xtensa" "$build/mavlink" | tail -1
echo "== one control period on the host (GGA + RMC, a Ping reading, a command, telemetry)"
"$build/asv_bench_tick" 1000 | grep -E "heap_allocations_after_init|sizeof_vehicle"
out=$(mktemp)
valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect=one_tick "$build/asv_bench_tick" --callgrind 1000 2>&1 \
  | awk '/Collected/ {printf "instructions_per_tick %.0f\n", $4 / 1000}'
rm -f "$out"
