#!/usr/bin/python3
"""The vulkan projector beside the CPU projectors, and the whole frame on the device (issue 22).

Part A, projection: the projector benchmark's scenes at 1024² (as1_assembly, pulley, the 3 M-cell lattice),
each projector's `project` phase from `strata render` run records (host sorter and compositor, so the
vulkan projector's lists come back to the host and its phase includes that download), segments/s, and
for the vulkan projector the bytes its kernels read and wrote per segment (`work.phases.project`).
Part B, the whole frame: a scene at 512² with a device sorter (bucketed, placement = device) and the
exact compositor, projected by `scalar` on the host (lists uploaded) or by `vulkan` (lists never leave the
device; with its default list_order, lists as filled, and with list_order = visiting); the timed frame after one warm-up frame (in one process the phases run one after another, so their
sum is the frame's time; `parallel.frames` would run the distributed pipeline, which projects through the
host interface) and the bytes that crossed each way in it.

Repetitions are interleaved (every configuration once, then again), the median kept; the load average is
read before and after. On lavapipe the device is the same two CPU cores: the vulkan projector's figures
there are a CPU emulation of a GPU kernel, not a GPU's.

usage: bench/device_projection.py BUILD_DIR OUT_DIR [--reps N] [--scenes a,b] [--frame-scene s]
(scenes: lattice80, as1_assembly, pulley; default as1_assembly,pulley and the whole frame on pulley, since on
lavapipe one vulkan-projected frame of the 3 M-cell lattice at 1024² takes minutes)
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scene_text(name, size):
    mesh = ('[mesh]\ngenerate = "lattice"\ncells = 80\n' if name == "lattice80" else
            f'[mesh]\npath = "{ROOT}/tests/data/{name}.vtk"\n')
    return mesh + f"[image]\nwidth = {size}\nheight = {size}\n[render]\ntiles = [4, 4]\n"


def run(build, text, sets, out):
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(text)
    cmd = [f"{build}/strata", "render", f.name, "-o", out] + [a for s in sets for a in ("--set", s)]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    os.unlink(f.name)
    if p.returncode != 0:
        return {"error": (p.stderr or p.stdout).strip().splitlines()[-1:], "wall": time.time() - t0}
    with open(out + ".json") as f:
        return json.load(f)


def projector_runs(cpu_projectors):
    host = ['render.sorter.name="cpu"', 'render.compositor.name="cpu"']
    return [(p, [f'render.projector.name="{p}"'] + host) for p in cpu_projectors + ["vulkan"]]


def frame_runs():
    dev = ['render.sorter.name="bucketed"', 'render.sorter.placement="device"', 'render.compositor.name="exact"']
    # The vulkan projector twice: its default leaves the lists as filled for this exact sorter; `visiting`
    # puts them in visiting order first (the rank sort and gather), as a sorter that reads the order needs.
    return [(p, [f'render.projector.name="{p}"'] + dev) for p in ["scalar", "vulkan"]] + \
        [("vulkan, list_order = visiting", ['render.projector.name="vulkan"', 'render.projector.list_order="visiting"'] + dev)]


def summarise_projection(rec):
    if "error" in rec:
        return {"error": rec["error"]}
    seg = rec["stats"]["segments"]
    out = {"project_s": rec["phases"]["project"], "segments": seg, "covered_pixels": rec["stats"]["covered_pixels"],
           "segments_per_s": seg / rec["phases"]["project"] if rec["phases"]["project"] else None}
    w = rec.get("work", {}).get("phases", {}).get("project")
    if w and rec["modules"]["projector"]["name"] == "vulkan":
        rep = rec["modules"]["projector"].get("report", {})
        out.update({"kernel_bytes_per_segment": (w["bytes_read"] + w["bytes_written"]) / max(seg, 1),
                    "gpu_s": rep.get("device_seconds"), "lists": rec["work"].get("lists")})
    return out


def summarise_frame(rec):
    if "error" in rec:
        return {"error": rec["error"]}
    w = rec["work"]["phases"]
    rep = rec["modules"]["projector"].get("report", {})
    return {"frame_s": sum(rec["phases"].values()), "phases": rec["phases"], "segments": rec["stats"]["segments"],
            "projector_gpu_s_by_pass": rep.get("device_seconds_by_pass"),
            "host_to_device_bytes": sum(w[p]["host_to_device_bytes"] for p in w),
            "device_to_host_bytes": sum(w[p]["device_to_host_bytes"] for p in w),
            "lists": rec["work"].get("lists", "host projection, lists uploaded")}


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        sys.exit(__doc__)
    build, out_dir = args[0], args[1]
    reps = int(args[args.index("--reps") + 1]) if "--reps" in args else 2
    opt = lambda k, d: args[args.index(k) + 1] if k in args else d
    os.makedirs(out_dir, exist_ok=True)
    env_load = lambda: os.getloadavg()
    git = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                           text=True).stdout.strip() != ""
    devices = subprocess.run([f"{build}/strata", "devices"], capture_output=True, text=True).stdout.strip().splitlines()
    cpu = ["scalar", "avx2", "halfspace8"]
    scenes = opt("--scenes", "as1_assembly,pulley").split(",")
    frame_scene = opt("--frame-scene", "pulley")
    result = {"git": git + ("+dirty" if dirty else ""), "device": devices[:1], "cpu_count": os.cpu_count(),
              "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), "load_before": env_load(),
              "repetitions": reps, "projection": {}, "frame": {}}
    tmp = tempfile.mkdtemp()
    for rep in range(reps):
        for scene in scenes:
            for name, sets in projector_runs(cpu):
                print(f"[rep {rep + 1}/{reps}] projection {scene} {name}", flush=True)
                r = summarise_projection(run(build, scene_text(scene, 1024), sets, f"{tmp}/p"))
                result["projection"].setdefault(scene, {}).setdefault(name, []).append(r)
        for name, sets in frame_runs():
            print(f"[rep {rep + 1}/{reps}] whole frame {frame_scene} 512² {name}", flush=True)
            r = summarise_frame(run(build, scene_text(frame_scene, 512), sets, f"{tmp}/f"))
            result["frame"].setdefault(frame_scene, {}).setdefault(name, []).append(r)
    result["load_after"] = env_load()
    with open(f"{out_dir}/device-projection.json", "w") as f:
        json.dump(result, f, indent=1)
    with open(f"{out_dir}/device-projection.md", "w") as f:
        f.write(markdown(result))
    print(f"{out_dir}/device-projection.md")


def med(rows, key):
    vals = [r[key] for r in rows if r.get(key) is not None and "error" not in r]
    return statistics.median(vals) if vals else None


def markdown(r):
    L = ["# The vulkan projector and the whole frame on the device", "",
         f"- git: {r['git']}; device: {', '.join(r['device'])}; {r['cpu_count']} CPUs",
         f"- date: {r['date']}; load average before {tuple(round(x, 2) for x in r['load_before'])}, "
         f"after {tuple(round(x, 2) for x in r['load_after'])}",
         f"- medians of {r['repetitions']} interleaved repetitions; `bench/device_projection.py`", "",
         "On lavapipe the Vulkan device is this host's CPU cores: the vulkan projector's figures here are a CPU "
         "emulation of its kernels, not a GPU's; they show it correct and what it costs there, not what a GPU does.", "",
         "## Projection (1024², host sorter and compositor: the vulkan projector's lists come back to the host, "
         "inside its `project` phase)", "",
         "| scene | projector | project s | segments | M segments/s | × scalar | kernel B/segment |",
         "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for scene, by in r["projection"].items():
        base = med(by.get("scalar", []), "project_s")
        for name, rows in by.items():
            errs = [x["error"] for x in rows if "error" in x]
            if errs:
                L.append(f"| {scene} | {name} | refused: {errs[0]} | | | | |")
                continue
            s, seg = med(rows, "project_s"), med(rows, "segments")
            bps = med(rows, "kernel_bytes_per_segment")
            L.append(f"| {scene} | {name} | {s:.3f} | {int(seg):,} | {seg / s / 1e6:.1f} | "
                     f"{(base / s if base else float('nan')):.2f} | {'' if bps is None else f'{bps:.0f}'} |")
    L += ["", "## Whole frame (512², bucketed on the device + exact compositor; one process, the timed frame's phases summed)", "",
          "| scene | projector | lists | frame s | project s | sort s | composite s | host→device B/frame | device→host B/frame | segments | projector GPU s: count, fill, rank sort, gather |",
          "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for scene, by in r["frame"].items():
        for name, rows in by.items():
            ok = [x for x in rows if "error" not in x]
            if not ok:
                L.append(f"| {scene} | {name} | refused: {rows[0]['error']} | | | | | | | | |")
                continue
            ph = lambda k: statistics.median(x["phases"][k] for x in ok)
            passes = [x.get("projector_gpu_s_by_pass") for x in ok]
            gpu = "" if not all(passes) else ", ".join(
                f"{statistics.median(p[k] for p in passes):.3f}" for k in ("count", "fill", "rank_sort", "gather"))
            L.append(f"| {scene} | {name} | {ok[0]['lists']} | {med(ok, 'frame_s'):.3f} | {ph('project'):.3f} | "
                     f"{ph('sort'):.3f} | {ph('composite'):.3f} | {med(ok, 'host_to_device_bytes'):,.0f} | "
                     f"{med(ok, 'device_to_host_bytes'):,.0f} | {int(med(ok, 'segments')):,} | {gpu} |")
    L += ["", "Bytes per frame are the timed frame's (the mesh went up in the warm-up frame). With `scalar` the "
          "segments go up every frame; with `vulkan` no segment, offset or class table crosses (the offsets are "
          "scanned and the sorts' class tables built on the device): the camera, the list map, the transfer "
          "function, the compositor's table of lists past its window and the lists the sorts' thread class hands "
          "back go up, and the counts, those hand-backs and the colours come back. With list_order = visiting the "
          "lists are put in visiting order on the device first (a rank sort of 16 B keys and a gather); the "
          "default spares that for an exact sorter, whose result is the same image bit for bit "
          "(`DeviceFrame.ListsLeftAsFilledGiveEveryExactSorterTheVisitingOrdersImage`).", ""]
    return "\n".join(L)


if __name__ == "__main__":
    main()
