#!/bin/bash
# Mesh reading speed on a large file: the default scene's lattice at CELLS (default [204, 204, 205],
# 51.2 M tetrahedra) written by `strata convert` as binary legacy VTK and as VTU, each read REPEAT times
# (default 3) by bench/mesh_read_benchmark in a fresh process (warm page cache: memory speed, not the
# disk's). Writes bench/results/mesh-read.json and mesh-read.md. Needs about 4 GB in TMP (default /tmp).
# Usage: bench/read_speed.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cells=${CELLS:-[204, 204, 205]}
repeat=${REPEAT:-3}
tmp=$(mktemp -d "${TMP:-/tmp}/strata-read.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
echo "generating the lattice ($cells)..." >&2
"$build/strata" convert configs/default.toml "$tmp/lattice.vtk" --set "mesh.cells=$cells" >&2
"$build/strata" convert "$tmp/lattice.vtk" "$tmp/lattice.vtu" >&2
runs="$tmp/runs.jsonl"
for f in "$tmp/lattice.vtk" "$tmp/lattice.vtu"; do
  for i in $(seq "$repeat"); do
    echo "reading $(basename "$f") ($i of $repeat)" >&2
    "$build/bench/mesh_read_benchmark" "$f" >> "$runs"
  done
done
/usr/bin/python3 - "$runs" "$(cut -d' ' -f1 /proc/loadavg)" "$(git rev-parse --short HEAD)" <<'PY'
import json, statistics, sys, platform
runs = [json.loads(l) for l in open(sys.argv[1])]
by = {}
for r in runs:
    by.setdefault(r["format"], []).append(r)
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
out = {"cpu": cpu, "load_average_at_end": float(sys.argv[2]), "git_commit": sys.argv[3], "runs": runs}
json.dump(out, open("bench/results/mesh-read.json", "w"), indent=1)
with open("bench/results/mesh-read.md", "w") as md:
    md.write("# Reading a large mesh\n\n")
    t = runs[0]
    md.write(f"{t['tets']:,} tetrahedra, {t['points']:,} points (mesh in memory: {t['mesh_bytes'] / 1e6:.0f} MB); "
             f"median of {len(runs) // len(by)} reads each in a fresh process, warm page cache; {cpu}; "
             f"git {sys.argv[3]}; load average {sys.argv[2]} at the end.\n\n")
    md.write("| format | file MB | read s | validate s | read MB/s | read + validate MB/s | peak memory ÷ mesh |\n")
    md.write("| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n")
    for fmt, rs in by.items():
        med = lambda k: statistics.median(r[k] for r in rs)
        md.write(f"| {fmt} | {rs[0]['file_bytes'] / 1e6:.0f} | {med('read_s'):.2f} | {med('validate_s'):.2f} | "
                 f"{med('read_mb_per_s'):.0f} | {med('read_and_validate_mb_per_s'):.0f} | {med('peak_over_mesh'):.2f} |\n")
    md.write("\nTarget: ≥ 200 MB/s, memory ≈ the mesh. Peak memory is the process's peak resident set less its size "
             "before reading, over the bytes of positions, tetrahedra and scalars.\n")
print(open("bench/results/mesh-read.md").read())
PY
