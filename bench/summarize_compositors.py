#!/usr/bin/python3
"""Turns compositor_benchmark's JSON into a Markdown table per scene: speed and the RMSE against the
reference compositor on the same sorted lists, side by side."""
import json
import sys
from collections import defaultdict

from method_table import print_method_table
from summary_header import context_lines, print_header


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    rows = defaultdict(dict)
    for b in data["benchmarks"]:
        _, scene, method = b["name"].split("/")[:3]
        rows[scene][method] = b
    print_header("Compositor benchmark", context_lines(ctx, device=True))
    print("- time: the compositor's own per frame (device: GPU timestamps; host: wall), median of 3 iterations after a warm-up")
    print("- RMSE: premultiplied RGBA against the reference compositor on the same sorted lists\n")
    for scene, methods in rows.items():
        print_method_table(scene, methods, "reference", "RMSE", lambda b: f"{b['rmse_vs_reference']:.2e}")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
