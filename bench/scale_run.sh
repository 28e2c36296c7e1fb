#!/usr/bin/env bash
# The paper's dataset sizes (§5): lattices of 15.7 M and 51.2 M cells at 1024², through the MPI pipeline
# with N + P ≤ 4 ranks, the native CPU compositor (fused sort, exact) and the fastest projector the CPU
# runs: halfspace8 with AVX-512, else halfspace (PROJECTOR=sse for the paper's). Each run renders one warm-up frame first and times the
# second, the steady state of a sequence (the first frame also faults in every buffer). The same
# script runs on a cluster (set HOSTFILE, raise the rank counts). Writes bench/results/scale/*.json and a
# summary scale.md. Each image is compared bit for bit with the (1, 1) one of the same mesh, then only its PNG
# is kept. CONFIGS="1 1,2 2" picks (N, P) pairs. OpenMPI binds each process to one core when it starts at
# most two, which would leave a lone process's second thread without a core: --bind-to none.
# Usage: bench/scale_run.sh [STRATA] [CELLS...]
set -euo pipefail
strata=${1:-build/strata}
shift || true
cells=("${@:-138 [204, 204, 205]}")
[ $# -gt 0 ] && cells=("$@") || cells=(138 "[204, 204, 205]")
out=bench/results/scale
mkdir -p "$out"
images=$(mktemp -d)
trap 'rm -rf "$images"' EXIT
grep -q avx512dq /proc/cpuinfo && fastest=halfspace8 || fastest=halfspace
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader
hosts=${HOSTFILE:+--hostfile $HOSTFILE}
for c in "${cells[@]}"; do
  tag=$(echo "$c" | tr -d '[], ' | cut -c1-12)
  IFS=, read -ra configs <<< "${CONFIGS:-1 1,2 1,1 2,2 2,3 1}"
  for np in "${configs[@]}"; do
    set -- $np
    world=$(( $1 + $2 ))
    threads=$(( 2 / world > 0 ? 2 / world : 1 ))
    [ "$1" = 1 ] && [ "$2" = 1 ] && world=1 && threads=0
    name="$out/lattice$tag-N$1-P$2"
    echo "== cells $c, N=$1 P=$2 ($world processes)" >&2
    /usr/bin/time -v mpirun --oversubscribe --bind-to none --allow-run-as-root $hosts -np $world "$strata" render configs/default.toml \
      --set "mesh.cells=$c" --set image.width=1024 --set image.height=1024 --set "render.tiles=[8, 8]" \
      --set render.projector.name=${PROJECTOR:-$fastest} --set render.projector.threads=$threads \
      --set render.compositor.name=cpu --set render.compositor.fused=true --set render.compositor.threads=$threads \
      --set render.sorter=cpu --set render.warmup=1 --projectors "$1" --compositors "$2" -o "$name" 2> "$name.time" | tail -1
    grep -E "Maximum resident|Elapsed" "$name.time" >&2
    mv "$name.exr" "$images/$tag-N$1-P$2.exr"
    if [ ! -e "$images/$tag-N1-P1.exr" ]; then rm -f "$name.check"
    elif cmp -s "$images/$tag-N$1-P$2.exr" "$images/$tag-N1-P1.exr"; then echo same > "$name.check"
    else echo differs > "$name.check"; fi
  done
done
/usr/bin/python3 - "$out" <<'PY'
import glob, json, os, re, sys
out = sys.argv[1]
rows = []
for f in sorted(glob.glob(os.path.join(out, "*.json"))):
    r = json.load(open(f))
    p = r["parallel"]
    ph = r["phases"]
    frame = sum(ph.values())
    t = open(f[:-5] + ".time").read()
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", t).group(1)
    ex = max(fr["exchange"] for rk in p["ranks"] for fr in rk["frames"])
    # The run record's assemble phase includes writing the image files: kept apart here.
    write = max(fr["write"] for rk in p["ranks"] for fr in rk["frames"])
    frame -= write
    rows.append((r["stats"]["tets"], p["projectors"], p["compositors"], frame, ph["project"], ex, ph["composite"], ph["assemble"] - write,
                 r["stats"]["segments"], r["stats"]["tets"] / frame, rss, wall,
                 open(f[:-5] + ".check").read().strip() if os.path.exists(f[:-5] + ".check") else "–",
                 r["modules"]["projector"]["name"], write, r["provenance"]["load_average"]))
with open(os.path.join(out, "scale.md"), "w") as md:
    md.write("# Scale runs (this machine: 2 cores, 24 GiB)\n\n")
    md.write("Frame = project + sort + composite + assemble of the slowest ranks (exchange overlaps them); peak RSS is the\n"
             "largest rank's (GNU time of mpirun's children). Every rank shares the same cores: on a 2-core machine the\n"
             "split changes how the work is cut and copied, not how much hardware does it. Times are of the second frame (the\n"
             "first, a warm-up, also faults in every buffer), writing the image files (EXR and PNG) not included; wall is the\n"
             "whole run, mesh generation, both frames and the files included.\n"
             "Projector: " + rows[0][13] + ".\n\n")
    md.write("| cells | N | P | frame s | project s | exchange s | composite s | assemble s | write s | segments | M tets/s | peak RSS MiB (largest rank) | wall | image vs (1, 1) | load average |\n")
    md.write("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- | ---: |\n")
    for row in rows:
        md.write(f"| {row[0]:,} | {row[1]} | {row[2]} | {row[3]:.2f} | {row[4]:.2f} | {row[5]:.2f} | {row[6]:.2f} | {row[7]:.2f} | "
                 f"{row[14]:.2f} | {row[8]:,} | {row[9] / 1e6:.2f} | {row[10]:.0f} | {row[11]} | {row[12]} | {row[15]:.2f} |\n")
print(open(os.path.join(out, "scale.md")).read())
PY
