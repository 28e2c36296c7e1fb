#!/usr/bin/env bash
# Two builds of the sorter benchmark against each other on the same device, REPS (default 3) times
# interleaved (A, B, A, B, ...), on the benchmarks FILTER picks (a --benchmark_filter regex; default: the
# sorters that merge runs on the device, on the default and the deep scenes). Writes OUT.md and OUT.json:
# per benchmark, the median of each build's times (GPU timestamps for device sorters, as the benchmark
# reports them) and B / A, with the load average of every run.
# Usage: bench/sorter_ab.sh A_SORTER_BENCHMARK A_LABEL B_SORTER_BENCHMARK B_LABEL OUT
set -euo pipefail
a=$1 a_label=$2 b=$3 b_label=$4 out=$5
reps=${REPS:-3}
filter=${FILTER:-'sort/(default|deep5k|deep50k)/(chunked_bitonic|radix|radix:key_bits=24|bucketed:placement="device")/'}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$work/xdg}
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
for ((rep = 1; rep <= reps; rep++)); do
  for side in a b; do
    bin=$a; [ $side = b ] && bin=$b
    echo "== repetition $rep of $reps: $side (load $(cut -d' ' -f1 /proc/loadavg))" >&2
    "$bin" --benchmark_filter="$filter" --benchmark_out="$work/$side-$rep.json" --benchmark_out_format=json > /dev/null
  done
done
/usr/bin/python3 - "$work" "$a_label" "$b_label" "$out" "$reps" <<'PYEOF'
import glob, json, os, statistics, sys
work, a_label, b_label, out, reps = sys.argv[1:]
times, loads, context = {}, {}, {}
for side in ("a", "b"):
    for f in sorted(glob.glob(os.path.join(work, f"{side}-*.json"))):
        d = json.load(open(f))
        context[side] = d["context"]
        loads.setdefault(side, []).append(d["context"].get("load_avg", [None])[0])
        for bm in d["benchmarks"]:
            # A method that refuses a scene (bitonic on lists past D) reports an error and no time.
            if bm.get("run_type", "iteration") != "iteration" or bm.get("error_occurred"):
                continue
            name = bm["name"].replace("/iterations:3/manual_time", "")
            times.setdefault(name, {}).setdefault(side, []).append(bm["real_time"] if bm["time_unit"] == "ms" else bm["real_time"] / 1e6)
lines = [f"# {b_label} against {a_label} (bench/sorter_ab.sh)", "",
         f"The sorter benchmark of each build, {reps} runs each, interleaved, on the same device; each number the median "
         "of its runs' times (per frame: GPU timestamps for device sorters, as the benchmark reports them). Load averages: "
         f"{a_label} {', '.join(f'{x:.2f}' for x in loads.get('a', []) if x is not None)}; "
         f"{b_label} {', '.join(f'{x:.2f}' for x in loads.get('b', []) if x is not None)}.", "",
         f"| benchmark | {a_label} ms | {b_label} ms | {b_label} / {a_label} |", "| --- | ---: | ---: | ---: |"]
rows = []
for name, by in times.items():
    if "a" not in by or "b" not in by:
        continue
    ma, mb = statistics.median(by["a"]), statistics.median(by["b"])
    rows.append({"benchmark": name, a_label: by["a"], b_label: by["b"], "median_a_ms": ma, "median_b_ms": mb})
    lines.append(f"| {name} | {ma:.2f} | {mb:.2f} | {mb / ma:.3f} |")
text = "\n".join(lines) + "\n"
open(out + ".md", "w").write(text)
json.dump({"a": a_label, "b": b_label, "rows": rows, "context": context}, open(out + ".json", "w"), indent=1)
print(text)
PYEOF
