#!/usr/bin/env bash
# Checks the run record's `period` against two measurements from outside the run, for each (N, P):
#  - walls: the wall time of a run of F + 4 frames less that of a run of F frames, over 4 (the issue's
#    measure: the cost of 4 more steady-state frames). Each is the median of REPS runs, the F and F + 4
#    runs interleaved, since one run's start (mesh generation, MPI start, first touch of the frame's
#    buffers) varies here by seconds from run to run, as much as several frames;
#  - files: the median time between successive frames' images on disk (their modification times, as
#    the file system stamped them) in the F + 4 runs, which no start-up can shift.
# The record's period (the median of the F + 4 runs') should agree with both (the issue's bound: within
# 15 %). Writes bench/results/scale/period-check.md and keeps the records in period-check/.
# CELLS (default 48), SIZE (1024), F (2), REPS (3), CONFIGS ("1 1,2 1,1 2").
# Usage: bench/period_check.sh [STRATA]
set -euo pipefail
strata=${1:-build/strata}
cells=${CELLS:-48} size=${SIZE:-1024} f=${F:-2} reps=${REPS:-3}
out=bench/results/scale
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
grep -q avx512dq /proc/cpuinfo && fastest=halfspace8 || fastest=halfspace
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader
IFS=, read -ra configs <<< "${CONFIGS:-1 1,2 1,1 2}"
for ((rep = 1; rep <= reps; rep++)); do
  for np in "${configs[@]}"; do
    set -- $np
    world=$(( $1 + $2 ))
    threads=$(( 2 / world > 0 ? 2 / world : 1 ))
    [ "$1" = 1 ] && [ "$2" = 1 ] && world=1 && threads=0
    for frames in "$f" $((f + 4)); do
      echo "== repetition $rep of $reps: N=$1 P=$2, $frames frames (load $(cut -d' ' -f1 /proc/loadavg))" >&2
      name="$work/N$1-P$2-F$frames-r$rep"
      start=$(date +%s.%N)
      mpirun --oversubscribe --bind-to none --allow-run-as-root -np $world "$strata" render configs/default.toml \
        --set "mesh.cells=$cells" --set image.width=$size --set image.height=$size --set "render.tiles=[8, 8]" \
        --set render.projector.name=$fastest --set render.projector.threads=$threads --set render.sorter=cpu \
        --set render.compositor.name=cpu --set render.compositor.method=exact --set render.compositor.threads=$threads \
        --set render.warmup=1 --set parallel.frames=$frames --set parallel.orbit=1 --projectors "$1" --compositors "$2" \
        -o "$name" > /dev/null
      end=$(date +%s.%N)
      files=$(for ((k = 0; k < frames; k++)); do stat -c %.9Y "${name}_$k.exr"; done | tr '\n' ' ')
      echo "$1 $2 $frames $rep $(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }') $files" >> "$work/walls"
      rm -f "${name}"_*.exr "${name}"_*.png
    done
  done
done
mkdir -p "$out/period-check"
cp "$work"/N*-P*-F*.json "$out/period-check/"
/usr/bin/python3 - "$work" "$out/period-check.md" "$cells" "$size" "$f" "$reps" <<'PY'
import json, os, statistics, sys
work, md, cells, size, f, reps = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), int(sys.argv[6])
runs = {}
for line in open(os.path.join(work, "walls")):
    n, p, frames, rep, wall, *stamps = line.split()
    runs.setdefault((n, p, int(frames)), []).append((int(rep), float(wall), [float(s) for s in stamps]))
lines, rec = [], None
for (n, p, frames), rs in runs.items():
    if frames != f:
        continue
    longer = runs[(n, p, f + 4)]
    short_wall = statistics.median(w for _, w, _ in rs)
    long_wall = statistics.median(w for _, w, _ in longer)
    by_walls = (long_wall - short_wall) / 4
    by_files = statistics.median(statistics.median(b - a for a, b in zip(s, s[1:])) for _, _, s in longer)
    periods = [json.load(open(os.path.join(work, f"N{n}-P{p}-F{f + 4}-r{r}.json")))["period"] for r, _, _ in longer]
    rec = json.load(open(os.path.join(work, f"N{n}-P{p}-F{f + 4}-r{longer[-1][0]}.json")))
    period = statistics.median(periods)
    walls_spread = f"{min(w for _, w, _ in rs):.1f}–{max(w for _, w, _ in rs):.1f}"
    ok = lambda x: "yes" if abs(period / x - 1) <= 0.15 else "NO"
    lines.append(f"| {n} | {p} | {short_wall:.2f} ({walls_spread}) | {long_wall:.2f} | {by_walls:.3f} | {by_files:.3f} | "
                 f"{period:.3f} ({min(periods):.3f}–{max(periods):.3f}) | {period / by_walls:.3f} {ok(by_walls)} | "
                 f"{period / by_files:.3f} {ok(by_files)} | {sum(rec['phases'].values()):.3f} |")
prov = rec["provenance"]
with open(md, "w") as out:
    out.write("# The run record's period against measurements from outside\n\n")
    out.write(f"Lattice of {cells}³ cubes ({rec['stats']['tets']:,} cells, blobs), {size}², fastest projector "
              f"({rec['modules']['projector']['name']}), cpu sorter, cpu compositor (exact, not fused), one warm-up frame, "
              "the camera turning a degree a frame; `mpirun --oversubscribe --bind-to none`; "
              f"{reps} repetitions of each run, interleaved. By walls = (median wall of {f + 4} frames − median wall of "
              f"{f}) / 4, each wall the whole mpirun (the spread of the {f}-frame walls beside it: a run's start-up varies "
              f"by seconds here); by files = the median time between successive frames' images on disk in the {f + 4}-frame "
              f"runs; period = the median of the {f + 4}-frame runs' records (their spread beside it). The last column is the "
              "sum of one record's five phases, which a pipelined run's frame time is not.\n\n")
    out.write(f"Commit {prov['git_commit'][:12]}, {prov['cpu']}, load average {prov['load_average']:.2f} at the last run's end.\n\n")
    out.write(f"| N | P | wall {f} frames s | wall {f + 4} frames s | by walls s/frame | by files s/frame | period s | "
              "period / by walls, within 15 % | period / by files, within 15 % | sum of phases s |\n")
    out.write("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- | ---: |\n")
    out.write("\n".join(lines) + "\n")
print(open(md).read())
PY
