#!/bin/bash
# One short, prepared run for a machine with a real GPU: build (Release), the GPU tests, the sorter and
# compositor microbenchmarks, the default benchmark matrix, and the report, all written into one folder
# named for the card. Everything it needs is installed by deps/install.sh (run that first where the
# network allows; a device machine without network must already have the packages).
#
#   bench/gpu-check.sh [OUT_DIR] [BUDGET_SECONDS]     default: out/gpu-check, 290
#
# Each step runs under what is left of the budget, so the script ends in time with partial results
# rather than running over; the benchmark matrix is resumable, a second run finishes it.
# Works on lavapipe too (slower: the matrix stops at the budget), which is how it is checked here.
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gpu-check}
budget=${2:-290}
build=${BUILD_DIR:-build-gpu}
start=$(date +%s)
mkdir -p "$out"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$PWD/$build/xdg-runtime}
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
log="$out/gpu-check.log"
: > "$log"

left() { echo $(( budget - ($(date +%s) - start) )); }
step() {  # step NAME COMMAND...: runs under the time left, records status and seconds
  local name=$1; shift
  local t0=$(date +%s) limit
  limit=$(left)
  if (( limit <= 5 )); then echo "$name: skipped (budget spent)" | tee -a "$out/steps.txt"; return; fi
  echo "== $name (up to ${limit}s)" | tee -a "$log"
  timeout "$limit" "$@" >> "$log" 2>&1
  local rc=$?
  local verdict=ok
  (( rc == 124 )) && verdict="stopped at the budget"
  (( rc != 0 && rc != 124 )) && verdict="failed (exit $rc)"
  echo "$name: $verdict, $(( $(date +%s) - t0 )) s" | tee -a "$out/steps.txt"
}

for tool in cmake ninja glslangValidator; do
  command -v "$tool" > /dev/null || { echo "gpu-check: $tool is missing: run deps/install.sh first" >&2; exit 1; }
done
: > "$out/steps.txt"
step build sh -c "cmake -S . -B '$build' -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null && cmake --build '$build' -j $(nproc)"
[ -x "$build/strata" ] || { echo "gpu-check: the build failed, see $log" >&2; exit 1; }

"$build/strata" devices > "$out/devices.txt" 2>&1
card=$(head -1 "$out/devices.txt" | sed -E 's/^0: //; s/ \(.*//')
tag=$(echo "$card" | tr 'A-Z ' 'a-z-' | tr -cd 'a-z0-9-')
{
  echo "card: $card"
  echo "date: $(date -u +%FT%TZ)"
  echo "git: $(git rev-parse HEAD 2>/dev/null)$(git diff --quiet 2>/dev/null || echo -dirty)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //') x $(nproc)"
  echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  command -v nvidia-smi > /dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
} > "$out/machine.txt"

# The tests that run shaders (all but the viewer, which needs a display, and MPI, which needs mpirun).
step tests sh -c "cd '$build' && ctest -E '^(viewer|mpi)\.' -j $(nproc) --output-junit '$PWD/$out/tests.xml'"
step sorter-benchmark "$build/bench/sorter_benchmark" --benchmark_out="$out/sorters-$tag.json" --benchmark_out_format=json
[ -s "$out/sorters-$tag.json" ] && /usr/bin/python3 bench/summarize_sorters.py "$out/sorters-$tag.json" > "$out/sorters-$tag.md"
step compositor-benchmark "$build/bench/compositor_benchmark" --benchmark_out="$out/compositors-$tag.json" --benchmark_out_format=json
[ -s "$out/compositors-$tag.json" ] && /usr/bin/python3 bench/summarize_compositors.py "$out/compositors-$tag.json" > "$out/compositors-$tag.md"
step matrix "$build/strata" bench configs/bench/default.toml -o "$out/bench"
[ -s "$out/bench/results.json" ] && step report /usr/bin/python3 bench/report.py "$out/bench" "$out/report"
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"
echo "gpu-check: $(( $(date +%s) - start )) s, results in $out ($card)"
cat "$out/steps.txt"
