#!/usr/bin/python3
"""The host's part of a frame at 1024², two builds side by side (OLD, NEW).

On a GPU a whole-device frame of the issue's size should take tens of milliseconds, so what the host does
around the kernels (reading counts back, planning batches, copying colours out, assembling the image)
is a share of the frame there that lavapipe's seconds hide. This measures it where it can be measured:
per phase, the wall seconds less the kernels' GPU-timestamp seconds (what is left is the host's work and
the submissions' latency), and the assemble phase, which is the host's alone. Frames: the whole frame on
the device (vulkan projector, bucketed on the device or radix, exact compositor) of a small lattice at 1024²
(so 1 M lists but little GPU work), and a CPU frame (halfspace8, cpu sorter and compositor) of the same scene.
The timed frame after one warm-up; medians of interleaved repetitions; lavapipe is the device.

usage: bench/host_overhead.py OLD_STRATA NEW_STRATA OUT_DIR [--reps N]
"""
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = ["mesh.cells=8", "image.width=1024", "image.height=1024", "render.warmup=1"]
FRAMES = {
    "whole device (vulkan, bucketed on the device, exact)": ['render.projector.name="vulkan"', 'render.sorter.name="bucketed"',
                                                             'render.sorter.placement="device"', 'render.compositor.name="exact"'],
    "whole device (vulkan, radix, exact)": ['render.projector.name="vulkan"', 'render.sorter.name="radix"',
                                            'render.compositor.name="exact"'],
    "CPU (halfspace8, cpu, cpu)": ['render.projector.name="halfspace8"', 'render.sorter.name="cpu"', 'render.compositor.name="cpu"'],
}
PHASES = ["project", "sort", "composite", "assemble"]


def run(strata, sets, out):
    cmd = [strata, "render", f"{ROOT}/configs/default.toml", "-o", out] + [a for s in SCENE + sets for a in ("--set", s)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {(p.stderr or p.stdout).strip()}")
    with open(out + ".json") as f:
        rec = json.load(f)
    work = rec.get("work", {}).get("phases", {})
    row = {}
    for ph in PHASES:
        wall = rec["phases"][ph]
        gpu = work.get(ph, {}).get("gpu_seconds", 0.0)
        row[ph] = {"wall": wall, "gpu": gpu, "host": wall - gpu}
    row["host_total"] = sum(row[ph]["host"] for ph in PHASES)
    # Every byte the frame brought back from the device, the statistics' copy included.
    row["back_bytes"] = sum(w.get("device_to_host_bytes", 0) for w in work.values()) + \
        rec.get("work", {}).get("statistics_copy", {}).get("device_to_host_bytes", 0)
    return row


def main():
    args = sys.argv[1:]
    reps = 3
    if "--reps" in args:
        i = args.index("--reps")
        reps = int(args[i + 1])
        del args[i:i + 2]
    old, new, out_dir = args
    os.makedirs(out_dir, exist_ok=True)
    git = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    result = {"git": git, "cpu_count": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
              "load_before": os.getloadavg(), "reps": reps, "scene": SCENE, "rows": []}
    samples = {}
    for rep in range(reps):
        for name, sets in FRAMES.items():
            for label, strata in (("old", old), ("new", new)):
                r = run(strata, sets, f"{out_dir}/{label}")
                samples.setdefault((name, label), []).append(r)
                print(f"[{rep + 1}/{reps}] {name} {label}: host {1000 * r['host_total']:.1f} ms, assemble "
                      f"{1000 * r['assemble']['wall']:.1f} ms", flush=True)
    for (name, label), rs in samples.items():
        row = {"frame": name, "build": label, "host_total_ms": 1000 * statistics.median(r["host_total"] for r in rs),
               "back_bytes": statistics.median(r["back_bytes"] for r in rs)}
        for ph in PHASES:
            row[ph] = {k: 1000 * statistics.median(r[ph][k] for r in rs) for k in ("wall", "gpu", "host")}
        result["rows"].append(row)
    result["load_after"] = os.getloadavg()
    with open(f"{out_dir}/host-overhead.json", "w") as f:
        json.dump(result, f, indent=1)
    lines = ["# The host's part of a frame at 1024²: OLD and NEW builds", "",
             f"- git: {git} (NEW); {result['cpu_count']} CPUs; {result['date']}",
             f"- load average before {tuple(round(x, 2) for x in result['load_before'])}, after "
             f"{tuple(round(x, 2) for x in result['load_after'])}",
             f"- the default scene with {', '.join(SCENE)}; medians of {reps} interleaved repetitions of the timed frame; "
             "`bench/host_overhead.py`",
             "- per phase: wall ms less GPU-timestamp ms (the host's work and the submissions' latency); lavapipe is the device, so the "
             "GPU ms are a CPU emulation's and only the host's part is a figure",
             "- bytes back: every byte of the frame from the device to the host (the image's colours are 16 B a pixel, 16,777,216 B)", "",
             "| frame | build | project host ms | sort host ms | composite host ms | assemble ms | host ms in all | project GPU ms | bytes back |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for row in result["rows"]:
        lines.append(f"| {row['frame']} | {row['build']} | {row['project']['host']:.1f} | {row['sort']['host']:.1f} | "
                     f"{row['composite']['host']:.1f} | {row['assemble']['wall']:.1f} | {row['host_total_ms']:.1f} | {row['project']['gpu']:.1f} | "
                     f"{row['back_bytes']:,.0f} |")
    with open(f"{out_dir}/host-overhead.md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {out_dir}/host-overhead.md and .json")


if __name__ == "__main__":
    main()
