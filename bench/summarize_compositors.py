#!/usr/bin/python3
"""Turns compositor_benchmark's JSON into a Markdown table per scene: speed and the RMSE against the
reference compositor on the same sorted lists, side by side."""
import json
import sys
from collections import defaultdict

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
        any_b = next(iter(methods.values()))
        print(f"## {scene}: {int(any_b['segments']):,} segments, longest list {int(any_b['longest_list'])}\n")
        print("| method | where | ms | M segments/s | × reference | RMSE |")
        print("| --- | --- | ---: | ---: | ---: | ---: |")
        base = methods.get("reference", {}).get("items_per_second")
        for m, b in sorted(methods.items(), key=lambda kv: -kv[1]["items_per_second"]):
            speed = b["items_per_second"]
            ratio = f"{speed / base:.1f}" if base else "–"
            where = "device" if b["device"] else "host"
            print(f"| {m} | {where} | {b['real_time']:.2f} | {speed / 1e6:.1f} | {ratio} | {b['rmse_vs_reference']:.2e} |")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
