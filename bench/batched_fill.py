#!/usr/bin/python3
"""What binning cells by batch saves a whole-device frame cut into batches (the vulkan projector).

A frame whose lists do not fit one device batch is projected batch by batch. Before binning, each batch's
fill ran every cell of the mesh (one invocation a cell, culled against the batch's pixel box); with it,
the frame writes each cell's pixel box once and each batch's fill runs only the cells project_bin.comp
found meeting the batch. This runs two builds (OLD without binning, NEW with it) on the same frames:
the whole frame on the device (vulkan projector, radix on the device, exact compositor), cut into batches
by render.batch_segments, and the same frame in one batch for scale. Each row: the projector's GPU
seconds by pass (count, bin, fill) and the project phase (wall), medians of interleaved repetitions after
one warm-up frame; the images of OLD and NEW compared (they must be identical).

On lavapipe these are a CPU emulation's seconds, not a GPU's; the ratio is what carries over, roughly.

usage: bench/batched_fill.py OLD_STRATA NEW_STRATA OUT_DIR [--reps N]
       bench/batched_fill.py --summary JSON MD   (the table again from a run's JSON)
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = {
    "default (24³ lattice, 83 k cells) 512²": f"{ROOT}/configs/default.toml",
    "pulley (as in tests/data) 512²": None,
}
CUTS = [0, 800000, 200000]


def scene_file(name):
    if SCENES[name]:
        return SCENES[name]
    f = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
    f.write(f'[mesh]\npath = "{ROOT}/tests/data/pulley.vtk"\n[image]\nwidth = 512\nheight = 512\n[render]\ntiles = [4, 4]\n')
    f.close()
    return f.name


def run(strata, scene, cut, out):
    sets = ['render.projector.name="vulkan"', 'render.sorter.name="radix"', 'render.compositor.name="exact"',
            "render.warmup=1", f"render.batch_segments={cut}"]
    cmd = [strata, "render", scene, "-o", out] + [a for s in sets for a in ("--set", s)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {(p.stderr or p.stdout).strip()}")
    with open(out + ".json") as f:
        rec = json.load(f)
    rep = rec["modules"]["projector"]["report"]
    by_pass = rep["device_seconds_by_pass"]
    return {"project": rec["phases"]["project"], "count": by_pass["count"], "bin": by_pass.get("bin", 0.0),
            "fill": by_pass["fill"], "batches": rep["batches_in_arrival_order"] + rep["batches_in_visiting_order"],
            "cells_filled": rep.get("cells_filled"), "segments": rec["stats"]["segments"], "cells": rec["stats"]["tets"]}


def main():
    args = sys.argv[1:]
    if args[:1] == ["--summary"]:
        with open(args[1]) as f:
            write_summary(json.load(f), args[2])
        return
    reps = 3
    if "--reps" in args:
        i = args.index("--reps")
        reps = int(args[i + 1])
        del args[i:i + 2]
    old, new, out_dir = args
    os.makedirs(out_dir, exist_ok=True)
    git = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    result = {"git": git, "cpu_count": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
              "load_before": os.getloadavg(), "reps": reps, "rows": []}
    samples = {}
    for rep in range(reps):
        for name in SCENES:
            scene = scene_file(name)
            for cut in CUTS:
                for label, strata in (("old", old), ("new", new)):
                    if cut == 0 and label == "old":
                        continue  # one batch: nothing to bin, the same code in both
                    prefix = f"{out_dir}/{label}-{list(SCENES).index(name)}-{cut}"
                    r = run(strata, scene, cut, prefix)
                    samples.setdefault((name, cut, label), []).append(r)
                    print(f"[{rep + 1}/{reps}] {name} cut {cut} {label}: fill {r['fill']:.3f} s, bin {r['bin']:.3f} s, "
                          f"project {r['project']:.3f} s, {r['batches']} batches", flush=True)
            if not SCENES[name]:
                os.unlink(scene)
    for name in SCENES:
        for cut in CUTS:
            for label in ("old", "new"):
                rs = samples.get((name, cut, label))
                if not rs:
                    continue
                row = {"scene": name, "batch_segments": cut, "build": label, "batches": rs[0]["batches"],
                       "segments": rs[0]["segments"], "cells": rs[0]["cells"], "cells_filled": rs[0]["cells_filled"]}
                for k in ("project", "count", "bin", "fill"):
                    row[k] = statistics.median(r[k] for r in rs)
                result["rows"].append(row)
            if cut:
                a = f"{out_dir}/old-{list(SCENES).index(name)}-{cut}.exr"
                b = f"{out_dir}/new-{list(SCENES).index(name)}-{cut}.exr"
                p = subprocess.run([new, "compare", a, b], capture_output=True, text=True)
                result.setdefault("images", []).append({"scene": name, "batch_segments": cut, "old_against_new": json.loads(p.stdout)})
    result["load_after"] = os.getloadavg()
    with open(f"{out_dir}/batched-fill.json", "w") as f:
        json.dump(result, f, indent=1)
    write_summary(result, f"{out_dir}/batched-fill.md")
    print(f"wrote {out_dir}/batched-fill.json and .md")


def write_summary(r, path):
    rows = r["rows"]
    lines = ["# Binning cells by batch: a whole-device frame cut into batches, before and after", "",
             f"- git: {r['git']} (NEW; OLD is the build before binning); {r['cpu_count']} CPUs; {r['date']}",
             f"- load average before {tuple(round(x, 2) for x in r['load_before'])}, after {tuple(round(x, 2) for x in r['load_after'])}",
             f"- medians of {r['reps']} interleaved repetitions, the timed frame after one warm-up; vulkan projector, radix "
             "on the device, exact compositor; `bench/batched_fill.py`",
             "- device: lavapipe, this host's CPU cores: a CPU emulation's seconds, not a GPU's", "",
             "| scene | batch_segments | build | batches | cells | cells filled | count GPU s | bin GPU s | fill GPU s | fill: OLD/NEW | project s (wall) |",
             "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for row in rows:
        old = next((o for o in rows if o["scene"] == row["scene"] and o["batch_segments"] == row["batch_segments"] and o["build"] == "old"), None)
        ratio = f"{old['fill'] / row['fill']:.2f}" if old and row["build"] == "new" else ""
        filled = f"{row['cells_filled']:,}" if row.get("cells_filled") is not None else "every cell each batch"
        cut = row["batch_segments"] or "0 (one batch)"
        lines.append(f"| {row['scene']} | {cut} | {row['build']} | {row['batches']} | {row['cells']:,} | {filled} | {row['count']:.3f} | "
                     f"{row['bin']:.3f} | {row['fill']:.3f} | {ratio} | {row['project']:.3f} |")
    lines.append("")
    for im in r.get("images", []):
        c = im["old_against_new"]
        lines.append(f"- {im['scene']}, batch_segments {im['batch_segments']}: OLD against NEW image max abs {c['max_abs']}, RMSE {c['rmse']}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
