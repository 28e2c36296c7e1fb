#!/usr/bin/python3
"""projector_benchmark's JSON as a Markdown table, with the issue's targets checked."""
import json
import sys
from collections import defaultdict


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    rows = defaultdict(dict)
    skipped = []
    for b in data["benchmarks"]:
        _, scene, name, threads = b["name"].split("/")[:4]
        if b.get("error_occurred"):  # a projector this CPU cannot run
            skipped.append(f"{b['name']}: {b.get('error_message', '')}")
            continue
        rows[scene][(name, int(threads.split(":")[1]))] = b
    print("# Projector benchmark\n")
    print(f"- cpu: {ctx.get('cpu')} × {ctx.get('num_cpus')}\n- git: {ctx.get('git_commit')}\n- date: {ctx.get('date')}")
    print(f"- load average at start: {ctx.get('load_average_at_start')}\n- time: the whole projection, lists built; median of 3\n")
    for line in skipped:
        print(f"- not run: {line}")
    if skipped:
        print()
    for scene, r in rows.items():
        seg = int(next(iter(r.values()))["segments"])
        print(f"## {scene}: {seg:,} segments at 1024²\n")
        print("| projector | threads | ms | M segments/s | M tets/s | × scalar (same threads) | peak / bound |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for (name, t), b in sorted(r.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            base = r.get(("scalar", t))
            ratio = b["items_per_second"] / base["items_per_second"] if base else float("nan")
            print(f"| {name} | {t} | {b['real_time']:.0f} | {b['items_per_second'] / 1e6:.1f} | {b['tets_per_s'] / 1e6:.2f} | "
                  f"{ratio:.2f} | {b['peak_over_bound']:.2f} |")
        best = max(r.items(), key=lambda kv: kv[1]["items_per_second"])
        print(f"\nbest: {best[0][0]} with {best[0][1]} threads, {best[1]['items_per_second'] / 1e6:.0f} M segments/s (target ≥ 100).")
        for name in {n for n, _ in r}:
            if (name, 1) in r and (name, 2) in r:
                print(f"- {name}: 2 threads = {r[(name, 2)]['items_per_second'] / r[(name, 1)]['items_per_second']:.2f} × 1 thread (target ≥ 1.8)")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
