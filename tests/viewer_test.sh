#!/usr/bin/env bash
# The viewer under Xvfb: a scripted run on the default scene (cheap modules, small size), its fully
# refined picture against `strata render` of the same view, the validation layer silent.
# Usage: viewer_test.sh STRATA STRATA_VIEW SOURCE_DIR WORK_DIR
set -euo pipefail
strata=$1 view=$2 src=$3 work=$4
mkdir -p "$work"
sets=(--set render.sorter=radix --set render.compositor=exact)
timeout 240 xvfb-run -a -s "-screen 0 640x480x24" "$view" "$src/configs/default.toml" "${sets[@]}" --size 160x128 --frames 4 \
  --screenshot "$work/viewer.png" --window-screenshot "$work/window.png" --validation
"$strata" render "$src/configs/default.toml" "${sets[@]}" --set image.width=160 --set image.height=128 -o "$work/render" > /dev/null
out=$("$strata" compare "$work/render.exr" "$work/viewer.exr")
rmse=$(echo "$out" | sed -n 's/.*"rmse": \([0-9.e+-]*\).*/\1/p')
/usr/bin/python3 -c "import sys; r = float('$rmse'); sys.exit(0 if r < 1e-4 else 1)" || { echo "viewer differs from render: $out"; exit 1; }
[ -s "$work/window.png" ] || { echo "no window capture"; exit 1; }
echo "ok: viewer picture equals strata render (rmse $rmse)"
