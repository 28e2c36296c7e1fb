#!/usr/bin/env bash
# Issue 22's check on every shared mesh (../shared/data, or tests/data where the shared folder is absent):
# `strata render` with the vulkan projector against the scalar one, the same sorter and compositor (cpu,
# exact), at SIZE² (default 512): the images' max difference (`strata compare`), and the run records'
# segments and covered pixels. Writes bench/results/vulkan-meshes.md.
# Usage: bench/vulkan_meshes.sh [STRATA]
set -euo pipefail
strata=${1:-build/strata}
size=${SIZE:-512}
data=../shared/data
[ -d "$data" ] || data=tests/data
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/vulkan-meshes.md
# Read before the results file is rewritten, which would itself make the tree dirty.
rev=$(git rev-parse --short HEAD)$(git diff --quiet || echo +dirty)
rows=()
for mesh in "$data"/*.vtk; do
  name=$(basename "$mesh" .vtk)
  scene="$work/$name.toml"
  printf '[mesh]\npath = "%s"\n[image]\nwidth = %s\nheight = %s\n' "$(realpath "$mesh")" "$size" "$size" > "$scene"
  for p in scalar vulkan; do
    echo "== $name, $p" >&2
    "$strata" render "$scene" --set render.projector.name=$p --set render.sorter=cpu --set render.compositor.name=cpu \
      --set render.compositor.method=exact --set render.warmup=0 -o "$work/$name-$p" > /dev/null
  done
  diff=$("$strata" compare "$work/$name-scalar.exr" "$work/$name-vulkan.exr" | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["max_abs"])')
  rows+=("$(/usr/bin/python3 - "$work/$name-scalar.json" "$work/$name-vulkan.json" "$name" "$diff" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
sa, sb = a["stats"], b["stats"]
same = sa["segments"] == sb["segments"] and sa["covered_pixels"] == sb["covered_pixels"]
print(f"| {sys.argv[3]} | {sa['tets']:,} | {sa['segments']:,} | {sb['segments']:,} | {sa['covered_pixels']:,} | "
      f"{sb['covered_pixels']:,} | {float(sys.argv[4]):.2e} | {'yes' if same and float(sys.argv[4]) <= 1e-5 else 'NO'} | "
      f"{a['phases']['project']:.3f} | {b['phases']['project']:.3f} |")
PY
)")
done
{
  echo "# The vulkan projector against scalar on every shared mesh"
  echo
  echo "\`strata render\` of each mesh at ${size}² (default camera and transfer function), \`cpu\` sorter and \`cpu\` exact"
  echo "compositor behind each projector; max abs: \`strata compare\` of the two images. Target (issue 22): max error"
  echo "≤ 1e-5 and the same segments and covered pixels. Project s: one frame, no warm-up (the vulkan projector's"
  echo "includes its mesh upload and its shaders' first compilation), on lavapipe, a CPU emulation of a GPU."
  echo
  echo "- git: $rev; device: $("$strata" devices | head -1); load average $(cut -d' ' -f1-3 /proc/loadavg)"
  echo
  echo "| mesh | cells | segments, scalar | segments, vulkan | covered, scalar | covered, vulkan | max abs | met | project s, scalar | project s, vulkan |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |"
  printf '%s\n' "${rows[@]}"
} > "$out"
cat "$out"
