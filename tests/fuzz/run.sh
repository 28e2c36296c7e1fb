#!/bin/bash
# `make fuzz`: builds the mesh readers and the scene parser under libFuzzer + ASan + UBSan (clang) and
# runs each target for SECONDS_PER_TARGET (default 240) from its committed corpus (tests/fuzz/corpus/TARGET, grown
# from seeds/ and merged back, minimised), writing bench/results/fuzz.md. Findings (crash-*, leak-*,
# timeout-*, oom-*) land in build-fuzz/findings/ and fail the run. TARGETS="vtk msh" picks some.
set -uo pipefail
cd "$(dirname "$0")/../.."
seconds=${SECONDS_PER_TARGET:-240}
targets=${TARGETS:-vtk vtu msh node scene}
build=build-fuzz
here=tests/fuzz
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null || exit 1
cmake --build "$build" -j "$(nproc)" || exit 1
mkdir -p "$build/findings"
results=bench/results/fuzz.md
{
  echo "# Fuzzing the mesh readers and the scene parser"
  echo
  echo "libFuzzer, ASan + UBSan (clang $(clang++ -dumpversion)), $seconds s per target, 1 process each, inputs ≤ 64 KiB;"
  echo "git $(git rev-parse --short HEAD), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')."
  echo "$(date -u +%F), load average $(cut -d' ' -f1 /proc/loadavg)."
  echo
  echo "| target | executions | seconds | exec/s | corpus files | coverage (edges) | findings |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: | --- |"
} > "$results.tmp"
# One target: fuzz, minimise the corpus, write its table row to $build/row-TARGET.
fuzz_one() {
  local f=$1 corpus="$here/corpus/$1" log="$build/fuzz-$1.log" t0 rc secs execs cov finding
  mkdir -p "$corpus" "$build/work-$f"
  for s in "$here"/seeds/*."$f"; do [ -e "$s" ] && cp "$s" "$corpus/seed-$(basename "$s")"; done
  if [ "$f" = scene ]; then
    for s in configs/*.toml configs/bench/*.toml; do cp "$s" "$corpus/seed-$(basename "$s")"; done
  fi
  # The text seeds again in the binary encodings strata writes.
  if [ "$f" = vtu ] || [ "$f" = vtk ]; then
    for s in "$here"/seeds/*.vtk; do
      ./build/strata convert "$s" "$corpus/seed-bin-$(basename "${s%.vtk}").$f" > /dev/null 2>&1 || true
    done
  fi
  t0=$(date +%s)
  echo "== fuzz_$f: $seconds s" >&2
  "$build/fuzz_$f" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -artifact_prefix="$build/findings/$f-" -print_final_stats=1 "$build/work-$f" "$corpus" > "$log" 2>&1
  rc=$?
  secs=$(( $(date +%s) - t0 ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  finding="none"
  [ $rc -ne 0 ] && finding="exit $rc: $(grep -m1 -E 'ERROR|SUMMARY|deadly' "$log" || echo "see $log")"
  # Keep the committed corpus small: only inputs that add coverage.
  rm -rf "$build/min-$f" && mkdir -p "$build/min-$f"
  "$build/fuzz_$f" -merge=1 -max_len=65536 "$build/min-$f" "$corpus" "$build/work-$f" > /dev/null 2>&1 || true
  rm -rf "$corpus" && mv "$build/min-$f" "$corpus"
  echo "| $f | $execs | $secs | $(( execs / (secs > 0 ? secs : 1) )) | $(ls "$corpus" | wc -l) | $cov | $finding |" > "$build/row-$f"
  return $rc
}

# As many targets at once as there are cores.
status=0
pids=()
for f in $targets; do
  fuzz_one "$f" &
  pids+=($!)
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || status=1; done
done
for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
for f in $targets; do
  cat "$build/row-$f" >> "$results.tmp"
  grep -q '| none |$' "$build/row-$f" || status=1
done
mv "$results.tmp" "$results"
cat "$results"
exit $status
