#!/usr/bin/env python3
"""A model of the MPI pipeline's period (issue 24), calibrated on the single-process run alone, checked
against every other layout bench/scale_run.sh ran here, then used to predict a cluster.

Calibration, from the single process's run records of one lattice (the steps one after another; medians
over its timed frames): one on every core and, where bench/scale_run.sh ran it (`-1thread`), one on a
single thread. Each step is split as Amdahl does, t(T) = serial + parallel / T, from its times on 1 and on
T threads: a single process's second thread buys far less than a second process does here (1.16× on the
projection of 15.7 M cells at 9fbdfef, where two one-thread ranks each kept a core's pace), so core-seconds
read off the all-core run alone would overstate every rank's work. Without the one-thread run the serial
part is taken as nothing (every step perfectly parallel):
  - projection: seconds per cell, serial s_proj and parallel p_proj (core-seconds);
  - sorting + compositing: seconds per segment, s_sc and p_sc;
  - the image: assemble + write at compositor 0, serial seconds per frame;
  - bytes per segment 16 (sizeof Segment) and 8 per list offset, and two copy rates of the host, the numbers
    not in the record (probes of 256 MiB here, one core): a compositor's gather copies each segment once (on
    its module threads) at memcpy's rate, and a transfer between ranks of one node is one copy by the
    receiver on its exchange thread (OpenMPI's vader BTL with CMA, this machine's default) at the rate of
    process_vm_readv, the system call CMA copies with (8.3 GB/s here against memcpy's 23.6 at 5a5a719: the
    kernel pins and maps the sender's pages as it goes); where the probe is refused (ptrace rules), memcpy's.
A layout is ranks placed on nodes of C cores; a rank of t threads does per frame
  projection rank: (s_proj + p_proj / min(t, C)) × cells / N, (s_proj + p_proj) × cells / N core-seconds;
  compositing rank: (s_sc + p_sc / min(t, C) + copy) × segments / P, the receive copy of shares from its own
    node on its exchange thread, and at compositor 0 the image (and the other compositors' tiles over the
    network) on its main thread;
and the pipeline is double-buffered, so in the steady state the period is the largest of
  - each rank's own time (its thread work over min(t, C), plus its serial part), its threads slowed only by
    other processes' load: its sibling ranks are not always runnable (they wait on the exchange), so where
    ranks outnumber cores it is the next bound that time-slices them,
  - each node's total core-seconds over C (time-slicing where ranks outnumber cores),
  - each node's bytes in or out over the network bandwidth, plus a latency per message,
  - each compositor's exchange thread (its receive copies and network time).
The machine these runs share is loaded by other work: every run's threads are taken to share the cores
fairly with `others` runnable threads, both in calibrating (rates of an unloaded core) and in predicting a
layout run here; the cluster prediction has none. `others` comes from the cores the run actually had on
average (its ranks' user + system seconds over its wall time, GNU time's figures in its .time file:
with T threads on C cores, others = C·T / cores had − T), an input measured beside each run rather than
predicted; the 1-minute load average less the run's threads is the fallback, and a poor one here (it
counts niced and briefly runnable work). The cores a run had also fall short of its threads where they
wait on the exchange, which this reads as load: on a machine with nothing else running, `--others none`
takes the background as nothing instead. It knows nothing of load imbalance between compositors (it gives each segments / P)
or of the CPU a TCP stack spends.

Usage: cluster_model.py SCALE_DIR [--cells CELLS] [--cores-per-node C]
Writes SCALE_DIR/model.md, model.json and model.png."""
import argparse
import copy
import ctypes
import glob
import json
import os
import re
import statistics
import time

from summarize_scale import slowest_pace

SEGMENT_BYTES = 16
OFFSET_BYTES = 8
# Effective payload bandwidth (bytes/s) and per-message latency (s).
NETWORKS = {
    "1 GbE": (117.5e6, 50e-6),
    "10 GbE": (1.175e9, 20e-6),
    "100 Gb InfiniBand": (11.5e9, 2e-6),
}
# The paper's Table 1: k nodes, each one projection and one compositing process, 1024², 16×16 tiles.
PAPER = {15.7e6: {2: 878e3, 4: 1572e3, 8: 2533e3}, 51.1e6: {2: 1021e3, 4: 1861e3, 8: 3406e3}}


def copy_rate():
    """Bytes a second one unloaded core copies (memcpy of 256 MiB, best of 5, corrected for the load)."""
    n = 256 << 20
    a, b = bytearray(n), bytearray(n)
    a[:] = b"\x01" * n
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        b[:] = a
        best = min(best, time.perf_counter() - t)
    return n / best / thread_rate(os.cpu_count(), 1, background(os.getloadavg()[0], 1))


def receive_rate():
    """Bytes a second one unloaded core copies with process_vm_readv (vader's CMA receive), reading 256 MiB of
    this process as if it were another's, best of 5, corrected for the load; None where the call is refused."""
    class IoVec(ctypes.Structure):
        _fields_ = [("base", ctypes.c_void_p), ("len", ctypes.c_size_t)]
    libc = ctypes.CDLL(None, use_errno=True)
    if not hasattr(libc, "process_vm_readv"):
        return None
    libc.process_vm_readv.restype = ctypes.c_ssize_t
    n = 256 << 20
    a, b = (ctypes.c_char * n)(), (ctypes.c_char * n)()
    ctypes.memset(a, 1, n)
    ctypes.memset(b, 0, n)
    src, dst = IoVec(ctypes.addressof(a), n), IoVec(ctypes.addressof(b), n)
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        got = libc.process_vm_readv(os.getpid(), ctypes.byref(dst), 1, ctypes.byref(src), 1, 0)
        best = min(best, time.perf_counter() - t)
        if got != n:
            return None
    return n / best / thread_rate(os.cpu_count(), 1, background(os.getloadavg()[0], 1))


def others_from_cpu(time_file, threads, cores):
    """Runnable threads of other processes implied by the cores a run had (see the docstring), or None."""
    if not os.path.exists(time_file):
        return None
    t = open(time_file).read()
    user = float(re.search(r"User time \(seconds\): ([\d.]+)", t).group(1))
    system = float(re.search(r"System time \(seconds\): ([\d.]+)", t).group(1))
    parts = [float(x) for x in re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", t).group(1).split(":")]
    wall = sum(v * 60 ** k for k, v in enumerate(reversed(parts)))
    had = min((user + system) / wall, cores, threads)
    return max(0.0, cores * threads / had - threads)


def background(load, own_threads):
    """Runnable threads of other processes during a run: its 1-minute load average (read as its record was
    written) less its own threads. This machine is shared; its load is part of every figure here."""
    return max(0.0, load - own_threads)


def thread_rate(cores, threads, others):
    """The share of a core each of `threads` runnable threads gets beside `others` (a fair scheduler)."""
    return min(1.0, cores / (threads + others))


def steps(rank):
    frames = [fr for fr in rank["frames"] if fr["frame"] >= 0]
    return {k: statistics.median(fr.get(k, 0.0) for fr in frames) for k in frames[0] if not k.endswith("_end") and k != "frame"}


def pooled(group):
    """One record standing for a layout's repetitions [(file, record)]: every rank's timed frames of all of
    them (so a step's median is over all), and the median of their periods."""
    if len(group) == 1:
        return group[0][1]
    r = copy.deepcopy(group[0][1])
    for i, rank in enumerate(r["ranks"]):
        rank["frames"] = [fr for _, g in group for fr in g["ranks"][i]["frames"]]
    r["period"] = statistics.median(g["period"] for _, g in group)
    return r


def load_span(loads):
    """The load averages of a layout's (or a calibration's) runs, as a range where there are several."""
    return f"{loads[0]:.2f}" if len(set(loads)) == 1 else f"{min(loads):.2f}–{max(loads):.2f}"


def amdahl(t1, tn, n):
    """(serial, parallel) seconds of a step that took t1 on one thread and tn on n: t(T) = serial + parallel / T.
    A step that scaled better than linearly (cache) is taken as all parallel, one that slowed down as all serial."""
    if n <= 1:
        return 0.0, t1
    parallel = min(max((t1 - tn) / (1 - 1 / n), 0.0), t1)
    return t1 - parallel, parallel


class Calibration:
    """Rates of an unloaded core, serial and parallel, from the single process's runs under their load (every
    thread slowed by the others' runnable threads). rec: the run on every core; one: the one-thread run or
    None; others, others_one: each run's other runnable threads."""

    def __init__(self, rec, copy_bw, others=0.0, one=None, others_one=0.0, receive_bw=None):
        s = steps(rec["ranks"][0])
        self.cores = rec["provenance"]["hardware_threads"]
        self.threads = threads_of(rec)
        self.cells = rec["stats"]["tets"]
        self.segments = rec["stats"]["segments"]
        self.pixels = rec["scene"]["image"]["width"] * rec["scene"]["image"]["height"]
        self.background = others
        rate = thread_rate(self.cores, self.threads, others)
        proj, sc = s["project"] * rate, (s["sort"] + s["composite"]) * rate
        self.one_thread = one is not None
        if one is not None:
            s1 = steps(one["ranks"][0])
            rate1 = thread_rate(self.cores, 1, others_one)
            self.s_proj, self.p_proj = amdahl(s1["project"] * rate1, proj, self.threads)
            self.s_sc, self.p_sc = amdahl((s1["sort"] + s1["composite"]) * rate1, sc, self.threads)
            self.period_one = one["period"]
        else:
            self.s_proj, self.p_proj = 0.0, proj * self.threads
            self.s_sc, self.p_sc = 0.0, sc * self.threads
            self.period_one = None
        self.s_proj, self.p_proj = self.s_proj / self.cells, self.p_proj / self.cells
        self.s_sc, self.p_sc = self.s_sc / self.segments, self.p_sc / self.segments
        self.image = (s["assemble"] + s["write"]) * thread_rate(self.cores, 1, others)
        self.copy_bw = copy_bw
        self.receive_bw = receive_bw or copy_bw
        self.period = rec["period"]
        self.commit = rec["provenance"]["git_commit"]

    def scaled(self, cells):
        """The same rates for a cubic lattice of `cells` cells filling the same view: a pixel's list is as long
        as the lattice is deep, so segments grow with the cube root of the cells (181 M at 138³ cubes, 268 M
        at 204³ in bench/results/scale before issue 24: 1.48 for 1.48)."""
        c = Calibration.__new__(Calibration)
        c.__dict__.update(self.__dict__)
        c.segments = self.segments * (cells / self.cells) ** (1 / 3)
        c.cells = cells
        return c


def predict(cal, n, p, threads, nodes, cores, network=None, rank_cores=None, others=0.0):
    """The period of N projection ranks (0..n−1) and P compositing ranks (n..n+p−1) of `threads` threads,
    rank r on node nodes[r], each node with `cores` cores. network: (bandwidth, latency) between nodes.
    rank_cores: the cores a rank is bound to, where it is (all its threads share them). others: runnable
    threads of other processes on each node. Returns the period and the name of the bound that set it."""
    world = n + p
    per_node = max(nodes.count(k) for k in set(nodes)) * threads
    rate = thread_rate(cores, per_node, others)
    bw, lat = network or (float("inf"), 0.0)
    core_s = [0.0] * world  # core-seconds of every thread of the rank
    own = [0.0] * world  # the rank's main and module threads' time
    xthread = [0.0] * world  # its exchange thread's time
    out_bytes, in_bytes, messages = {}, {}, {}
    own_rate = thread_rate(cores, threads, others)
    for r in range(n):
        cells = cal.cells / n
        core_s[r] += (cal.s_proj + cal.p_proj) * cells
        own[r] = (cal.s_proj + cal.p_proj / min(threads, cores)) * cells / own_rate
    share = cal.segments / (n * p) * SEGMENT_BYTES + cal.pixels / p * OFFSET_BYTES  # one projection rank to one compositor
    for j in range(p):
        r = n + j
        segs = cal.segments / p
        copy = SEGMENT_BYTES / cal.copy_bw * segs
        core_s[r] += (cal.s_sc + cal.p_sc) * segs + copy
        own[r] = ((cal.s_sc + cal.p_sc / min(threads, cores)) * segs + copy / min(threads, cores)) / own_rate
        for q in range(n):
            if nodes[q] == nodes[r]:
                xthread[r] += share / cal.receive_bw
                core_s[r] += share / cal.receive_bw
            else:
                xthread[r] += share / bw + 2 * lat
                out_bytes[nodes[q]] = out_bytes.get(nodes[q], 0.0) + share
                in_bytes[nodes[r]] = in_bytes.get(nodes[r], 0.0) + share
                messages[nodes[r]] = messages.get(nodes[r], 0) + 2
    # Compositor 0: the image, and the other compositors' tiles.
    c0 = n
    image = cal.image
    for j in range(1, p):
        tile_bytes = cal.pixels / p * 16
        image += tile_bytes / cal.receive_bw if nodes[n + j] == nodes[c0] else tile_bytes / bw + lat
    own[c0] += image / own_rate
    core_s[c0] += image
    bounds = {}
    for r in range(world):
        bounds[f"rank {r} ({'projection' if r < n else 'compositing'})"] = own[r]
        if xthread[r]:
            bounds[f"rank {r}'s exchange thread"] = xthread[r]
        if rank_cores:
            bounds[f"rank {r}'s bound cores"] = core_s[r] / (rank_cores * thread_rate(rank_cores, 1, others * rank_cores / cores))
    for node in set(nodes):
        mine = nodes.count(node) * threads
        bounds[f"node {node}'s cores"] = sum(core_s[r] for r in range(world) if nodes[r] == node) / min(cores, mine * rate)
        if node in out_bytes or node in in_bytes:
            bounds[f"node {node}'s network"] = max(out_bytes.get(node, 0.0), in_bytes.get(node, 0.0)) / bw + messages.get(node, 0) * lat
    which = max(bounds, key=bounds.get)
    return bounds[which], which


def threads_of(rec):
    t = rec["modules"]["projector"]["params"].get("threads", 0)
    return t if t else rec["provenance"]["hardware_threads"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--cells", type=int, default=None, help="lattice whose (1, 1) run calibrates the cluster prediction")
    ap.add_argument("--cores-per-node", type=int, default=2)
    ap.add_argument("--others", choices=["cpu", "none"], default="cpu",
                    help="other processes' load during the runs: from the cores each run had (cpu), or none (a machine with "
                         "nothing else running)")
    a = ap.parse_args()
    quiet = a.others == "none"
    # Each layout's repetitions (bench/scale_run.sh with REPS: the first in DIR, the others in DIR/rep<k>).
    groups = {}
    for d in [a.dir] + sorted(glob.glob(os.path.join(a.dir, "rep[0-9]*"))):
        for f in sorted(glob.glob(os.path.join(d, "lattice*.json"))):
            r = json.load(open(f))
            if "ranks" in r and "period" in r:
                groups.setdefault(os.path.basename(f), []).append((f, r))
    runs = [(g[0][0], pooled(g), g) for _, g in sorted(groups.items())]
    reps = max(len(g) for _, _, g in runs)
    copy_bw, receive_bw = copy_rate(), receive_rate()
    def others_of(group, threads):
        """The median over a layout's repetitions of the runnable threads of other processes beside it."""
        if quiet:
            return 0.0
        def one(f, r):
            o = others_from_cpu(f[:-5] + ".time", threads, r["provenance"]["hardware_threads"])
            return background(r["provenance"]["load_average"], threads) if o is None else o
        return statistics.median(one(f, r) for f, r in group)

    singles = {}
    for f, r, g in runs:
        if r["parallel"]["world"] == 1:
            singles.setdefault(r["stats"]["tets"], {})["one" if f.endswith("-1thread.json") else "all"] = (r, g)
    cals = {}
    for cells, got in singles.items():
        if "all" not in got:
            continue
        r, g = got["all"]
        r1, g1 = got.get("one", (None, None))
        cals[cells] = Calibration(r, copy_bw, others_of(g, threads_of(r)), r1, others_of(g1, 1) if r1 else 0.0, receive_bw)
        cals[cells].loads = [x["provenance"]["load_average"] for _, x in g + (g1 or [])]
    lines = ["# The cluster model against the runs (bench/cluster_model.py)", ""]
    lines.append((f"Every layout ran {reps} times, the repetitions interleaved (bench/scale_run.sh with REPS = {reps}: all layouts, "
                  "then all again); a layout's measured period and pace below are the medians over its repetitions, and "
                  "the calibration's steps the medians over every timed frame of all of them. " if reps > 1 else "")
                 + "Calibrated on each lattice's single-process runs alone, on every core and on one thread where both ran (its "
                 "steps' medians, each split into a serial and a parallel part; see the script's docstring for the "
                 f"terms) and two copy probes, measured as this file was written (load {os.getloadavg()[0]:.2f}, corrected for it), "
                 f"one core each: memcpy {copy_bw / 1e9:.2f} GB/s (a compositor's gather), "
                 + (f"process_vm_readv {receive_bw / 1e9:.2f} GB/s (a receive between ranks of one node, vader's CMA). "
                    if receive_bw else "process_vm_readv refused here, so a receive between ranks of one node is taken at memcpy's rate. ")
                 + ("Other processes' load: none (`--others none`: these runs had the machine to themselves). " if quiet else
                    "Each run's other load: its load average less its own threads, sharing the cores fairly with them, from the "
                    "cores the run had (user + system over wall; see the script). ")
                 + "Every layout below ran on this one machine, all ranks on one node of "
                 f"{next(iter(cals.values())).cores} cores, over shared memory; the model's bound that set the period is named. "
                 "Target (issue 24): within 20 % on every layout.")
    lines.append("")
    lines.append("| cells | projection ns/cell: serial + parallel (core) | sort + composite ns/segment: serial + parallel (core) "
                 "| image s | single-process period s: all cores (1 thread) | load | others' threads |")
    lines.append("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for cells, c in sorted(cals.items()):
        one = f" ({c.period_one:.3f})" if c.one_thread else " (no one-thread run: all parallel)"
        lines.append(f"| {cells:,} | {c.s_proj * 1e9:.1f} + {c.p_proj * 1e9:.1f} | {c.s_sc * 1e9:.2f} + {c.p_sc * 1e9:.2f} "
                     f"| {c.image:.3f} | {c.period:.3f}{one} | {load_span(c.loads)} | {c.background:.1f} |")
    lines.append("")
    lines.append("| cells | N | P | ranks × threads | measured period s | slowest rank's pace s | model s | model / period | "
                 "model / pace | within 20 % of either | bound | load |")
    lines.append("| ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | --- | --- | ---: |")
    worst = 0.0
    checked = []
    span = lambda xs: f"{min(xs):.3f}" if len(xs) == 1 else f"{statistics.median(xs):.3f} ({min(xs):.2f}–{max(xs):.2f})"
    for f, r, g in runs:
        p = r["parallel"]
        if p["world"] == 1 or r["stats"]["tets"] not in cals:
            continue
        cal = cals[r["stats"]["tets"]]
        t = threads_of(r)
        pinned = f.endswith("-pinned.json")
        # Pinned: each rank's threads bound to a core of its own.
        others = others_of(g, p["world"] * t)
        model, which = predict(cal, p["projectors"], p["compositors"], t, [0] * p["world"], cal.cores, None, 1 if pinned else None, others)
        periods, paces = [x["period"] for _, x in g], [slowest_pace(x) for _, x in g]
        ratio, pace = model / r["period"], statistics.median(paces)
        err = min(abs(ratio - 1), abs(model / pace - 1))
        worst = max(worst, err)
        checked.append((r, model, pinned))
        load = load_span([x["provenance"]["load_average"] for _, x in g])
        lines.append(f"| {r['stats']['tets']:,} | {p['projectors']} | {p['compositors']} | {p['world']} × {t}{' pinned' if pinned else ''} | "
                     f"{span(periods)} | {span(paces)} | {model:.3f} | {ratio:.2f} | {model / pace:.2f} | {'yes' if err <= 0.2 else 'NO'} | "
                     f"{which} | {load}, others {others:.1f} |")
    lines.append("")
    lines.append(f"Largest error (the nearer of the two measures): {worst:.0%}. The slowest rank's pace: bench/summarize_scale.py.")
    lines.append("")
    # The cluster: k nodes, the paper's layout (a projection and a compositing rank on each node, sharing its cores).
    cells = a.cells or max(cals)
    base = cals[cells] if cells in cals else None
    if base is None:
        raise SystemExit(f"no single-process run of {cells} cells")
    target = 15.7e6
    cal = base.scaled(target)
    ks = [2, 4, 8, 16]
    lines.append(f"## Predicted cluster: k nodes of {a.cores_per_node} cores, each a projection and a compositing rank "
                 f"(the paper's layout), {a.cores_per_node} threads each")
    lines.append("")
    lines.append(f"A model, not a measurement: this machine's per-core rates (calibrated on {cells:,} cells, segments scaled "
                 f"with the cube root of the cells to {target / 1e6:.1f} M cells: {cal.segments / 1e6:.0f} M segments a frame at 1024²), balanced "
                 "compositors, no TCP CPU cost. The paper's Table 1 (its 8-node cluster of 2007 GPUs, its own 15.7 M-tet "
                 "dataset, 16×16 tiles) beside it is not like for like.")
    lines.append("")
    lines.append("| nodes | " + " | ".join(f"{name}: period s (M tets/s, bound)" for name in NETWORKS) + " | paper's Table 1 M tets/s |")
    lines.append("| ---: | " + " | ".join("---" for _ in NETWORKS) + " | ---: |")
    curves = {name: [] for name in NETWORKS}
    for k in ks:
        nodes = list(range(k)) + list(range(k))
        row = []
        for name, net in NETWORKS.items():
            period, which = predict(cal, k, k, a.cores_per_node, nodes, a.cores_per_node, net)
            curves[name].append(target / period)
            row.append(f"{period:.2f} ({target / period / 1e6:.2f}, {which})")
        paper = PAPER[15.7e6].get(k)
        lines.append(f"| {k} | " + " | ".join(row) + f" | {paper / 1e6:.2f} |" if paper else f"| {k} | " + " | ".join(row) + " | – |")
    lines.append("")
    lines.append(f"Commit of the runs {base.commit[:12]}.")
    text = "\n".join(lines) + "\n"
    open(os.path.join(a.dir, "model.md"), "w").write(text)
    print(text)

    json.dump({"cells": cells, "cores_per_node": a.cores_per_node, "target_cells": target, "nodes": ks, "curves": curves,
               "measured": [{"cells": r["stats"]["tets"], "n": r["parallel"]["projectors"], "p": r["parallel"]["compositors"],
                             "pinned": pinned, "period": r["period"], "model": model} for r, model, pinned in checked],
               "single": {str(c): cal_.period for c, cal_ in cals.items()}},
              open(os.path.join(a.dir, "model.json"), "w"), indent=1)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 5))
    plot(ax, json.load(open(os.path.join(a.dir, "model.json"))))
    fig.savefig(os.path.join(a.dir, "model.png"), dpi=110, bbox_inches="tight")


def plot(ax, m):
    """The predicted tets/s against nodes on each network, the paper's Table 1, and the layouts measured here
    (one node) with the model's value for each: from model.json (bench/report.py draws it too)."""
    for name, ys in m["curves"].items():
        ax.plot(m["nodes"], [y / 1e6 for y in ys], "o--", label=f"model, {name} ({m['cores_per_node']} cores a node)")
    paper = PAPER[15.7e6]
    ax.plot(list(paper), [v / 1e6 for v in paper.values()], "ks-", label="the paper's Table 1 (15.7 M tets, its cluster)")
    cells = m["cells"]
    for k in m["measured"]:
        if k["cells"] != cells:
            continue
        ax.plot([1], [cells / k["period"] / 1e6], "x", color="C3")
        ax.plot([1], [cells / k["model"] / 1e6], "+", color="C4")
        ax.annotate(f"N{k['n']}P{k['p']}{' pinned' if k['pinned'] else ''}", (1, cells / k["period"] / 1e6), fontsize=6,
                    xytext=(4, 0), textcoords="offset points")
    ax.plot([1], [cells / m["single"][str(cells)] / 1e6], "o", color="C3",
            label=f"measured here, one node of this machine ({cells / 1e6:.1f} M cells: ● one process, × MPI layouts)")
    ax.plot([], [], "+", color="C4", label="the model of those layouts")
    ax.set_xlabel("nodes")
    ax.set_ylabel("M tets/s")
    ax.set_xticks([1] + m["nodes"])
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6, loc="upper left")
    ax.set_title("A model calibrated on one process here (dashed), not a cluster measurement", fontsize=9)

if __name__ == "__main__":
    main()
