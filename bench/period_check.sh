#!/usr/bin/env bash
# Checks the run record's `period` against a measurement from outside: for each (N, P), the wall time of a
# run of F + 4 frames less that of a run of F frames, over 4, is the cost of 4 more steady-state frames;
# the period the longer run reports should agree with it (the issue's bound: within 15 %). Writes
# bench/results/scale/period-check.md. CELLS (default 48), SIZE (1024), F (2), CONFIGS ("1 1,2 1,1 2").
# Usage: bench/period_check.sh [STRATA]
set -euo pipefail
strata=${1:-build/strata}
cells=${CELLS:-48} size=${SIZE:-1024} f=${F:-2}
out=bench/results/scale
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
grep -q avx512dq /proc/cpuinfo && fastest=halfspace8 || fastest=halfspace
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader
IFS=, read -ra configs <<< "${CONFIGS:-1 1,2 1,1 2}"
rows=()
for np in "${configs[@]}"; do
  set -- $np
  world=$(( $1 + $2 ))
  threads=$(( 2 / world > 0 ? 2 / world : 1 ))
  [ "$1" = 1 ] && [ "$2" = 1 ] && world=1 && threads=0
  for frames in "$f" $((f + 4)); do
    echo "== N=$1 P=$2, $frames frames" >&2
    start=$(date +%s.%N)
    mpirun --oversubscribe --bind-to none --allow-run-as-root -np $world "$strata" render configs/default.toml \
      --set "mesh.cells=$cells" --set image.width=$size --set image.height=$size --set "render.tiles=[8, 8]" \
      --set render.projector.name=$fastest --set render.projector.threads=$threads --set render.sorter=cpu \
      --set render.compositor.name=cpu --set render.compositor.method=exact --set render.compositor.threads=$threads \
      --set render.warmup=1 --set parallel.frames=$frames --set parallel.orbit=1 --projectors "$1" --compositors "$2" \
      -o "$work/N$1-P$2-F$frames" > /dev/null
    end=$(date +%s.%N)
    awk -v a="$start" -v b="$end" -v n="$1" -v p="$2" -v f="$frames" 'BEGIN { printf "%s %s %s %.3f\n", n, p, f, b - a }' >> "$work/walls"
  done
done
/usr/bin/python3 - "$work" "$out/period-check.md" "$cells" "$size" "$f" <<'PY'
import json, os, subprocess, sys
work, md, cells, size, f = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
walls = {}
for line in open(os.path.join(work, "walls")):
    n, p, frames, wall = line.split()
    walls[(n, p, int(frames))] = float(wall)
lines = []
rec = None
for (n, p, frames), wall in walls.items():
    if frames != f:
        continue
    longer = walls[(n, p, f + 4)]
    outside = (longer - wall) / 4
    rec = json.load(open(os.path.join(work, f"N{n}-P{p}-F{f + 4}.json")))
    period = rec["period"]
    short = json.load(open(os.path.join(work, f"N{n}-P{p}-F{f}.json")))["period"]
    sum_phases = sum(rec["phases"].values())
    lines.append(f"| {n} | {p} | {wall:.2f} | {longer:.2f} | {outside:.3f} | {period:.3f} | {short:.3f} | "
                 f"{period / outside:.3f} | {'yes' if abs(period / outside - 1) <= 0.15 else 'NO'} | {sum_phases:.3f} |")
prov = rec["provenance"]
with open(md, "w") as out:
    out.write("# The run record's period against a measurement from outside\n\n")
    out.write(f"Lattice of {cells}³ cubes ({rec['stats']['tets']:,} cells, blobs), {size}², fastest projector "
              f"({rec['modules']['projector']['name']}), cpu sorter, cpu compositor (exact, not fused), one warm-up frame, "
              "the camera turning a degree a frame; `mpirun --oversubscribe --bind-to none`. Outside = (wall of "
              f"{f + 4} frames − wall of {f}) / 4, each wall the whole mpirun; period = the {f + 4}-frame run's record "
              f"(and the {f}-frame run's beside it). The last column is the sum of the record's five phases, which a "
              "pipelined run's frame time is not.\n\n")
    out.write(f"Commit {prov['git_commit'][:12]}, {prov['cpu']}, load average {prov['load_average']:.2f} at the last run's end.\n\n")
    out.write(f"| N | P | wall {f} frames s | wall {f + 4} frames s | outside s/frame | period s | period ({f} frames) s | "
              "period / outside | within 15 % | sum of phases s |\n")
    out.write("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |\n")
    out.write("\n".join(lines) + "\n")
print(open(md).read())
PY
