#!/usr/bin/python3
"""Turns sorter_benchmark's JSON into a Markdown table per scene, with the issue's targets checked:
the best sorter against the paper's bitonic baseline on the default scene, and bucketed against the
best single method on every scene."""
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
    print_header("Sorter benchmark", context_lines(ctx, device=True))
    print(f"- time: the sorter's own per frame (device sorters: GPU timestamps; host sorters: wall), median of 3 iterations after a warm-up\n")
    for scene, methods in rows.items():
        base = print_method_table(scene, methods, "bitonic", "inversions", lambda b: str(int(b["inversions"])))
        exact = {m: b for m, b in methods.items() if b["inversions"] == 0 and m != "bucketed"}
        best = max(exact.items(), key=lambda kv: kv[1]["items_per_second"]) if exact else None
        if best and "bucketed" in methods:
            ratio = methods["bucketed"]["items_per_second"] / best[1]["items_per_second"]
            verdict = "at least as fast" if ratio >= 1.0 else "slower"
            print(f"\nbucketed vs the best other exact method ({best[0]}): {ratio:.2f}× — {verdict}.")
        if scene.startswith("default") and base:
            top = max(methods.items(), key=lambda kv: kv[1]["items_per_second"] if kv[1]["inversions"] == 0 else 0)
            print(f"\nbest exact method on {scene}: {top[0]}, {top[1]['items_per_second'] / base:.0f}× bitonic (target ≥ 20×).")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
