#!/usr/bin/env bash
# Overlapped uploads (render.overlap_uploads) against one upload after another, on frames of many device
# batches: the default lattice at SIZE² (default 1024) with CELLS cells (default 48), a device sorter
# (SORTERS, default "radix bitonic") and the sampled compositor, batches of BATCH segments (default
# 1000000), in both memory modes. Each configuration renders FRAMES (default 5) timed frames after one
# warm-up in one process (the pipeline of parallel.frames, so the run record has its `period`), REPS
# (default 3) times with overlap on and off interleaved; the medians go to
# bench/results/overlap-uploads.{json,md} with the load average of each run. On lavapipe the device is
# this CPU, so a batch's upload overlaps its predecessor's sort on the same two cores, and in staged mode
# its copy runs on the compute queue (lavapipe's one queue) after the kernels: a CPU emulation, not a
# GPU's copy engine beside its compute units.
# Usage: bench/overlap_uploads.sh [STRATA]
set -euo pipefail
strata=${1:-build/strata}
size=${SIZE:-1024} cells=${CELLS:-48} batch=${BATCH:-1000000} frames=${FRAMES:-5} reps=${REPS:-3}
out=bench/results
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$work/xdg}
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
for ((rep = 1; rep <= reps; rep++)); do
  for sorter in ${SORTERS:-radix bitonic}; do
    for memory in mapped staged; do
      for overlap in true false; do
        echo "== repetition $rep of $reps: $sorter, $memory, overlap $overlap (load $(cut -d' ' -f1 /proc/loadavg))" >&2
        "$strata" render configs/default.toml --set "mesh.cells=$cells" --set image.width=$size --set image.height=$size \
          --set render.sorter.name=$sorter --set render.compositor=sampled --set render.memory=\"$memory\" \
          --set render.batch_segments=$batch --set render.overlap_uploads=$overlap --set render.warmup=1 \
          --set parallel.frames=$frames --set parallel.orbit=1 -o "$work/$sorter-$memory-$overlap-r$rep" > /dev/null
        rm -f "$work/$sorter-$memory-$overlap-r$rep"_*.exr "$work/$sorter-$memory-$overlap-r$rep"_*.png
      done
    done
  done
done
/usr/bin/python3 - "$work" "$out" <<'PYEOF'
import glob, json, os, statistics, sys
work, out = sys.argv[1:]
rows = {}
for f in sorted(glob.glob(os.path.join(work, "*-r*.json"))):
    r = json.load(open(f))
    name = os.path.basename(f)[:-5].rsplit("-r", 1)[0]
    sorter, memory, overlap = name.split("-")
    frames = [fr for fr in r["ranks"][0]["frames"] if fr["frame"] >= 0]
    upload = statistics.median(fr.get("upload", 0.0) for fr in frames)
    rows.setdefault((sorter, memory), {}).setdefault(overlap, []).append(
        {"period": r["period"], "upload": upload, "load": r["provenance"]["load_average"], "batches": r["tiles"]["batches"],
         "overlapped": r["work"]["uploads"]["overlapped_batches"], "queue": r["work"]["uploads"]["transfer_queue"],
         "segments": r["stats"]["segments"], "commit": r["provenance"]["git_commit"], "device": r["provenance"]["vulkan_device"]["name"]})
first = next(iter(next(iter(rows.values())).values()))[0]
lines = ["# Overlapped uploads (bench/overlap_uploads.sh)", "",
         f"The frame's period (the run record's `period`, median over its timed frames) and the frame's `upload` step (the "
         f"time it waited on uploads) with render.overlap_uploads on and off, medians of the repetitions, interleaved. "
         f"Device {first['device']} (lavapipe: this CPU; a CPU emulation of the overlap, not a GPU's copy engine), transfer "
         f"queue: {first['queue']}; {first['segments']:,} segments a frame in {first['batches']} batches. Commit "
         f"{first['commit'][:12]}.", "",
         "| sorter | memory | period s, overlap on | off | on / off | upload s, on | off | batches overlapped | load averages |",
         "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
summary = []
for (sorter, memory), by in sorted(rows.items()):
    med = {k: statistics.median(x["period"] for x in v) for k, v in by.items()}
    up = {k: statistics.median(x["upload"] for x in v) for k, v in by.items()}
    loads = " ".join(f"{x['load']:.2f}" for v in by.values() for x in v)
    lines.append(f"| {sorter} | {memory} | {med['true']:.3f} | {med['false']:.3f} | {med['true'] / med['false']:.3f} | "
                 f"{up['true']:.3f} | {up['false']:.3f} | {by['true'][0]['overlapped']} | {loads} |")
    summary.append({"sorter": sorter, "memory": memory, "period_on": med["true"], "period_off": med["false"],
                    "upload_on": up["true"], "upload_off": up["false"], "runs": by})
text = "\n".join(lines) + "\n"
open(os.path.join(out, "overlap-uploads.md"), "w").write(text)
json.dump(summary, open(os.path.join(out, "overlap-uploads.json"), "w"), indent=1)
print(text)
PYEOF
