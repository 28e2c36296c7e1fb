#!/usr/bin/python3
"""The benchmark report, from the results files alone: charts (PNG), index.md and a self-contained
index.html. Usage: report.py RESULTS_DIR REPORT_DIR [SCALE_DIR]

RESULTS_DIR is what `strata bench` wrote (results.json, scenes/, maps/), plus vtk.json from
vtk_peer.py when it ran. SCALE_DIR holds MPI run records (bench/scale_run.sh's; by default
RESULTS_DIR/scale, else the committed bench/results/scale). Every chart is also a PNG file under
REPORT_DIR."""
import base64
import glob
import json
import math
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PHASES = ["project", "upload", "sort", "composite", "assemble"]


def load(results_dir):
    data = json.load(open(os.path.join(results_dir, "results.json")))
    vtk_path = os.path.join(results_dir, "vtk.json")
    vtk = json.load(open(vtk_path)) if os.path.exists(vtk_path) else {"runs": []}
    return data, vtk


def ok(runs):
    return [r for r in runs if r.get("status") == "ok"]


def by_scene(runs):
    out = {}
    for r in runs:
        out.setdefault(r["scene"], []).append(r)
    return out


def err(r, key="rmse", scores="accuracy"):
    """An accuracy figure of a run: `accuracy` (float RGBA against the truth) or `accuracy_8bit` (the
    8-bit PNG over the background against the truth's, as VTK's images are scored). An exact match has
    zero error; it is placed at the chart's floor rather than off the log axis."""
    v = r.get(scores, r["accuracy"])[key]
    return max(v if v is not None else 0.0, 1e-9)


def runs_on(r, role):
    """Where a run's sorter or compositor ran ("host" or "device"), from its run record."""
    m = r["modules"][role]
    if "runs_on" in m:
        return m["runs_on"]
    placement = m.get("report", {}).get("placement")
    return placement or ("host" if m["name"] in ("cpu", "reference") else "device")


def numbered(runs):
    """The scene's runs in table order (fastest first), each with the number its chart point carries."""
    return list(enumerate(sorted(runs, key=lambda r: r["total_s"]), 1))


def label(r):
    return r["method"] + (f" = {r['value']}" if r.get("key") else "")


def pareto(points):
    """Indices of the points no other point beats in both time and error."""
    front, best = [], math.inf
    for i in sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1])):
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


class Report:
    def __init__(self, out_dir):
        self.out = out_dir
        os.makedirs(out_dir, exist_ok=True)
        self.sections = []  # (title, markdown, [png files])

    def save(self, fig, name):
        path = os.path.join(self.out, name)
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        return name

    def add(self, title, text, pngs=()):
        self.sections.append((title, text, list(pngs)))

    def write(self, header):
        md = [header]
        html = ["<!doctype html><html><head><meta charset='utf-8'><title>strata benchmark report</title>",
                "<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}"
                "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
                "td:first-child,th:first-child{text-align:left}img{max-width:100%}</style></head><body>",
                markdown_to_html(header)]
        for title, text, pngs in self.sections:
            md.append(f"## {title}\n\n{text}\n")
            html.append(f"<h2>{title}</h2>{markdown_to_html(text)}")
            for p in pngs:
                md.append(f"![{p}]({p})\n")
                data = base64.b64encode(open(os.path.join(self.out, p), "rb").read()).decode()
                html.append(f"<p><img alt='{p}' src='data:image/png;base64,{data}'></p>")
        html.append("</body></html>")
        open(os.path.join(self.out, "index.md"), "w").write("\n".join(md))
        open(os.path.join(self.out, "index.html"), "w").write("\n".join(html))


def markdown_to_html(text):
    """Enough Markdown for this report: paragraphs, bullet lists and pipe tables."""
    out, table, bullets = [], [], []

    def flush():
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= set("-: ")]
            cells = [[c.strip() for c in r.strip().strip("|").split("|")] for r in rows]
            out.append("<table><tr>" + "".join(f"<th>{c}</th>" for c in cells[0]) + "</tr>" +
                       "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in cells[1:]) + "</table>")
            table.clear()
        if bullets:
            out.append("<ul>" + "".join(f"<li>{b}</li>" for b in bullets) + "</ul>")
            bullets.clear()

    for line in text.split("\n"):
        if line.startswith("#"):
            flush()
            level = len(line) - len(line.lstrip("#"))
            out.append(f"<h{level}>{line[level:].strip()}</h{level}>")
        elif line.startswith("|"):
            table.append(line)
        elif line.startswith("- "):
            bullets.append(line[2:])
        else:
            flush()
            if line.strip():
                out.append(f"<p>{line}</p>")
    flush()
    return "\n".join(out)


def pareto_chart(rep, scene, runs, vtk_runs):
    """Frame time against error, every run numbered as in the scene's table, VTK's mappers beside them.
    Every point is scored the way VTK's can be: its 8-bit PNG over the background against the truth's.
    Returns the chart and, per axis, the numbers of the runs on the Pareto front."""
    fig, axes = plt.subplots(1, 2, figsize=(14, 6))
    fronts = {}
    runs_n = numbered(runs)
    for ax, key in zip(axes, ["rmse", "max_abs"]):
        pts = [(r["total_s"], err(r, key, "accuracy_8bit")) for _, r in runs_n]
        names = [str(n) for n, _ in runs_n]
        for (n, r), (x, y) in zip(runs_n, pts):
            ax.scatter(x, y, s=18, color="tab:blue" if r["group"] == "method" else "tab:gray", zorder=3)
            ax.annotate(str(n), (x, y), fontsize=6, xytext=(2, 2), textcoords="offset points", color="0.25")
        for v in vtk_runs:
            y = max(v["accuracy"][key], 1e-9)
            ax.scatter(v["seconds"], y, marker="s", color="tab:red", zorder=4)
            ax.annotate("VTK " + v["mapper"], (v["seconds"], y), fontsize=7, color="tab:red", xytext=(3, -9), textcoords="offset points")
            pts.append((v["seconds"], y))
            names.append("VTK " + v["mapper"])
        front = pareto(pts)
        ax.step([pts[i][0] for i in front], [pts[i][1] for i in front], where="post", color="tab:orange", lw=1.5,
                label="Pareto front", zorder=2)
        ax.scatter([pts[i][0] for i in front], [pts[i][1] for i in front], s=60, facecolors="none", edgecolors="tab:orange", zorder=5)
        fronts[key] = [names[i] for i in front]
        ax.axhline(1 / 255, color="k", ls=":", lw=0.8, label="1/255")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("frame time (s)")
        ax.set_ylabel(key + " against the truth (8-bit PNG over the background)")
        ax.set_title(f"{scene}: time vs {key}; numbers key the table")
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    return rep.save(fig, f"pareto_{scene}.png"), fronts


def phases_chart(rep, scene, runs):
    runs = [r for r in runs if r["group"] == "method"]
    if not runs:
        return None
    fig, ax = plt.subplots(figsize=(11, 0.35 * len(runs) + 1.5))
    left = np.zeros(len(runs))
    for ph in PHASES:
        v = np.array([r["phases"][ph] for r in runs])
        ax.barh([label(r) for r in runs], v, left=left, label=ph)
        left += v
    ax.set_xlabel("seconds (median)")
    ax.set_title(f"{scene}: phase breakdown per method (cf. the paper's Fig. 9)")
    ax.legend(fontsize=8)
    return rep.save(fig, f"phases_{scene}.png")


def sorter_chart(rep, runs):
    series = [r for r in runs if (r["scene"].startswith("lattice") or r["scene"].startswith("deep")) and r["group"] == "method"
              and r["phases"]["sort"] > 0]
    if not series:
        return None, ""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    by_method = {}
    for r in series:
        by_method.setdefault(r["method"], []).append(r)
    lines = []
    for m, rs in sorted(by_method.items()):
        rs.sort(key=lambda r: r["stats"]["longest_list"])
        speed = [r["stats"]["segments"] / r["phases"]["sort"] / 1e6 for r in rs]
        where = runs_on(rs[-1], "sorter")
        style = "o-" if where == "device" else "s--"
        axes[0].plot([r["stats"]["longest_list"] for r in rs], speed, style, label=f"{m} ({where})")
        axes[1].plot([r["stats"]["segments"] / max(r["stats"]["covered_pixels"], 1) for r in rs], speed, style, label=f"{m} ({where})")
        lines.append((f"{m} ({where}, longest list {rs[-1]['stats']['longest_list']:,})", speed[-1]))
    for ax, xl in zip(axes, ["longest list", "mean depth complexity (segments per covered pixel)"]):
        ax.set_yscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel("sort throughput (M segments/s)")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle("sorter throughput against list length and depth complexity (lattices and the deep scenes); "
                 "solid: on the device, dashed: on the host")
    lines.sort(key=lambda x: -x[1])
    text = ("On each sorter's longest lists: " + ", ".join(f"{m} {s:.1f}" for m, s in lines) + " M segments/s. Device and host "
            "sorters are not like for like: on lavapipe the device is a CPU emulation of a GPU on the same cores.")
    return rep.save(fig, "sorter_throughput.png"), text


def sweep(runs, group):
    rs = [r for r in runs if r["group"] == group]
    rs.sort(key=lambda r: float(r["value"]))
    return rs


def failure_charts(rep, runs):
    fig, axes = plt.subplots(2, 2, figsize=(13, 9))
    text = []
    # k-buffer: inversions and error against k, incoming and centroid order.
    ax = axes[0][0]
    for group, style in [("kbuffer k", "o-"), ("kbuffer k (centroid order)", "s--")]:
        rs = sweep(runs, group)
        if rs:
            ks = [float(r["value"]) for r in rs]
            ax.plot(ks, [max(r["stats"]["inversions"], 0.5) for r in rs], style, label=group + ": inversions")
            ax2 = ax.twinx() if group == "kbuffer k" else ax2
            ax2.plot(ks, [err(r, "max_abs") for r in rs], style, color="tab:red", alpha=0.6, label=group + ": max error")
            ax2.set_yscale("log")
            exact = [r for r in rs if r["stats"]["inversions"] == 0]
            text.append(f"k-buffer ({group.split('(')[-1].rstrip(')') if '(' in group else 'incoming order'}): "
                        + (f"exact from k = {exact[0]['value']}" if exact else "never exact in the range tried")
                        + f"; at k = {rs[0]['value']}: {rs[0]['stats']['inversions']} inversions, max error {err(rs[0], 'max_abs'):.3g}.")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("k")
    ax.set_ylabel("inversions left (blue, orange)")
    ax.set_title("k-buffer against k (red: max image error, right axis)")
    ax.legend(fontsize=7, loc="upper right")
    # radix: inversions and error against key bits.
    ax = axes[0][1]
    rs = sweep(runs, "radix key bits")
    if rs:
        bits = [float(r["value"]) for r in rs]
        ax.plot(bits, [max(r["stats"]["inversions"], 0.5) for r in rs], "o-", label="inversions")
        ax.plot(bits, [err(r, "max_abs") * 1e6 for r in rs], "s--", label="max error × 1e6")
        exact = [r for r in rs if r["stats"]["inversions"] == 0]
        text.append("radix: " + (f"no inversions from {exact[0]['value']} key bits" if exact else "inversions at every width tried")
                    + f"; at {rs[0]['value']} bits {rs[0]['stats']['inversions']} inversions, max error {err(rs[0], 'max_abs'):.3g}.")
    ax.set_yscale("log")
    ax.set_xlabel("key bits")
    ax.set_title("radix against key width")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    # bitonic: dropped segments against D (truncate).
    ax = axes[1][0]
    rs = sweep(runs, "bitonic D")
    if rs:
        ds = [float(r["value"]) for r in rs]
        dropped = [r["modules"]["sorter"].get("report", {}).get("dropped_segments", 0) for r in rs]
        ax.plot(ds, [max(d, 0.5) for d in dropped], "o-", label="segments dropped")
        ax.plot(ds, [max(r["modules"]["sorter"].get("report", {}).get("overflow_lists", 0), 0.5) for r in rs], "s--", label="lists over D")
        ok_d = [r for r, d in zip(rs, dropped) if d == 0]
        text.append("bitonic: lists longer than D are the method's failure; " +
                    (f"nothing dropped from D = {ok_d[0]['value']} (longest list {ok_d[0]['stats']['longest_list']})" if ok_d
                     else "segments dropped at every D tried") +
                    f"; at D = {rs[0]['value']}: {dropped[0]} segments dropped, max error {err(rs[0], 'max_abs'):.3g}.")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("D (max_list), on_overflow = truncate")
    ax.set_title("bitonic overflow against D")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    # Ns convergence, the slope fitted over the range where the error falls, one line per scene and precision.
    ax = axes[1][1]
    minima = {}
    for group, style in [("sampled Ns", "o-"), ("cpu sampled Ns, fp64", "s--")]:
        for scene in sorted({r["scene"] for r in runs if r["group"] == group}):
            rs = [r for r in sweep(runs, group) if r["scene"] == scene]
            if len(rs) < 2:
                continue
            ns = np.array([float(r["value"]) for r in rs])
            e = np.array([err(r) for r in rs])
            # The falling range: from the first Ns to the one of least error (past it the error holds or rises).
            lo = int(np.argmin(e))
            minima[(group, scene)] = rs[lo]
            if lo >= 1:
                slope = np.polyfit(np.log(ns[:lo + 1]), np.log(e[:lo + 1]), 1)[0]
                fit = f"RMSE falls as Ns^{slope:.2f} (least squares over Ns = {rs[0]['value']}..{rs[lo]['value']}, where it falls)"
                ax.loglog(ns, e, style, label=f"{group}, {scene}: slope {slope:.2f} over Ns ≤ {rs[lo]['value']}")
            else:
                fit = "RMSE does not fall with Ns"
                ax.loglog(ns, e, style, label=f"{group}, {scene}")
            after = (f"; from Ns = {rs[lo]['value']} to {rs[-1]['value']} it goes from {e[lo]:.3g} to {e[-1]:.3g}"
                     if lo < len(rs) - 1 else "")
            good = [r for r in rs if err(r, "max_abs") <= 1 / 255]
            text.append(f"{group} on {scene}: {fit}{after}; " +
                        (f"max error under 1/255 from Ns = {good[0]['value']}" if good else
                         f"max error above 1/255 at every Ns tried ({err(rs[-1], 'max_abs'):.3g} at Ns = {rs[-1]['value']})") + ".")
    # Why the float midpoint rule stops improving, from the runs that tell the causes apart.
    for scene in sorted({s for (g, s) in minima}):
        f32, f64 = minima.get(("sampled Ns", scene)), minima.get(("cpu sampled Ns, fp64", scene))
        if not (f32 and f64):
            continue
        top32 = [r for r in sweep(runs, "sampled Ns") if r["scene"] == scene][-1]
        top64 = [r for r in sweep(runs, "cpu sampled Ns, fp64") if r["scene"] == scene][-1]
        text.append(f"Measured on {scene}: at Ns = {top32['value']} the float (GPU) midpoint rule has RMSE {err(top32):.3g} and the "
                    f"same rule in double precision on the host {err(top64):.3g} (its least {err(f64):.3g} at Ns = {f64['value']}, "
                    f"the float one's {err(f32):.3g} at Ns = {f32['value']}): "
                    + ("the gap is float accumulation over many thin samples, not sampling."
                       if err(top64) < 0.5 * err(top32) else "double precision does no better, so float accumulation is not the cause."))
    tab = sweep(runs, "sampled table, Ns = 64")
    if tab:
        text.append("sampled on " + tab[0]["scene"] + " at Ns = 64 against its transfer-function table (entries over [0, 1]): "
                    + ", ".join(f"{r['value']} → max error {err(r, 'max_abs'):.3g}" for r in tab)
                    + ". A band narrower than a table step is smeared by the table's interpolation whatever Ns is; "
                    "a finer table is what brings the error down.")
    ax.set_xlabel("Ns (samples per segment)")
    ax.set_ylabel("RMSE")
    ax.set_title("Ns convergence")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return rep.save(fig, "failures.png"), text


def work_chart(rep, scene, runs, bandwidth):
    """Device sorters' and compositors' measured phase times beside the device's memory-bound limit (32 B
    a segment, read once and written once, over its copy bandwidth: the same line for every method), and
    the bytes per segment their kernels read and wrote (the run records' work counters)."""
    rows = []
    for r in runs:
        w = r.get("work", {}).get("phases")
        if not w or r["group"] != "method":
            continue
        segs = max(r["stats"]["segments"], 1)
        for phase, role in (("sort", "sorter"), ("composite", "compositor")):
            p = w[phase]
            moved = p["bytes_read"] + p["bytes_written"]
            if p["dispatches"] == 0 or runs_on(r, role) != "device":
                continue
            rows.append((f"{r['modules'][role]['name']} ({phase})", r["phases"][phase], moved / segs, segs))
    if not rows or not bandwidth:
        return None, ""
    best = {}
    for name, secs, bps, segs in rows:
        if name not in best or secs < best[name][0]:
            best[name] = (secs, bps, segs)
    names = sorted(best, key=lambda n: best[n][0])
    segs = next(iter(best.values()))[2]
    limit = 32.0 * segs / bandwidth
    fig, axes = plt.subplots(1, 2, figsize=(13, 0.35 * len(names) + 2.5))
    y = np.arange(len(names))
    axes[0].barh(y, [best[n][0] for n in names], color="tab:blue")
    axes[0].axvline(limit, color="tab:red", ls="--", label=f"memory-bound limit {limit * 1e3:.1f} ms")
    axes[0].set_xscale("log")
    axes[0].set_xlabel("seconds (the phase's wall time, median)")
    axes[0].legend(fontsize=8)
    axes[1].barh(y, [best[n][1] for n in names], color="tab:green")
    axes[1].axvline(32, color="tab:red", ls="--", label="32 B: each segment read and written once")
    axes[1].set_xscale("log")
    axes[1].set_xlabel("bytes the kernels read and wrote per segment")
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.set_yticks(y, names, fontsize=8)
        ax.grid(True, axis="x", alpha=0.3)
    fig.suptitle(f"{scene}: device work against the device's memory-bound limit ({bandwidth / 1e9:.2f} GB/s copy bandwidth)")
    text = (f"Memory-bound limit on {scene}: {limit * 1e3:.1f} ms ({segs:,} segments × 32 B at {bandwidth / 1e9:.2f} GB/s, "
            "the device's copy bandwidth measured by a copy kernel at the start of the run). " +
            "; ".join(f"{n}: {best[n][0] / limit:.1f}× the limit, {best[n][1]:.0f} B/segment" for n in names) + ".")
    return rep.save(fig, f"work_{scene}.png"), text


def maps(rep, results_dir, scene, runs):
    """Truth, depth complexity and each method's error map for one scene."""
    sdir = os.path.join(results_dir, "scenes", scene.replace(" ", "_"))
    if not os.path.exists(os.path.join(sdir, "scene.json")):
        return None, None, None  # results copied without their pictures: charts only
    meta = json.load(open(os.path.join(sdir, "scene.json")))
    w, h = meta["image_size"]
    shutil.copy(os.path.join(sdir, "truth.png"), os.path.join(rep.out, f"truth_{scene}.png"))
    depth = np.fromfile(os.path.join(sdir, "depth.u32"), dtype=np.uint32).reshape(h, w)
    fig, ax = plt.subplots(figsize=(5, 4.5))
    im = ax.imshow(depth, cmap="magma")
    fig.colorbar(im, ax=ax, label="segments per pixel")
    ax.set_title(f"{scene}: depth complexity (longest {depth.max()})")
    ax.axis("off")
    depth_png = rep.save(fig, f"depth_{scene}.png")
    shown = [r for r in runs if r["group"] == "method"][:12]
    cols = 4
    rows = max(1, math.ceil(len(shown) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols, 3.1 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, r in zip(axes.flat, shown):
        if not os.path.exists(os.path.join(results_dir, r["error_map"])):
            continue
        e = np.fromfile(os.path.join(results_dir, r["error_map"]), dtype=np.float32).reshape(h, w)
        ax.imshow(np.log10(np.maximum(e, 1e-7)), cmap="inferno", vmin=-7, vmax=0)
        ax.set_title(f"{label(r)}\nmax {e.max():.2g}", fontsize=8)
    fig.suptitle(f"{scene}: per-pixel max error, log10 (−7 … 0)")
    return f"truth_{scene}.png", depth_png, rep.save(fig, f"errors_{scene}.png")


def frame_seconds(r):
    """An MPI run record's frame time: its `period`, the median time between successive frames' images at
    compositor 0 (DESIGN.md), which counts every step of the overlapped pipeline once."""
    return r["period"]


def scaling_chart(rep, scale_dir):
    """Tets/s and parallel efficiency against processes (N projection + P compositing ranks), as the
    paper's Table 1, from the run records `strata render` wrote under mpirun."""
    records = []
    for f in sorted(glob.glob(os.path.join(scale_dir, "*.json"))):
        r = json.load(open(f))
        if "parallel" in r and "period" in r:
            records.append(r)
    if not records:
        return None, ""
    model_file = os.path.join(scale_dir, "model.json")
    model = json.load(open(model_file)) if os.path.exists(model_file) else None
    fig, axes = plt.subplots(1, 3 if model else 2, figsize=(19 if model else 13, 4.5))
    text = []
    by_cells = {}
    for r in records:
        by_cells.setdefault(r["stats"]["tets"], []).append(r)
    w = 0.8 / (2 * len(by_cells))

    def one_thread(r):
        # bench/scale_run.sh's one process on one thread, the cluster model's calibration beside the one process.
        return r["parallel"]["world"] == 1 and r["modules"]["projector"]["params"].get("threads", 0) == 1

    def name_of(r):
        # N = P = 1 in two ranks (bench/scale_run.sh's pinned run) beside the one process.
        p = r["parallel"]
        split = p["world"] > 1 and p["projectors"] + p["compositors"] == 2
        return f"N{p['projectors']} P{p['compositors']}" + (" (2 ranks)" if split else " (1 thread)" if one_thread(r) else "")

    def key_of(r):
        p = r["parallel"]
        return p["projectors"] + p["compositors"], p["projectors"], p["world"], one_thread(r)

    # One position per layout over every lattice, so lattices run on different layouts share the axis.
    order = sorted({key_of(r): name_of(r) for r in records}.items())
    all_names = [n for _, n in order]
    for g, (cells, rs) in enumerate(sorted(by_cells.items())):
        rs.sort(key=key_of)
        base = next((r for r in rs if r["parallel"]["world"] == 1 and not one_thread(r)), None)
        names, frame_rate, project_rate, eff = [], [], [], []
        for r in rs:
            p = r["parallel"]
            frame = frame_seconds(r)
            names.append(name_of(r))
            frame_rate.append(cells / frame / 1e6)
            project_rate.append(cells / r["phases"]["project"] / 1e6)
            processes = p["projectors"] + p["compositors"] if p["world"] > 1 else 1
            eff.append(frame_rate[-1] / (cells / frame_seconds(base) / 1e6) / processes if base else float("nan"))
        x = np.array([all_names.index(n) for n in names])
        axes[0].bar(x - 0.4 + w * (2 * g + 0.5), frame_rate, w, label=f"{cells / 1e6:.1f} M cells: whole frame")
        axes[0].bar(x - 0.4 + w * (2 * g + 1.5), project_rate, w, label=f"{cells / 1e6:.1f} M cells: projection only")
        axes[1].plot(x, eff, "o-", label=f"{cells / 1e6:.1f} M cells")
        best = max(range(len(rs)), key=lambda i: frame_rate[i])
        m = rs[0]["provenance"]
        text.append(f"{cells:,} cells ({rs[0]['stats']['segments']:,} segments, {m['hardware_threads']} hardware threads, "
                    f"{m['cpu']}): best {names[best]} at {frame_rate[best]:.2f} M tets/s per frame "
                    f"({frame_seconds(rs[best]):.1f} s), "
                    + (f"{frame_rate[best] / frame_rate[0]:.2f}× the single process ({names[0]}, "
                       f"{frame_seconds(rs[0]):.1f} s); " if base else "")
                    + "efficiency " + ", ".join(f"{n} {e:.0%}" for n, e in zip(names, eff) if not math.isnan(e)) + ".")
    for ax in axes[:2]:
        ax.set_xticks(np.arange(len(all_names)), all_names, fontsize=7)
    axes[0].set_ylabel("M tets/s")
    axes[0].legend(fontsize=7)
    axes[1].set_ylabel("efficiency (speedup over 1 process ÷ processes)")
    axes[1].axhline(1.0, color="grey", lw=0.5)
    axes[1].legend(fontsize=7)
    for ax in axes[:2]:
        ax.set_xlabel("ranks: N projection + P compositing")
        ax.grid(True, alpha=0.3)
    if model:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import cluster_model
        cluster_model.plot(axes[2], model)
        text.append("Right: bench/cluster_model.py's prediction for 2–16 nodes (a projection and a compositing rank a node, "
                    "as the paper ran) on three networks, calibrated on the single-process runs here (all cores and one thread); the paper's Table 1 "
                    "beside it; the layouts measured on this one machine with the model's value for each "
                    f"(`{os.path.relpath(os.path.join(scale_dir, 'model.md'))}` has the check).")
    fig.suptitle("MPI pipeline: throughput and efficiency against ranks (the paper's Table 1)")
    text.append("Frame = the run record's period: the median time between successive frames' images at compositor 0, "
                "every step of the overlapped pipeline (projection, exchange, gathering the received shares, sorting, "
                "compositing, assembly, writing) counted once. "
                "Efficiency divides by processes, not cores: where processes outnumber cores they share them, and a "
                "single process runs one thread per core, so efficiencies above 1/processes come from work that "
                "shrinks when split (smaller lists per rank), not from more hardware.")
    loads = [r["provenance"]["load_average"] for r in records]
    text.append(f"The machine's 1-minute load average during these runs: {min(loads):.1f}–{max(loads):.1f} on "
                f"{records[0]['provenance']['hardware_threads']} hardware threads; where it exceeds them, runs of more processes "
                "get more of the machine's time slices, which the speedups above include.")
    text.append("Not like for like with the paper's Table 1 (2.53 M tets/s on 8 nodes): that is an 8-node cluster of "
                "2007 GPUs on the paper's own data; these are CPU ranks sharing one machine's cores, on generated lattices.")
    return rep.save(fig, "mpi_scaling.png"), " ".join(text)


def table(runs, fronts):
    """The scene's runs, numbered as their chart points; ◆ marks a run on the Pareto front of RMSE, ◇ of max
    error (both 8-bit). Float figures (RGBA against the truth) beside the 8-bit ones."""
    on = {k: set(v) for k, v in fronts.items()}
    lines = ["| # | method | sort on | frame ms | project | sort | composite | M seg/s | RMSE | max error | PSNR | "
             "8-bit RMSE | 8-bit max | inversions |",
             "| ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for n, r in numbered(runs):
        a = r["accuracy"]
        a8 = r.get("accuracy_8bit", {})
        psnr = "∞" if a["psnr"] is None else f"{a['psnr']:.1f}"
        mark = ("◆" if str(n) in on.get("rmse", ()) else "") + ("◇" if str(n) in on.get("max_abs", ()) else "")
        where = "–" if r["phases"]["sort"] == 0 else runs_on(r, "sorter")
        lines.append(f"| {n}{mark} | {label(r)} | {where} | {r['total_s'] * 1e3:.1f} | {r['phases']['project'] * 1e3:.1f} | "
                     f"{r['phases']['sort'] * 1e3:.1f} | {r['phases']['composite'] * 1e3:.1f} | {r['segments_per_s'] / 1e6:.1f} | "
                     f"{a['rmse']:.2e} | {a['max_abs']:.2e} | {psnr} | "
                     + (f"{a8['rmse']:.2e} | {a8['max_abs']:.2e}" if a8 else "– | –") + f" | {r['stats']['inversions']} |")
    return "\n".join(lines)


def main(results_dir, report_dir, scale_dir=None):
    data, vtk = load(results_dir)
    runs = ok(data["runs"])
    failed = [r for r in data["runs"] if r.get("status") != "ok"]
    rep = Report(report_dir)
    m = data["machine"]
    dev = m.get("vulkan_device") or {}
    header = ("# strata benchmark report\n\n"
              f"Machine: {m['cpu']} × {m['hardware_threads']} threads; Vulkan: {dev.get('name', 'none')} ({dev.get('driver', '')}); "
              f"git {m['git_commit']} ({m['build_type']}, {m['compiler']}); load average {m['load_average']}. "
              f"Matrix {data['matrix']['file']}: {data['matrix']['repetitions']} timed repetitions after {data['matrix']['warmup']} warm-up, "
              f"medians shown. {len(runs)} runs, {len(failed)} failed (listed at the end). Accuracy is always against the truth: "
              "the reference compositor (double precision, exact visibility order) on the same lists.\n")
    scenes = by_scene(runs)
    vtk_by_scene = by_scene(vtk["runs"]) if vtk["runs"] else {}
    for scene, rs in scenes.items():
        pareto_png, fronts = pareto_chart(rep, scene, rs, vtk_by_scene.get(scene, []))
        phases_png = phases_chart(rep, scene, rs)
        work_png, work_text = work_chart(rep, scene, rs, m.get("copy_bandwidth_bytes_per_s"))
        truth_png, depth_png, errors_png = maps(rep, results_dir, scene, rs)
        fastest = min(rs, key=lambda r: r["total_s"])
        good = [r for r in rs if r["accuracy"]["max_abs"] <= 1 / 255]
        best = min(good, key=lambda r: r["total_s"]) if good else None
        exact = [r for r in rs if r["accuracy"]["max_abs"] <= 1e-4]
        best_exact = min(exact, key=lambda r: r["total_s"]) if exact else None
        bitonic = [r for r in rs if r["method"].startswith("bitonic") and r["group"] == "method"]
        # Exact by construction (the sorter's own `exact`), not by luck on this scene.
        sorters = [r for r in rs if r["group"] == "method" and r["phases"]["sort"] > 0 and r["stats"]["inversions"] == 0
                   and r["modules"]["sorter"].get("report", {}).get("exact", True)]
        device_sorters = [r for r in sorters if runs_on(r, "sorter") == "device"]
        host_sorters = [r for r in sorters if runs_on(r, "sorter") == "host"]
        text = [f"{rs[0]['stats']['tets']:,} cells, {rs[0]['stats']['segments']:,} segments, longest list {rs[0]['stats']['longest_list']}. "
                f"Fastest frame: {label(fastest)}, {fastest['total_s'] * 1e3:.1f} ms (max error {fastest['accuracy']['max_abs']:.2g})."]
        if best:
            text.append(f"Best method within 1/255 of the truth: {label(best)}, {best['total_s'] * 1e3:.1f} ms.")
        if best_exact:
            text.append(f"Fastest within 1e-4: {label(best_exact)}, {best_exact['total_s'] * 1e3:.1f} ms.")
        device_name = (m.get("vulkan_device") or {}).get("name", "the Vulkan device")
        if bitonic and device_sorters:
            b = bitonic[0]["phases"]["sort"]
            top = min(device_sorters, key=lambda r: r["phases"]["sort"])
            text.append(f"Best exact device sorter: {label(top)}, sort phase {top['phases']['sort'] * 1e3:.1f} ms: "
                        f"{b / top['phases']['sort']:.1f}× the paper's bitonic ({b * 1e3:.0f} ms), both on {device_name}.")
        elif device_sorters and not bitonic:
            top = min(device_sorters, key=lambda r: r["phases"]["sort"])
            text.append(f"Best exact device sorter: {label(top)}, sort phase {top['phases']['sort'] * 1e3:.1f} ms on {device_name} "
                        "(bitonic refused these lists: longer than its D).")
        if host_sorters and device_sorters:
            h = min(host_sorters, key=lambda r: r["phases"]["sort"])
            d = min(device_sorters, key=lambda r: r["phases"]["sort"])
            text.append(f"Best exact host sorter: {label(h)}, {h['phases']['sort'] * 1e3:.1f} ms on the CPU ({m['cpu']}), "
                        f"{d['phases']['sort'] / h['phases']['sort']:.1f}× the best device sorter ({label(d)} on {device_name}); "
                        "on lavapipe the device is a CPU emulation of a GPU on the same cores, so this says nothing of a GPU.")
        for v in vtk_by_scene.get(scene, []):
            text.append(f"VTK {v['mapper']}: {v['seconds'] * 1e3:.0f} ms per re-render, max error {v['accuracy']['max_abs']:.3g}, "
                        f"RMSE {v['accuracy']['rmse']:.3g} (colour over the background, 8-bit).")
        if work_text:
            text.append(work_text)
        failed_here = [r for r in failed if r["scene"] == scene]
        if failed_here:
            text.append("Refused or failed here: " + "; ".join(f"{r['method']} ({r.get('error', '')})" for r in failed_here) + ".")
        rep.add(f"Scene {scene}", " ".join(text) + "\n\nThe Pareto chart plots every run's frame time against its error, each run "
                "scored as VTK's images are (its 8-bit PNG over the background against the truth's); the numbers are the "
                "table's, the orange steps and rings the runs no other run beats in both (◆ in the table: front of RMSE, ◇: of max "
                "error). Blue: methods; grey: parameter sweeps; red: VTK. The table keeps the float figures (RGBA against the "
                "truth) beside the 8-bit ones.\n\n" + table(rs, fronts),
                [p for p in [pareto_png, phases_png, work_png, truth_png, depth_png, errors_png] if p])
    sorter_png, sorter_text = sorter_chart(rep, runs)
    if sorter_png:
        rep.add("Sorters against depth complexity", sorter_text, [sorter_png])
    fail_png, fail_text = failure_charts(rep, runs)
    rep.add("Where methods break", "\n".join("- " + t for t in fail_text), [fail_png])
    if scale_dir is None:
        here = os.path.join(results_dir, "scale")
        committed = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "scale")
        scale_dir = here if os.path.isdir(here) else committed
    mpi_png, mpi_text = scaling_chart(rep, scale_dir)
    if mpi_png:
        rep.add("Scaling with ranks", f"From the run records in `{os.path.relpath(scale_dir)}` (bench/scale_run.sh). " + mpi_text,
                [mpi_png])
    if failed:
        rep.add("Failed runs", "\n".join(f"- {r['id']}: {r.get('error', '')}" for r in failed))
    rep.write(header)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)
