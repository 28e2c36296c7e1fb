#!/usr/bin/env python3
"""bench/results/scale/scale.md from the run records bench/scale_run.sh wrote: per run the period and
throughput, the share of `pack` + `build` in the period (issue 24's target: at most 5 %), and per rank the
median over the timed frames of each step. Usage: summarize_scale.py DIR"""
import glob
import json
import os
import re
import statistics
import sys

STEPS = ["project", "pack", "exchange", "transfer", "build", "sort", "composite", "assemble", "write"]


def median_step(rank, step):
    return statistics.median(fr.get(step, 0.0) for fr in rank["frames"] if fr["frame"] >= 0)


def slowest_pace(r):
    """The median gap between successive timed frames at the slowest rank: a projection rank's frames end
    as it finishes projecting them, a compositor's as it has assembled them. The period (gaps between
    images at compositor 0) is the frame time of a long run; in a short one the compositors drain the
    frames the double-buffered exchange holds once projection has stopped, with the projection ranks' cores
    to themselves on a shared machine, so the last gaps can be shorter than any rank's own pace."""
    worst = 0.0
    for rk in r["ranks"]:
        key = "project_end" if rk["role"] == "projector" else "assemble_end"
        ends = [fr[key] for fr in rk["frames"] if fr["frame"] >= 0]
        gaps = [b - a for a, b in zip(ends, ends[1:])]
        if gaps:
            worst = max(worst, statistics.median(gaps))
    return worst


def layout(r, path):
    """N, P, processes, and how: "pinned" (ranks bound to a core each, one thread), "1thread" (one process on
    one thread, the cluster model's calibration) or ""."""
    p = r["parallel"]
    how = next((h for h in ("pinned", "1thread") if path.endswith(f"-{h}.json")), "")
    return p["projectors"], p["compositors"], p["world"], how


def main():
    out = sys.argv[1]
    runs = []
    for f in sorted(glob.glob(os.path.join(out, "lattice*.json"))):
        r = json.load(open(f))
        if "ranks" not in r or "period" not in r:
            continue
        t = open(f[:-5] + ".time").read() if os.path.exists(f[:-5] + ".time") else ""
        rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", t)
        wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", t)
        check = open(f[:-5] + ".check").read().strip() if os.path.exists(f[:-5] + ".check") else "–"
        runs.append((f, r, rss and int(rss.group(1)) / 1024, wall and wall.group(1), check))
    runs.sort(key=lambda x: (x[1]["stats"]["tets"], x[1]["parallel"]["world"] > 1, layout(x[1], x[0])))
    first = runs[0][1]
    prov = first["provenance"]
    comp = first["modules"]["compositor"]["params"]
    lines = ["# Scale runs (this machine: %d hardware threads)\n" % prov["hardware_threads"], ""]
    lines.append(
        "Frame = the run record's `period`: the median wall time between successive frames' images written at compositor 0, "
        f"over {first['parallel']['frames']} timed frames after one warm-up, the camera turning a degree a frame; it counts "
        "every step of the overlapped pipeline once, writing the image files included. Projector "
        f"{first['modules']['projector']['name']}, sorter {first['modules']['sorter']['name']}, compositor "
        f"{first['modules']['compositor']['name']} (method {comp.get('method')}, fused {comp.get('fused')}), "
        f"{first['scene']['image']['width']}×{first['scene']['image']['height']}, "
        f"{first['scene']['render']['tiles'][0]}×{first['scene']['render']['tiles'][1]} tiles. "
        "Every rank shares this machine's cores (other developers' builds too: see the load), so a split can only show "
        "overheads here; `pinned` is two ranks each bound to its own core with one thread, `1 thread` the single process on one "
        "thread (the cluster model's calibration). Commit "
        f"{prov['git_commit'][:12]}, {prov['cpu']}. pack + build: their share of the period, the slowest rank's of each.")
    lines.append("")
    lines.append("| cells | N | P | ranks | period s | slowest rank's pace s | M tets/s (period) | period / (1, 1) | pack + build | "
                 "segments | peak RSS MiB | wall | image vs (1, 1) | load average |")
    lines.append("| ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- | ---: |")
    base = {}
    for f, r, rss, wall, check in runs:
        n, p, world, how = layout(r, f)
        if world == 1 and not how:
            base[r["stats"]["tets"]] = r["period"]
    for f, r, rss, wall, check in runs:
        n, p, world, how = layout(r, f)
        tets = r["stats"]["tets"]
        pack = max(median_step(rk, "pack") for rk in r["ranks"])
        build = max(median_step(rk, "build") for rk in r["ranks"])
        ratio = f"{r['period'] / base[tets]:.2f}×" if tets in base else "–"
        ranks = ("1 process" + (", 1 thread" if how else "")) if world == 1 else f"{world}" + (" pinned" if how else "")
        lines.append(f"| {tets:,} | {n} | {p} | {ranks} | {r['period']:.2f} | {slowest_pace(r):.2f} | {tets / r['period'] / 1e6:.2f} | {ratio} | "
                     f"{(pack + build) / r['period']:.1%} | {r['stats']['segments']:,} | "
                     f"{rss:.0f} | {wall} | {check} | {r['provenance']['load_average']:.2f} |")
    lines.append("")
    lines.append("Slowest rank's pace: " + " ".join(slowest_pace.__doc__.split()))
    lines.append("")
    lines.append("Per rank, the median over the timed frames of each step's seconds (DESIGN.md `ranks`; `exchange`: what the "
                 "rank's own threads waited on the exchange; `transfer`: the frame on the exchange thread, overlapping the "
                 "others; `build`: the compositor's host gather of its lists from the received shares).")
    lines.append("")
    lines.append("| cells | N | P | rank | role | " + " | ".join(STEPS) + " |")
    lines.append("| ---: | ---: | ---: | ---: | --- | " + " | ".join("---:" for _ in STEPS) + " |")
    for f, r, rss, wall, check in runs:
        n, p, world, how = layout(r, f)
        for rk in r["ranks"]:
            lines.append(f"| {r['stats']['tets']:,} | {n} | {p}{' ' + how if how else ''} | {rk['rank']} | {rk['role']} | " +
                         " | ".join(f"{median_step(rk, s):.3f}" for s in STEPS) + " |")
    text = "\n".join(lines) + "\n"
    open(os.path.join(out, "scale.md"), "w").write(text)
    print(text)


if __name__ == "__main__":
    main()
