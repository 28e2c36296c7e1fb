#!/usr/bin/python3
"""Issue 22's frame at full size on whatever device this machine has: the 15.7 M-cell lattice (138³ × 6) at
1024², the whole frame on the device (vulkan projector, a device sorter, the exact compositor) against the
same sorter and compositor fed by the default CPU projector, one frame each with no warm-up (so each frame
includes its mesh upload and its shaders' first compilation). It checks what only a frame this large
reaches (181 M segments, cells past one binding on a device whose range is 128 MiB, tens of batches there)
and writes what each frame took; on lavapipe the times are a CPU emulation's and no GPU figure.

usage: bench/lattice_scale_check.py BUILD_DIR OUT_DIR [--cells N] [--size S] [--sorter NAME]
writes OUT_DIR/lattice-scale.md and .json
"""
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def render(build, sets, out):
    cmd = [f"{build}/strata", "render", f"{ROOT}/configs/default.toml", "-o", out] + [a for s in sets for a in ("--set", s)]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {(p.stderr or p.stdout).strip()}")
    with open(out + ".json") as f:
        return json.load(f), wall


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        sys.exit(__doc__)
    build, out_dir = args[0], args[1]
    opt = lambda k, d: args[args.index(k) + 1] if k in args else d
    cells, size, sorter = int(opt("--cells", "138")), int(opt("--size", "1024")), opt("--sorter", "radix")
    os.makedirs(out_dir, exist_ok=True)
    git = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                           text=True).stdout.strip() != ""
    common = [f"mesh.cells={cells}", f"image.width={size}", f"image.height={size}", f'render.sorter.name="{sorter}"',
              'render.compositor.name="exact"', "render.warmup=0"]
    result = {"git": git + ("+dirty" if dirty else ""), "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
              "cpu_count": os.cpu_count(), "load_before": os.getloadavg(), "cells": cells, "size": size, "sorter": sorter,
              "runs": {}}
    tmp = tempfile.mkdtemp()
    for name, extra in (("whole device", ['render.projector.name="vulkan"']), ("cpu projection", [])):
        print(f"{name}: rendering", flush=True)
        rec, wall = render(build, common + extra, f"{tmp}/{name.replace(' ', '_')}")
        work = rec.get("work", {}).get("phases", {})
        proj = rec["modules"]["projector"]
        result["runs"][name] = {
            "projector": proj["name"], "wall_s": wall, "phases": rec["phases"], "stats": rec["stats"],
            "batches": rec["tiles"]["batches"], "lists": rec.get("work", {}).get("lists", "host projection, lists uploaded"),
            "host_to_device_bytes": {p: w["host_to_device_bytes"] for p, w in work.items()},
            "device_to_host_bytes": {p: w["device_to_host_bytes"] for p, w in work.items()},
            "gpu_seconds": {p: w["gpu_seconds"] for p, w in work.items()},
            "cell_bindings": proj.get("report", {}).get("cell_bindings"),
            "projector_gpu_s_by_pass": proj.get("report", {}).get("device_seconds_by_pass"),
            "device": rec["provenance"].get("vulkan_device", {}).get("name"),
            "kernel_bytes_peak": rec["provenance"].get("vulkan_device", {}).get("memory", {}).get("kernel_bytes_peak")}
    cmp = subprocess.run([f"{build}/strata", "compare", f"{tmp}/cpu_projection.exr", f"{tmp}/whole_device.exr"],
                         capture_output=True, text=True)
    result["image_difference"] = json.loads(cmp.stdout) if cmp.returncode == 0 else {"error": cmp.stderr.strip()}
    result["load_after"] = os.getloadavg()
    with open(f"{out_dir}/lattice-scale.json", "w") as f:
        json.dump(result, f, indent=1)
    with open(f"{out_dir}/lattice-scale.md", "w") as f:
        f.write(markdown(result))
    print(f"{out_dir}/lattice-scale.md")


def markdown(r):
    wd, cpu = r["runs"]["whole device"], r["runs"]["cpu projection"]
    dev = wd["device"] or "?"
    L = [f"# The {r['cells']}³-cell lattice at {r['size']}², the whole frame on the device", "",
         f"- git: {r['git']}; device: {dev}; {r['cpu_count']} CPUs; {r['date']}",
         f"- load average before {tuple(round(x, 2) for x in r['load_before'])}, after "
         f"{tuple(round(x, 2) for x in r['load_after'])}",
         f"- one frame each, no warm-up (mesh upload and shader compilation inside it); sorter `{r['sorter']}`, "
         "exact compositor; `bench/lattice_scale_check.py`", ""]
    if "(CPU)" in dev or "llvmpipe" in dev:
        L += ["The device is lavapipe, this host's CPU cores: the times are a CPU emulation's, a check that the frame runs "
              "at full size, not a GPU figure.", ""]
    L += ["| frame | projector | frame s (phases summed) | project s | sort s | composite s | batches | segments | covered pixels "
          "| host→device B | device→host B | cell bindings |",
          "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, x in r["runs"].items():
        ph = x["phases"]
        L.append(f"| {name} | {x['projector']} | {sum(ph.values()):.1f} | {ph['project']:.1f} | {ph['sort']:.1f} | "
                 f"{ph['composite']:.1f} | {x['batches']} | {x['stats']['segments']:,} | {x['stats']['covered_pixels']:,} | "
                 f"{sum(x['host_to_device_bytes'].values()):,} | {sum(x['device_to_host_bytes'].values()):,} | "
                 f"{x['cell_bindings'] if x['cell_bindings'] is not None else ''} |")
    d = r["image_difference"]
    same = wd["stats"]["segments"] == cpu["stats"]["segments"] and wd["stats"]["covered_pixels"] == cpu["stats"]["covered_pixels"]
    L += ["", f"Images: whole device against CPU projection, max abs {d.get('max_abs')}, RMSE {d.get('rmse')} "
          f"(the issue allows 1e-5); segments and covered pixels {'the same' if same else 'DIFFERENT'}.",
          f"Whole device: {wd['lists']}; its host→device bytes include the mesh's first upload; the vulkan projector's "
          f"GPU seconds by pass {wd['projector_gpu_s_by_pass']}; peak kernel memory {wd['kernel_bytes_peak']:,} B.", ""]
    return "\n".join(L)


if __name__ == "__main__":
    main()
