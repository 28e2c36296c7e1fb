#!/usr/bin/env bash
# MPI tests (run by CTest): the distributed pipeline against the single-process one, bit for bit, for
# several (N, P) and partitions on a lattice, its split variant and a real mesh; a failing rank stopping
# every rank; frames overlapping. Usage: mpi_tests.sh STRATA SOURCE_DIR WORK_DIR CASE
set -euo pipefail
strata=$1 src=$2 work=$3 case=$4
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# No network between the ranks of one machine but loopback; keep OpenMPI from probing anything else.
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
mkdir -p "$work"
run_mpi() { local np=$1; shift; timeout 120 mpirun --oversubscribe --allow-run-as-root -np "$np" "$strata" "$@"; }
common=(--set image.width=48 --set image.height=40 --set "render.tiles=[3, 2]" --set render.sorter=cpu --set render.compositor=cpu --set render.warmup=0)

scene_args() {
  case $1 in
    lattice) echo "$src/configs/default.toml --set mesh.cells=6" ;;
    split) echo "$src/configs/default.toml --set mesh.cells=7 --set mesh.variant=split" ;;
    elbow) echo "$src/configs/default.toml --set mesh.path=$src/tests/data/elbow.vtk" ;;
  esac
}

same() {  # compare two EXRs: every figure zero
  local out; out=$("$strata" compare "$1" "$2")
  [[ $out == *'"max_abs": 0.0,'* ]] || { echo "images differ: $1 $2"; echo "$out"; exit 1; }
}

case $case in
  equivalence)
    for scene in lattice split elbow; do
      # shellcheck disable=SC2046
      "$strata" render $(scene_args $scene) "${common[@]}" -o "$work/$scene-single" > /dev/null
      for np in "1 1" "2 1" "1 2" "2 2" "3 2"; do
        set -- $np
        parts=(contiguous)
        [ "$1" -gt 1 ] && parts=(contiguous random spatial)
        for part in "${parts[@]}"; do
          # shellcheck disable=SC2046
          run_mpi $(($1 + $2 > 1 ? $1 + $2 : 1)) render $(scene_args $scene) "${common[@]}" --projectors "$1" --compositors "$2" \
            --set parallel.partition="$part" -o "$work/$scene-$1-$2-$part" > /dev/null
          same "$work/$scene-single.exr" "$work/$scene-$1-$2-$part.exr"
          echo "ok: $scene N=$1 P=$2 $part"
        done
      done
    done ;;
  fault)
    # What is timed is the ranks: from the start until no rank of this run is left. Debian 12's mpirun
    # (OpenMPI 4.1, PMIx 4) now and then hangs or crashes in its own finalisation after an abort, with every
    # rank already gone (seen: a segfault in PMIx_server_finalize); that is said, and mpirun is killed,
    # but it is not the ranks' failure to stop.
    for stage in load project composite; do
      rank=1
      [ $stage = composite ] && rank=2
      tag="$work/fault-$stage-$$"
      start=$(date +%s)
      set +e
      timeout 60 mpirun --oversubscribe --allow-run-as-root -np 3 "$strata" render $(scene_args lattice) "${common[@]}" \
        --projectors 2 --compositors 1 --set parallel.fail_rank=$rank --set parallel.fail_stage=$stage -o "$tag" > "$tag.log" 2>&1 &
      launcher=$!
      ranks="^$strata render .*-o $tag"
      # The ranks appear (or the run is already over), then they go.
      while ! pgrep -f -- "$ranks" > /dev/null && kill -0 $launcher 2> /dev/null && [ $(( $(date +%s) - start )) -lt 20 ]; do sleep 0.05; done
      while pgrep -f -- "$ranks" > /dev/null && [ $(( $(date +%s) - start )) -lt 60 ]; do sleep 0.05; done
      elapsed=$(( $(date +%s) - start ))
      for _ in $(seq 1 50); do kill -0 $launcher 2> /dev/null || break; sleep 0.1; done
      if kill -0 $launcher 2> /dev/null; then
        echo "note: every rank had ended after ${elapsed}s, but mpirun itself hung; killed"
        pkill -KILL -f -- "mpirun .*-o $tag" 2> /dev/null
      fi
      wait $launcher
      status=$?
      set -e
      msg=$(cat "$tag.log")
      [ $status -ne 0 ] || { echo "a failing rank must fail the run ($stage)"; exit 1; }
      [ $elapsed -le 10 ] || { echo "took ${elapsed}s to stop ($stage)"; exit 1; }
      [[ $msg =~ rank\ $rank.*injected\ failure\ at\ stage\ \'$stage\' ]] || { echo "no clear message ($stage): $msg"; exit 1; }
      [ "$(echo "$msg" | grep -c "strata: error")" -eq 1 ] || { echo "the error must be printed once ($stage): $msg"; exit 1; }
      echo "ok: failure at $stage stopped every rank in ${elapsed}s"
    done ;;
  pipelining)
    # Pipelined frames: projection of frame i+1 starts before compositing of frame i has finished (a
    # pipeline that waited for the compositors would start it only after). Compositing is made ~20 times
    # slower than projecting (256 samples per segment), so the overlap is not a race against
    # milliseconds of scheduling noise on oversubscribed cores.
    run_mpi 3 render $(scene_args lattice) --set image.width=96 --set image.height=96 --set render.sorter=cpu \
      --set render.compositor.name=cpu --set render.compositor.method=sampled --set render.compositor.samples=256 \
      --set render.warmup=0 --projectors 2 --compositors 1 \
      --set parallel.frames=4 --set parallel.orbit=10 -o "$work/frames" > /dev/null
    for f in 0 1 2 3; do [ -f "$work/frames_$f.exr" ] || { echo "frame $f missing"; exit 1; }; done
    /usr/bin/python3 - "$work/frames.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["ranks"]
proj = [x for x in r if x["role"] == "projector"][0]["frames"]
comp = [x for x in r if x["role"] == "compositor"][0]["frames"]
starts = [f["project_end"] - f["project"] for f in proj]
overlaps = [i for i in range(len(comp) - 1) if starts[i + 1] < comp[i]["composite_end"]]
assert len(overlaps) == len(comp) - 1, f"projection waited for compositing: starts {starts}, composite ends {[f['composite_end'] for f in comp]}"
print("ok: frames overlapping:", overlaps)
# The period: the median gap between successive frames' images written at compositor 0 (DESIGN.md).
rec = json.load(open(sys.argv[1]))
root = [x for x in r if x["role"] == "compositor"][0]["frames"]
done = [f["write_end"] for f in root if f["frame"] >= 0]
gaps = sorted(b - a for a, b in zip(done, done[1:]))
m = len(gaps) // 2
median = gaps[m] if len(gaps) % 2 else (gaps[m - 1] + gaps[m]) / 2
assert len(done) == 4 and abs(rec["period"] - median) < 1e-9, (rec.get("period"), median, done)
assert set(rec["phases"]) == {"project", "upload", "sort", "composite", "assemble"}, rec["phases"]
for k in ("project", "pack", "exchange", "build", "upload", "sort", "composite", "assemble", "write"):
    assert all(k in f and k + "_end" in f for x in r for f in x["frames"]), k
print("ok: period", rec["period"], "= the median gap between frames written")
PY
    ;;
esac
