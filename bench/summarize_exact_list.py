#!/usr/bin/python3
"""Turns exact_list_benchmark's JSON into Markdown tables: ns per segment of the exact list kernel on
each instruction set and of the reference per-segment integration, by transfer function and list length;
then the fused exact path on the ParaView-style scene per transfer function and thread count (the median
of its interleaved frames), against the issue's target of 7 ns per segment with 2 threads."""
import json
import statistics
import sys
from collections import defaultdict

from summary_header import print_header, single_thread_lines


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    ns = defaultdict(dict)
    methods = []
    fused = defaultdict(list)
    for b in data["benchmarks"]:
        if b.get("error_occurred") or b.get("run_type") == "aggregate":
            continue
        if b["name"].startswith("fused/"):
            args = dict(part.split(":") for part in b["name"].split("/")[2:4])
            fused[(int(args["tf"]), int(args["threads"]))].append(b)
            continue
        method, length, tf = b["name"].split("/")[:3]
        if method not in methods:
            methods.append(method)
        ns[(int(tf), int(length))][method] = (b["label"], 1e9 / b["items_per_second"])
    # Interleaved runs list the kernels in any order; the table keeps one.
    order = ["reference", "avx512", "avx2", "sse2"]
    methods.sort(key=lambda m: order.index(m) if m in order else len(order))
    print_header("The CPU compositor's exact list kernel", single_thread_lines(ctx))
    print(f"- git: {ctx.get('git_commit', 'unknown')}")
    print("- ns per segment (lower is better); `reference` integrates every segment by piecewise_segment,")
    print("  the others are composite_exact on 2 (SSE2), 4 (AVX2) or 8 (AVX-512) double lanes\n")
    print("| transfer function | list length | " + " | ".join(methods) + " | reference / fastest |")
    print("| --- | ---: | " + " | ".join("---:" for _ in methods) + " | ---: |")
    for (tf, n), row in sorted(ns.items()):
        label = next(iter(row.values()))[0]
        cells = [f"{row[m][1]:.2f}" if m in row else "–" for m in methods]
        fastest = min(v for _, v in row.values())
        print(f"| {label} | {n} | " + " | ".join(cells) + f" | {row['reference'][1] / fastest:.2f} |")
    if fused:
        some = next(iter(fused.values()))[0]
        print(f"\n## The fused exact path on the ParaView-style scene ({int(some['segments']):,} segments)\n")
        print("`cpu` compositor, `method = exact`, `fused = true` (each list sorted and composited in one pass) on")
        print("configs/paraview.toml's lists as auto's projector leaves them; the median of each case's frames, the")
        print("cases' frames interleaved at random. Crossing: the share of segments a control point cuts.\n")
        print("| transfer function | crossing | ns / segment, 1 thread | ns / segment, 2 threads | 2 threads / 1 | target (2 threads ≤ 7 ns) |")
        print("| --- | ---: | ---: | ---: | ---: | --- |")
        for tf in sorted({t for t, _ in fused}):
            cell = {}
            for threads in (1, 2):
                runs = fused.get((tf, threads), [])
                if runs:
                    cell[threads] = statistics.median(r["real_time"] * 1e6 / r["segments"] for r in runs)
            first = fused[(tf, min(t for x, t in fused if x == tf))][0]
            two = cell.get(2)
            print(f"| {first['label']} | {first['crossing_share'] * 100:.1f} % | {cell.get(1, float('nan')):.2f} | "
                  f"{two if two is not None else float('nan'):.2f} | {cell[1] / two if two and 1 in cell else float('nan'):.2f} | "
                  f"{'met' if two is not None and two <= 7.0 else 'missed'} |")


if __name__ == "__main__":
    main(sys.argv[1])
