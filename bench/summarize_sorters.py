#!/usr/bin/python3
"""Turns sorter_benchmark's JSON into a Markdown table per scene, like for like: device sorters against
the paper's bitonic on the same device (and against the device's memory-bound limit: 32 B a segment over
its copy bandwidth, the same for every method), host sorters beside them but never in the same ratio, and
bucketed on the device against every single exact device method. The issue's targets are checked."""
import json
import sys
from collections import defaultdict

from summary_header import context_lines, print_header

DEVICE_BUCKETED = 'bucketed:placement="device"'


def exact(b):
    return b.get("inversions", 1) == 0 and "key_bits" not in b["method"] and not b["method"].startswith("kbuffer")


def main(path):
    data = json.load(open(path))
    ctx = data["context"]
    rows = defaultdict(dict)
    refused = defaultdict(dict)
    for b in data["benchmarks"]:
        _, scene, method = b["name"].split("/")[:3]
        b["method"] = method
        if b.get("error_occurred"):
            refused[scene][method] = b.get("error_message", "error")
        else:
            rows[scene][method] = b
    print_header("Sorter benchmark", context_lines(ctx, device=True))
    print("- time: the sorter's own per frame (device sorters: GPU timestamps; host sorters: wall), median of 3 iterations after a "
          "warm-up (which includes bucketed's measurements). Device and host sorters are not compared in one ratio: on lavapipe "
          "the device is a CPU emulation of a GPU on the same cores.")
    print("- bytes/segment: what the sorter's kernels read and wrote (work counters), per segment; limit: 32 B a segment over the "
          "device's copy bandwidth (a copy kernel, bytes read and written), the same for every method\n")
    for scene, methods in rows.items():
        any_b = next(iter(methods.values()))
        print(f"## {scene}: {int(any_b['segments']):,} segments, longest list {int(any_b['longest_list'])}\n")
        base = methods.get("bitonic", {}).get("items_per_second")
        limit = next((b["limit_s"] for b in methods.values() if "limit_s" in b), None)
        print("| method | where | ms | M segments/s | × bitonic (same device) | bytes/segment | × limit | inversions |")
        print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for m, b in sorted(methods.items(), key=lambda kv: -kv[1]["items_per_second"]):
            device = bool(b["device"])
            ratio = f"{b['items_per_second'] / base:.1f}" if device and base else "–"
            bps = f"{b['bytes_per_segment']:.0f}" if "bytes_per_segment" in b else "–"
            over = f"{b['real_time'] / 1e3 / b['limit_s']:.1f}" if device and "limit_s" in b else "–"
            print(f"| {m} | {'device' if device else 'host'} | {b['real_time']:.2f} | {b['items_per_second'] / 1e6:.1f} | {ratio} | "
                  f"{bps} | {over} | {int(b['inversions'])} |")
        for m, why in refused.get(scene, {}).items():
            print(f"| {m} | device | refused | – | – | – | – | – |")
        print()
        if limit:
            print(f"Memory-bound limit on this device: {limit * 1e3:.2f} ms ({32 * int(any_b['segments']) / 1e6:.1f} MB at "
                  f"{next(b['copy_bandwidth'] for b in methods.values() if 'copy_bandwidth' in b) / 1e9:.2f} GB/s).\n")
        for m, why in refused.get(scene, {}).items():
            print(f"{m} refused: {why}\n")
        dev_exact = {m: b for m, b in methods.items() if b["device"] and exact(b)}
        if dev_exact:
            top = max(dev_exact.items(), key=lambda kv: kv[1]["items_per_second"])
            if base:
                print(f"Best exact device sorter: {top[0]}, {top[1]['items_per_second'] / base:.1f}× bitonic on the same device"
                      + (" (target ≥ 20×)." if scene.startswith("default") else "."))
            chunked = methods.get("chunked_bitonic", {}).get("items_per_second")
            if chunked and scene.startswith("deep"):
                print(f"Best exact device sorter: {top[0]}, {top[1]['items_per_second'] / chunked:.1f}× chunked_bitonic on the same "
                      "device (target ≥ 20× on the deep scene).")
            host_exact = {m: b for m, b in methods.items() if not b["device"] and exact(b)}
            if host_exact:
                h = max(host_exact.items(), key=lambda kv: kv[1]["items_per_second"])
                print(f"Best exact host sorter: {h[0]}, {h[1]['items_per_second'] / top[1]['items_per_second']:.1f}× the best exact "
                      "device sorter (host: the CPU; device: as above).")
        if DEVICE_BUCKETED in methods:
            b = methods[DEVICE_BUCKETED]
            singles = {m: x for m, x in dev_exact.items() if m != DEVICE_BUCKETED and not m.startswith("bucketed")}
            worse = [f"{m} ({b['real_time'] / x['real_time']:.2f}× its time)" for m, x in singles.items() if b["real_time"] > 1.05 * x["real_time"]]
            print("bucketed on the device against every single exact device method (within 5 %): " +
                  ("met." if not worse else "missed: slower than " + ", ".join(worse) + "."))
        print()


if __name__ == "__main__":
    main(sys.argv[1])
