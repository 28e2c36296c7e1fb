#!/usr/bin/python3
"""Turns exact_list_benchmark's JSON into a Markdown table: ns per segment of the exact list kernel on
each instruction set and of the reference per-segment integration, by transfer function and list length."""
import json
import sys
from collections import defaultdict

from summary_header import print_header, single_thread_lines


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    ns = defaultdict(dict)
    methods = []
    for b in data["benchmarks"]:
        if b.get("error_occurred"):
            continue
        method, length, tf = b["name"].split("/")[:3]
        if method not in methods:
            methods.append(method)
        ns[(int(tf), int(length))][method] = (b["label"], 1e9 / b["items_per_second"])
    print_header("The CPU compositor's exact list kernel", single_thread_lines(ctx))
    print("- ns per segment (lower is better); `reference` integrates every segment by piecewise_segment,")
    print("  the others are composite_exact on 2 (SSE2), 4 (AVX2) or 8 (AVX-512) double lanes\n")
    print("| transfer function | list length | " + " | ".join(methods) + " | reference / fastest |")
    print("| --- | ---: | " + " | ".join("---:" for _ in methods) + " | ---: |")
    for (tf, n), row in sorted(ns.items()):
        label = next(iter(row.values()))[0]
        cells = [f"{row[m][1]:.2f}" if m in row else "–" for m in methods]
        fastest = min(v for _, v in row.values())
        print(f"| {label} | {n} | " + " | ".join(cells) + f" | {row['reference'][1] / fastest:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1])
