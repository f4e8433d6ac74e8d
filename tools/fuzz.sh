#!/usr/bin/env bash
# Run every firmware fuzz target (libFuzzer, ASan + UBSan) for RUNS executions
# from its seed corpus.  Usage: tools/fuzz.sh [RUNS]   (make fuzz: 1,000,000 each)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
runs="${1:-1000000}"
build="$root/build/fuzz"
if [ ! -f "$build/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root/firmware" -B "$build" -G Ninja -DASV_FUZZ=ON -DASV_SANITIZE=ON \
    -DASV_PYTHON="${ASV_PYTHON:-$root/.venv/bin/python}" > /dev/null
fi
cmake --build "$build" --target fuzz_gnss fuzz_sbes fuzz_link fuzz_vehicle > /dev/null
status=0
for t in gnss sbes link vehicle; do
  work="$build/corpus/$t"
  mkdir -p "$work"
  cp -n "$root/firmware/fuzz/corpus/$t/"* "$work/" 2>/dev/null || true
  start=$(date +%s)
  if (cd "$build" && "$build/fuzz_$t" -runs="$runs" -max_len=1024 -print_final_stats=1 "$work" > "$build/fuzz_$t.log" 2>&1); then
    echo "fuzz_$t: $(grep -Eo 'Done [0-9]+ runs' "$build/fuzz_$t.log") in $(( $(date +%s) - start )) s, no finding; $(grep -Eo 'cov: [0-9]+' "$build/fuzz_$t.log" | tail -1)"
  else
    echo "fuzz_$t: FINDING, see $build/fuzz_$t.log"; status=1
  fi
done
exit $status
