#!/usr/bin/env bash
# The paper's dataset sizes (§5): lattices of 15.7 M and 51.2 M cells at 1024², through the MPI pipeline
# with N + P ≤ 4 ranks, the native CPU compositor (fused sort, exact) and the fastest projector the CPU
# runs: halfspace8 with AVX-512, else halfspace (PROJECTOR=sse for the paper's). Each run renders one
# warm-up frame (it also faults in every buffer), then FRAMES (default 4) timed frames orbiting a degree
# each, so that no rank is timed on work it could cache; the frame time is the run record's `period`,
# the median time between successive frames' images at compositor 0, which counts every step of the
# overlapped pipeline once. The same script runs on a cluster (set HOSTFILE, raise the rank counts).
# Writes bench/results/scale/*.json and a summary scale.md. Each run's last image is compared bit for bit
# with the (1, 1) one of the same mesh, then only its PNG is kept. CONFIGS="1 1,2 2" picks (N, P) pairs.
# OpenMPI binds each process to one core when it starts at most two, which would leave a lone process's
# second thread without a core: --bind-to none.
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
      --set render.sorter=cpu --set render.warmup=1 --set parallel.frames=${FRAMES:-4} --set parallel.orbit=1 \
      --projectors "$1" --compositors "$2" -o "$name" 2> "$name.time" | tail -1
    grep -E "Maximum resident|Elapsed" "$name.time" >&2
    last=$(( ${FRAMES:-4} - 1 ))
    mv "${name}_$last.exr" "$images/$tag-N$1-P$2.exr"
    mv "${name}_$last.png" "$name.png"
    rm -f "${name}"_*.exr "${name}"_*.png
    if [ ! -e "$images/$tag-N1-P1.exr" ]; then rm -f "$name.check"
    elif cmp -s "$images/$tag-N$1-P$2.exr" "$images/$tag-N1-P1.exr"; then echo same > "$name.check"
    else echo differs > "$name.check"; fi
  done
done
/usr/bin/python3 - "$out" <<'PY'
import glob, json, os, re, statistics, sys
out = sys.argv[1]
steps = ["project", "pack", "exchange", "build", "sort", "composite", "assemble", "write"]
rows = []
for f in sorted(glob.glob(os.path.join(out, "lattice*.json"))):
    r = json.load(open(f))
    p = r["parallel"]
    # Each step: the median over the timed frames of the slowest rank's seconds.
    timed = [fr for rk in r["ranks"] for fr in rk["frames"] if fr["frame"] >= 0]
    per = {s: statistics.median(max(fr[s] for rk in r["ranks"] for fr in rk["frames"] if fr["frame"] == k)
                                for k in sorted({fr["frame"] for fr in timed})) for s in steps}
    t = open(f[:-5] + ".time").read()
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", t).group(1)
    rows.append(dict(tets=r["stats"]["tets"], n=p["projectors"], p=p["compositors"], period=r["period"], frames=p["frames"], per=per,
                     segments=r["stats"]["segments"], rss=rss, wall=wall,
                     check=open(f[:-5] + ".check").read().strip() if os.path.exists(f[:-5] + ".check") else "–",
                     projector=r["modules"]["projector"]["name"], load=r["provenance"]["load_average"],
                     commit=r["provenance"]["git_commit"][:12]))
with open(os.path.join(out, "scale.md"), "w") as md:
    md.write("# Scale runs (this machine: 2 cores, 24 GiB)\n\n")
    md.write("Frame = the run record's `period`: the median wall time between successive frames' images written at\n"
             "compositor 0, over " + str(rows[0]["frames"]) + " timed frames after one warm-up, the camera turning a degree a frame. It "
             "counts every step of\nthe overlapped pipeline once (writing the image files included); the step columns are the slowest "
             "rank's seconds\nin a frame (median over the timed frames), which overlap one another across ranks and so do not add up to "
             "the\nperiod. Peak RSS is the largest rank's (GNU time of mpirun's children); wall is the whole run, mesh generation\n"
             "and every frame included. Every rank shares the same two cores: on this machine the split changes how the work\n"
             "is cut and copied, not how much hardware does it. Projector: " + rows[0]["projector"] + "; commit " + rows[0]["commit"] + ".\n\n")
    md.write("| cells | N | P | period s | M tets/s | " + " | ".join(s + " s" for s in steps) +
             " | segments | peak RSS MiB | wall | image vs (1, 1) | load average |\n")
    md.write("| ---: | ---: | ---: | ---: | ---: | " + " | ".join("---:" for s in steps) + " | ---: | ---: | --- | --- | ---: |\n")
    for w in rows:
        md.write(f"| {w['tets']:,} | {w['n']} | {w['p']} | {w['period']:.2f} | {w['tets'] / w['period'] / 1e6:.2f} | " +
                 " | ".join(f"{w['per'][s]:.2f}" for s in steps) +
                 f" | {w['segments']:,} | {w['rss']:.0f} | {w['wall']} | {w['check']} | {w['load']:.2f} |\n")
print(open(os.path.join(out, "scale.md")).read())
PY
