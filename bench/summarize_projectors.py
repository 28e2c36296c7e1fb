#!/usr/bin/python3
"""projector_benchmark's JSON as a Markdown table, with the issue's targets checked and the ranking that
`projector = auto` follows (core/auto_modules.cpp) set beside the measured one."""
import json
import statistics
import sys
from collections import defaultdict

from summary_header import context_lines, print_header


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    # One frame per repetition: each figure is the median over a benchmark's repetitions (its ms, and
    # the rates from it), the fastest frame alongside.
    frames = defaultdict(list)
    probe = defaultdict(list)  # threads: the machine probe's frame times
    skipped = set()
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        kind, scene, name, threads = b["name"].split("/")[:4]
        if kind == "machine":
            probe[int(threads.split(":")[1])].append(b["real_time"])
            continue
        if b.get("error_occurred"):  # a projector this CPU cannot run
            skipped.add(f"{scene}/{name}/{threads}: {b.get('error_message', '')}")
            continue
        frames[(scene, name, int(threads.split(":")[1]))].append(b)
    rows = defaultdict(dict)
    for (scene, name, t), runs in frames.items():
        ms = statistics.median(r["real_time"] for r in runs)
        first = runs[0]
        rows[scene][(name, t)] = {
            "real_time": ms, "best": min(r["real_time"] for r in runs), "frames": len(runs),
            "items_per_second": first["segments"] / (ms / 1e3), "tets_per_s": first["tets_per_s"] * first["real_time"] / ms,
            "segments": first["segments"], "peak_over_bound": first["peak_over_bound"], "width": int(first.get("width", 1024)),
            "count_s": statistics.median(r["count_s"] for r in runs), "fill_s": statistics.median(r["fill_s"] for r in runs)}
    print_header("Projector benchmark", context_lines(ctx))
    print("- time: the whole projection, lists built; the median of a benchmark's frames "
          "(their number is given for each scene), the benchmarks' frames interleaved at random (best: the fastest frame)\n")
    probe_ratio = None
    if probe.get(1) and probe.get(2):
        # Each thread runs the same loop, so 2 threads at full speed take the time of one.
        probe_ratio = 2 * statistics.median(probe[1]) / statistics.median(probe[2])
        spread = statistics.pstdev(probe[2]) / statistics.mean(probe[2]) * 100
        print(f"- machine probe (the same integer loop on each thread, no memory; {len(probe[2])} frames interleaved with the rest): "
              f"2 threads = {2 * statistics.median(probe[1]) / statistics.median(probe[2]):.2f} × 1 thread "
              f"({2 * min(probe[1]) / min(probe[2]):.2f} from the best frames; their 2-thread frames vary by {spread:.0f} % "
              f"against {statistics.pstdev(probe[1]) / statistics.mean(probe[1]) * 100:.0f} % for 1 thread). "
              f"A projector whose work divides evenly between the threads can at best match it.\n")
    for line in sorted(skipped):
        print(f"- not run: {line}")
    if skipped:
        print()
    for scene, r in rows.items():
        seg = int(next(iter(r.values()))["segments"])
        frames_each = min(v["frames"] for v in r.values())
        width = next(iter(r.values()))["width"]
        print(f"## {scene}: {seg:,} segments at {width}², median of {frames_each} frames\n")
        if scene.endswith("_centroid"):
            print("The same scene with order = centroid: its cells sorted back to front by centroid depth each frame "
                  "(inside the time) and visited in that order.\n")
        print("| projector | threads | ms | best ms | count s | fill s | M segments/s | M tets/s | × scalar (same threads) | × scalar, best frames | peak / bound |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for (name, t), b in sorted(r.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            base = r.get(("scalar", t))
            ratio = b["items_per_second"] / base["items_per_second"] if base else float("nan")
            best_ratio = base["best"] / b["best"] if base else float("nan")
            print(f"| {name} | {t} | {b['real_time']:.0f} | {b['best']:.0f} | {b['count_s']:.3f} | {b['fill_s']:.3f} | "
                  f"{b['items_per_second'] / 1e6:.1f} | {b['tets_per_s'] / 1e6:.2f} | {ratio:.2f} | {best_ratio:.2f} | {b['peak_over_bound']:.2f} |")
        # The targets are for the cells in their stored order.
        centroid = scene.endswith("_centroid")
        best = max(r.items(), key=lambda kv: kv[1]["items_per_second"])
        print(f"\nbest: {best[0][0]} with {best[0][1]} threads, {best[1]['items_per_second'] / 1e6:.0f} M segments/s "
              f"({best[1]['segments'] / best[1]['best'] / 1e3:.0f} in its best frame{'' if centroid else '; target ≥ 100'}).")
        # The target: 2 threads at least 1.8 × one, or, where the probe gave a second thread less than 1.9,
        # at least 0.95 of the probe's ratio.
        target = 1.8 if probe_ratio is None or probe_ratio >= 1.9 else 0.95 * probe_ratio
        for name in sorted({n for n, _ in r}):
            if (name, 1) in r and (name, 2) in r:
                ratio = r[(name, 2)]['items_per_second'] / r[(name, 1)]['items_per_second']
                verdict = "" if centroid else f"; target ≥ {target:.2f}: {'met' if ratio >= target else 'missed'}"
                print(f"- {name}: 2 threads = {ratio:.2f} × 1 thread "
                      f"({r[(name, 1)]['best'] / r[(name, 2)]['best']:.2f} from the best frames{verdict})")
        print()
    ranking(rows, ctx)


def ranking(rows, ctx):
    """Projectors by the geometric mean of their 2-thread speed over the scenes in stored order, and each
    instruction-set level's fastest: what a fixed ranking by CPU features should say."""
    scenes = [s for s in rows if not s.endswith("_centroid")]
    names = sorted({n for s in scenes for n, t in rows[s] if t == 2 and all((n, 2) in rows[x] for x in scenes)})
    if not names:
        return
    mean = {n: statistics.geometric_mean(rows[s][(n, 2)]["items_per_second"] for s in scenes) for n in names}
    order = sorted(names, key=lambda n: -mean[n])
    print("## Ranking (2 threads)\n")
    print(f"M segments/s: the geometric mean over {', '.join(scenes)}, then each scene's.\n")
    print("| projector | geometric mean | " + " | ".join(scenes) + " |")
    print("| --- | ---: | " + " | ".join("---:" for _ in scenes) + " |")
    for n in order:
        print(f"| {n} | {mean[n] / 1e6:.1f} | " + " | ".join(f"{rows[s][(n, 2)]['items_per_second'] / 1e6:.1f}" for s in scenes) + " |")
    needs = {"halfspace8": "AVX-512", "avx2": "AVX2", "halfspace": "AVX2", "sse": "SSE4.1", "scalar": "none"}
    levels = ["AVX-512", "AVX2", "SSE4.1", "none"]
    said = ["with AVX-512", "with AVX2 but no AVX-512", "with SSE4.1 but no AVX2", "with none of them"]
    print("\nBy geometric mean, the fastest projector a CPU runs:")
    for i, level in enumerate(levels):
        allowed = [n for n in order if needs.get(n, "AVX-512") in levels[i:]]
        if allowed:
            print(f"- {said[i]}: {allowed[0]}")
    if "auto_projector" in ctx:
        print(f"\n`projector = auto` on this CPU (core/auto_modules.cpp): {ctx['auto_projector']}")
    print()


if __name__ == "__main__":
    main(sys.argv[1])
