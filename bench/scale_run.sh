#!/usr/bin/env bash
# The MPI pipeline on lattices at 1024² with N + P ranks (issue 24's configuration): the fastest projector
# the CPU runs (halfspace8 with AVX-512, else halfspace; PROJECTOR overrides), the cpu sorter and the cpu
# compositor with method = exact, not fused (FUSED=1 fuses them). Each run renders one warm-up frame (it
# also faults in every buffer), then FRAMES (default 8) timed frames orbiting a degree each, so that no
# rank is timed on work it could cache; the frame time is the run record's `period`, the median time
# between successive frames' images at compositor 0, which counts every step of the overlapped pipeline
# once. The double-buffered exchange drains its last frames faster than the steady pace once projection
# stops, so with 4 frames the median gap was not yet a period (2.54 s against the slowest rank's 4.18 at
# 9fbdfef, N = P = 2). Each run's last image is compared bit for bit with the (1, 1) one of the same mesh, then only its
# PNG is kept. Writes bench/results/scale/lattice<CELLS>-N<N>-P<P>[-pinned|-1thread].json and scale.md (the period,
# and per rank project, pack, exchange, transfer, build, sort, composite).
#
# CONFIGS="1 1,2 1" picks (N, P) pairs; "1 1" is one process, "1 1 1thread" one process on one thread (with
# "1 1", what bench/cluster_model.py calibrates on), "1 1 pinned" two ranks (one projecting, one
# compositing) each bound to its own core with one thread. Ranks get THREADS threads each (default: the
# CORES cores, default nproc, over the ranks, at least one; one process takes every core). OpenMPI binds
# each process to one core when it starts at most two, which would leave a lone process's second thread
# without a core: --bind-to none. On a cluster set HOSTFILE (passed to mpirun as --hostfile), CORES to the
# cores of a node and THREADS to each rank's share of them; nothing else changes.
# REPS (default 1) repeats every layout, interleaved (all layouts, then all again), the first repetition in
# OUT and the k-th in OUT/rep<k>: bench/cluster_model.py then takes each layout's median over them, since on
# a shared 2-core VM one layout's period moved by a third between two runs of the same code.
# OUT (default bench/results/scale) and SIZE (default 1024) for trials.
# Usage: bench/scale_run.sh [STRATA] [CELLS...]   (CELLS default: 80 138, i.e. 3.1 M and 15.8 M cells)
set -euo pipefail
strata=${1:-build/strata}
shift || true
[ $# -gt 0 ] && cells=("$@") || cells=(80 138)
out=${OUT:-bench/results/scale}
size=${SIZE:-1024}
mkdir -p "$out"
images=$(mktemp -d)
trap 'rm -rf "$images"' EXIT
grep -q avx512dq /proc/cpuinfo && fastest=halfspace8 || fastest=halfspace
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
hosts=()
if [ -n "${HOSTFILE:-}" ]; then hosts=(--hostfile "$HOSTFILE"); else export OMPI_MCA_btl=self,vader; fi
cores=${CORES:-$(nproc)}
fused=false
[ "${FUSED:-0}" = 1 ] && fused=true
reps=${REPS:-1}
for rep in $(seq 1 "$reps"); do
[ "$rep" = 1 ] && dir=$out || dir=$out/rep$rep
mkdir -p "$dir"
for c in "${cells[@]}"; do
  tag=$(echo "$c" | tr -d '[], ' | cut -c1-12)
  IFS=, read -ra configs <<< "${CONFIGS:-1 1,1 1 1thread,1 1 pinned,2 1,1 2,2 2,3 1}"
  for np in "${configs[@]}"; do
    set -- $np
    world=$(( $1 + $2 ))
    threads=${THREADS:-$(( cores / world > 0 ? cores / world : 1 ))}
    bind=(--bind-to none)
    suffix=""
    if [ "${3:-}" = pinned ]; then
      bind=(--bind-to core --map-by core) threads=1 suffix=-pinned
    elif [ "${3:-}" = 1thread ]; then
      world=1 threads=1 suffix=-1thread
    elif [ "$1" = 1 ] && [ "$2" = 1 ]; then
      world=1 threads=0
    fi
    name="$dir/lattice$tag-N$1-P$2$suffix"
    echo "== repetition $rep of $reps: cells $c, N=$1 P=$2$suffix ($world processes, $threads threads each; load $(cut -d' ' -f1 /proc/loadavg))" >&2
    /usr/bin/time -v mpirun --oversubscribe "${bind[@]}" "${hosts[@]}" -np $world "$strata" render configs/default.toml \
      --set "mesh.cells=$c" --set image.width=$size --set image.height=$size --set "render.tiles=[8, 8]" \
      --set render.projector.name=${PROJECTOR:-$fastest} --set render.projector.threads=$threads \
      --set render.sorter.name=cpu --set render.sorter.threads=$threads \
      --set render.compositor.name=cpu --set render.compositor.method=exact --set render.compositor.fused=$fused \
      --set render.compositor.threads=$threads --set render.warmup=1 --set parallel.frames=${FRAMES:-8} --set parallel.orbit=1 \
      --projectors "$1" --compositors "$2" -o "$name" 2> "$name.time" | tail -1
    grep -E "Maximum resident|Elapsed" "$name.time" >&2
    last=$(( ${FRAMES:-8} - 1 ))
    mv "${name}_$last.exr" "$images/$tag-N$1-P$2$suffix.exr"
    mv "${name}_$last.png" "$name.png"
    rm -f "${name}"_*.exr "${name}"_*.png
    if [ ! -e "$images/$tag-N1-P1.exr" ]; then rm -f "$name.check"
    elif cmp -s "$images/$tag-N$1-P$2$suffix.exr" "$images/$tag-N1-P1.exr"; then echo same > "$name.check"
    else echo differs > "$name.check"; fi
  done
done
/usr/bin/python3 bench/summarize_scale.py "$dir"
done
