#!/usr/bin/python3
"""Turns list_sort_benchmark's JSON into a Markdown table: M segments/s of each way of sorting one list,
by list length, shuffled, nearly sorted and shuffled in blocks of 8, the fastest of each row in bold."""
import json
import sys
from collections import defaultdict

from summary_header import print_header, single_thread_lines


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    speed = defaultdict(dict)
    methods = []
    for b in data["benchmarks"]:
        method, length, order = b["name"].split("/")[:3]
        if method not in methods:
            methods.append(method)
        speed[(int(order), int(length))][method] = b["items_per_second"] / 1e6
    print_header("Sorting one pixel's list on the CPU", single_thread_lines(ctx))
    print("- lists of 16-byte segments, depths uniform over a narrow range; M segments sorted per second")
    print("- `window`: each segment ranked among its 16 neighbours either side in vector lanes (the widest this CPU runs),")
    print("  radix where a segment lies further than that from its place (the shuffled lists past 17)")
    print("- `chosen` is sort_list_cpu: `window` except for lists up to 32 with at most one in four segments before its")
    print("  predecessor (insertion sort); where `window` refuses, insertion sort up to 32, then insertion sort while it shifts")
    print("  at most 4 per segment, else radix; `chosen_comparison` the same with std::sort in radix's place\n")
    for order, label in ((0, "shuffled"), (1, "nearly sorted (every fifth pair swapped)"),
                         (2, "blocks of 8 shuffled (as a lattice's storage order gives: each segment within 7 places of its place)")):
        print(f"## {label}\n")
        print("| length | " + " | ".join(methods) + " |")
        print("| ---: | " + " | ".join("---:" for _ in methods) + " |")
        for (o, n), row in sorted(speed.items()):
            if o != order:
                continue
            best = max(v for m, v in row.items() if not m.startswith("chosen"))
            cells = []
            for m in methods:
                v = row.get(m)
                cells.append("–" if v is None else (f"**{v:.0f}**" if v == best and not m.startswith("chosen") else f"{v:.0f}"))
            print(f"| {n} | " + " | ".join(cells) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
