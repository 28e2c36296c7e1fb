#!/bin/bash
# `make fuzz`: builds the mesh readers under libFuzzer + ASan + UBSan (clang) and runs each format's
# target for RUNS executions (default 1,000,000) from its committed corpus (tests/fuzz/corpus/FORMAT,
# grown from seeds/ and merged back, minimised), writing tests/fuzz/results.md. Findings (crash-*,
# leak-*, timeout-*, oom-*) land in build-fuzz/findings/ and fail the run.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${RUNS:-1000000}
build=build-fuzz
here=tests/fuzz
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build "$build" -j "$(nproc)"
mkdir -p "$build/findings"
results="$here/results.md"
{
  echo "# Mesh reader fuzzing"
  echo
  echo "libFuzzer, ASan + UBSan (clang $(clang++ -dumpversion)); $runs executions per format; git $(git rev-parse --short HEAD)"
  echo "$(date -u +%F), load average $(cut -d' ' -f1 /proc/loadavg)."
  echo
  echo "| format | executions | seconds | exec/s | corpus files | coverage (edges) | findings |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: | --- |"
} > "$results.tmp"
status=0
for f in vtk vtu msh node; do
  corpus="$here/corpus/$f"
  mkdir -p "$corpus" "$build/work-$f"
  for s in "$here"/seeds/*."$f"; do [ -e "$s" ] && cp "$s" "$corpus/seed-$(basename "$s")"; done
  [ "$f" = vtu ] && for s in "$here"/seeds/*.vtk; do
    ./build/strata convert "$s" "$corpus/seed-$(basename "${s%.vtk}").vtu" > /dev/null 2>&1 || true
  done
  [ "$f" = vtk ] && for s in "$here"/seeds/*.vtk; do
    ./build/strata convert "$s" "$corpus/seed-bin-$(basename "$s")" > /dev/null 2>&1 || true
  done
  log="$build/fuzz-$f.log"
  t0=$(date +%s)
  echo "== fuzz_$f: $runs runs" >&2
  set +e
  "$build/fuzz_$f" -runs="$runs" -max_len=65536 -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -artifact_prefix="$build/findings/$f-" -print_final_stats=1 "$build/work-$f" "$corpus" > "$log" 2>&1
  rc=$?
  set -e
  secs=$(( $(date +%s) - t0 ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  finding="none"
  if [ $rc -ne 0 ]; then finding="exit $rc: $(grep -m1 -E 'ERROR|SUMMARY|deadly' "$log" || echo see log)"; status=1; fi
  # Keep the corpus small: only inputs that add coverage.
  mkdir -p "$build/min-$f"
  "$build/fuzz_$f" -merge=1 -max_len=65536 "$build/min-$f" "$corpus" "$build/work-$f" > /dev/null 2>&1 || true
  rm -rf "$corpus" && mv "$build/min-$f" "$corpus"
  echo "| $f | $execs | $secs | $(( execs / (secs > 0 ? secs : 1) )) | $(ls "$corpus" | wc -l) | $cov | $finding |" >> "$results.tmp"
done
mv "$results.tmp" "$results"
cat "$results"
exit $status
