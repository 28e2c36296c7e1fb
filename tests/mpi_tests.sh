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

# The run launched in the background as $launcher, writing to $tag: waits for its ranks to end (at most 60 s),
# setting first and last (when the first and the last rank ended) and status (the launcher's); a launcher
# that hangs once every rank has gone is killed, and said so.
watch_ranks() {
  ranks="^$strata render .*-o $tag"
  start=$(date +%s.%N) most=0 first="" last=""
  while :; do
    alive=$(pgrep -f -- "$ranks" | wc -l)
    t=$(date +%s.%N)
    [ "$alive" -gt "$most" ] && most=$alive
    [ -z "$first" ] && [ "$most" -gt 0 ] && [ "$alive" -lt "$most" ] && first=$t
    if [ "$alive" -eq 0 ] && { [ "$most" -gt 0 ] || ! kill -0 $launcher 2> /dev/null; }; then last=$t; break; fi
    awk -v a="$start" -v b="$t" 'BEGIN { exit !(b - a > 60) }' && break
    sleep 0.02
  done
  [ -n "$first" ] || first=$last
  for _ in $(seq 1 50); do kill -0 $launcher 2> /dev/null || break; sleep 0.1; done
  if kill -0 $launcher 2> /dev/null; then
    echo "note: every rank had ended, but mpirun itself hung; killed"
    pkill -KILL -f -- "mpirun .*-o $tag" 2> /dev/null
  fi
  wait $launcher
  status=$?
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
    done
    # Shares sent in parts of 37 segments (a frame here has a few thousand): the same images.
    for np in "2 1" "3 2"; do
      set -- $np
      # shellcheck disable=SC2046
      run_mpi $(($1 + $2)) render $(scene_args lattice) "${common[@]}" --projectors "$1" --compositors "$2" \
        --set parallel.part_segments=37 -o "$work/parts-$1-$2" > /dev/null
      same "$work/lattice-single.exr" "$work/parts-$1-$2.exr"
      echo "ok: lattice N=$1 P=$2 in parts of 37 segments"
    done
    # The fused CPU compositor gathers each list from the received shares as it loads it: the same image.
    fused=(--set image.width=48 --set image.height=40 --set "render.tiles=[3, 2]" --set render.warmup=0
           --set render.compositor.name=cpu --set render.compositor.fused=true)
    # shellcheck disable=SC2046
    "$strata" render $(scene_args lattice) "${fused[@]}" -o "$work/fused-single" > /dev/null
    # shellcheck disable=SC2046
    run_mpi 4 render $(scene_args lattice) "${fused[@]}" --projectors 2 --compositors 2 --set parallel.part_segments=37 \
      -o "$work/fused" > /dev/null
    same "$work/fused-single.exr" "$work/fused.exr"
    grep -q '"fused": true' "$work/fused.json" || { echo "the MPI run was not fused"; exit 1; }
    echo "ok: fused cpu compositor gathering as it loads, N=2 P=2"
    # The vulkan projector on the projection ranks (its lists downloaded for the exchange): one process's bits.
    vk=(--set render.projector.name=vulkan)
    # shellcheck disable=SC2046
    "$strata" render $(scene_args elbow) "${common[@]}" "${vk[@]}" -o "$work/vk-single" > /dev/null
    # shellcheck disable=SC2046
    run_mpi 3 render $(scene_args elbow) "${common[@]}" "${vk[@]}" --projectors 2 --compositors 1 -o "$work/vk" > /dev/null
    same "$work/vk-single.exr" "$work/vk.exr"
    echo "ok: vulkan projector on N=2 projection ranks, P=1"
    # A sequence: every frame of it through the double-buffered exchange, against one process's.
    frames=(--set parallel.frames=4 --set parallel.orbit=9)
    # shellcheck disable=SC2046
    "$strata" render $(scene_args lattice) "${common[@]}" "${frames[@]}" -o "$work/seq-single" > /dev/null
    # shellcheck disable=SC2046
    run_mpi 4 render $(scene_args lattice) "${common[@]}" "${frames[@]}" --projectors 2 --compositors 2 \
      --set parallel.part_segments=100 -o "$work/seq" > /dev/null
    for f in 0 1 2 3; do same "$work/seq-single_$f.exr" "$work/seq_$f.exr"; done
    echo "ok: 4 frames, N=2 P=2, each the single process's"
    # The device path: a device sorter gathers each batch from the shares as it uploads it (in place and
    # through staging); a host sorter before a device compositor gathers on the host.
    for mods in "radix exact" "cpu exact"; do
      set -- $mods
      for memory in mapped staged; do
        dev=(--set image.width=48 --set image.height=40 --set "render.tiles=[3, 2]" --set render.warmup=0
             --set render.sorter="$1" --set render.compositor="$2" --set render.memory=$memory)
        # shellcheck disable=SC2046
        "$strata" render $(scene_args lattice) "${dev[@]}" -o "$work/dev-single-$1-$memory" > /dev/null
        # shellcheck disable=SC2046
        run_mpi 4 render $(scene_args lattice) "${dev[@]}" --projectors 2 --compositors 2 -o "$work/dev-$1-$memory" > /dev/null 2>&1
        same "$work/dev-single-$1-$memory.exr" "$work/dev-$1-$memory.exr"
        echo "ok: sorter $1, compositor $2, $memory memory, N=2 P=2"
      done
    done ;;
  fault)
    # What is timed is the ranks: from the first rank of the run ending (the failing one, or the first the
    # launcher stops) to the last. Debian 12's mpirun (OpenMPI 4.1, PMIx 4) now and then hangs or crashes
    # in its own finalisation after an abort, with every rank already gone (seen: a segfault in
    # PMIx_server_finalize); that is said, and mpirun is killed, but it is not the ranks' failure to stop.
    # `exchange`: rank 1 kills itself (SIGKILL, no word) once the first part of its share has gone, and the
    # compositor waits on parts that never come; OpenMPI's launcher sees the rank die and stops the others.
    for stage in load project exchange composite; do
      rank=1
      [ $stage = composite ] && rank=2
      tag="$work/fault-$stage-$$"
      set +e
      timeout 60 mpirun --oversubscribe --allow-run-as-root -np 3 "$strata" render $(scene_args lattice) "${common[@]}" \
        --projectors 2 --compositors 1 --set parallel.part_segments=50 --set parallel.fail_rank=$rank \
        --set parallel.fail_stage=$stage -o "$tag" > "$tag.log" 2>&1 &
      launcher=$!
      watch_ranks
      set -e
      msg=$(cat "$tag.log")
      [ -n "$last" ] || { echo "ranks still running after 60 s ($stage)"; exit 1; }
      [ $status -ne 0 ] || { echo "a failing rank must fail the run ($stage)"; exit 1; }
      took=$(awk -v a="$first" -v b="$last" 'BEGIN { printf "%.2f", b - a }')
      awk -v d="$took" 'BEGIN { exit !(d <= 2.0) }' || { echo "the ranks took ${took}s to stop after the first ended ($stage)"; exit 1; }
      if [ $stage = exchange ]; then
        [[ $msg =~ rank\ $rank ]] && [[ $msg =~ (signal 9|exiting improperly) ]] || { echo "no word of the killed rank: $msg"; exit 1; }
      else
        [[ $msg =~ rank\ $rank.*injected\ failure\ at\ stage\ \'$stage\' ]] || { echo "no clear message ($stage): $msg"; exit 1; }
        [ "$(echo "$msg" | grep -c "strata: error")" -eq 1 ] || { echo "the error must be printed once ($stage): $msg"; exit 1; }
      fi
      echo "ok: failure at $stage stopped every rank within ${took}s of the first"
    done
    # A compositor's device lost (injected at its second submission): the run ends with the compositor's
    # word for it, every rank stopped, within the same minute.
    tag="$work/fault-device-lost-$$"
    set +e
    timeout 60 mpirun --oversubscribe --allow-run-as-root -np 3 "$strata" render $(scene_args lattice) "${common[@]}" \
      --projectors 2 --compositors 1 --set render.sorter=bitonic --set render.compositor=sampled \
      --set render.lose_device_after=2 -o "$tag" > "$tag.log" 2>&1 &
    launcher=$!
    watch_ranks
    set -e
    [ -n "$last" ] || { echo "ranks still running after 60 s (device lost)"; exit 1; }
    msg=$(cat "$tag.log")
    [ $status -ne 0 ] && [ $status -ne 124 ] || { echo "a lost device must fail the run, within 60 s (status $status): $msg"; exit 1; }
    [[ $msg =~ rank\ 2.*the\ Vulkan\ device\ was\ lost ]] || { echo "no word of the lost device: $msg"; exit 1; }
    echo "ok: a compositor's lost device ended the run" ;;
  devices)
    # Ranks that need a Vulkan device take the node's devices by node-local rank, round-robin: here two
    # compositors, and a node whose devices may be fewer (this machine: lavapipe alone), which is said
    # once. render.device (--device) names one for every rank, and nothing is said. The record names each
    # rank's device (none for the projection rank).
    dev=(--set image.width=48 --set image.height=40 --set "render.tiles=[3, 2]" --set render.warmup=0 --set render.sorter=cpu
         --set render.compositor=exact)
    for how in local_rank named; do
      named=()
      [ $how = named ] && named=(--device llvmpipe)
      # shellcheck disable=SC2046
      run_mpi 3 render $(scene_args lattice) "${dev[@]}" "${named[@]}" --projectors 1 --compositors 2 -o "$work/devices-$how" \
        > /dev/null 2> "$work/devices-$how.log"
      /usr/bin/python3 - "$work/devices-$how.json" "$work/devices-$how.log" $how <<'PY'
import json, re, sys
rec, log, how = json.load(open(sys.argv[1])), open(sys.argv[2]).read(), sys.argv[3]
devices = [r["device"] for r in rec["ranks"]]
assert devices[0] is None, devices
assert all(d for d in devices[1:]), devices
assert rec["provenance"]["vulkan_device"]["name"] == devices[1], (rec["provenance"]["vulkan_device"], devices)
warnings = re.findall(r"strata: warning: (\d+) ranks on node \S+ need a Vulkan device and it has (\d+)", log)
if how == "named":
    assert "llvmpipe" in devices[1] and devices[1] == devices[2], devices
    assert not warnings, log
elif devices[1] == devices[2]:
    assert warnings == [("2", "1")], log
else:
    assert not warnings, log
print(f"ok: devices {how}: {devices}" + (f", warned {warnings}" if warnings else ""))
PY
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
  device_frames)
    # One process, several frames (parallel.frames), the vulkan projector with a device sorter and
    # compositor: every frame stays on the device, as a single frame's run does, and each frame's image is
    # the CPU projector's (scalar, the same device sort and compositing) within 1e-5.
    dev=(--set image.width=40 --set image.height=36 --set "render.tiles=[2, 2]" --set render.sorter=radix
         --set render.compositor=sampled --set render.warmup=1 --set parallel.frames=3 --set parallel.orbit=9)
    "$strata" render $(scene_args lattice) "${dev[@]}" --set render.projector.name=vulkan -o "$work/dev" > /dev/null
    "$strata" render $(scene_args lattice) "${dev[@]}" --set render.projector.name=scalar -o "$work/host" > /dev/null
    for f in 0 1 2; do
      "$strata" compare "$work/dev_$f.exr" "$work/host_$f.exr" | /usr/bin/python3 -c '
import json, sys
a = json.load(sys.stdin)
assert a["max_abs"] <= 1e-5, a
print("ok: frame", sys.argv[1], "max error", a["max_abs"])' "$f"
    done
    /usr/bin/python3 - "$work/dev.json" "$work/host.json" <<'PY'
import json, sys
dev, host = (json.load(open(p)) for p in sys.argv[1:])
assert dev["work"]["lists"].startswith("on the device"), dev["work"].get("lists")
assert dev["stats"]["segments"] == host["stats"]["segments"] and dev["stats"]["covered_pixels"] == host["stats"]["covered_pixels"]
# The last frame's traffic: nothing of the lists goes up (the mesh went with the first frame), the colours come back.
up = sum(p["host_to_device_bytes"] for p in dev["work"]["phases"].values())
assert up < dev["stats"]["segments"] * 16 / 10, (up, dev["stats"]["segments"])
assert host["work"]["phases"]["upload"]["host_to_device_bytes"] >= host["stats"]["segments"] * 16
print("ok: whole-device frames: last frame", up, "bytes up for", dev["stats"]["segments"], "segments; period", dev["period"])
PY
    ;;
esac
