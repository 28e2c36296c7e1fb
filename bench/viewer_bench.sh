#!/usr/bin/env bash
# The viewer's frame rate while moving and its time to the exact image at rest, as issue 23 states them:
# strata-view SCENE --size 800x640 --orbit 40 --timings FILE under Xvfb, for configs/default.toml (target:
# median moving frame <= 66 ms at a scale >= 0.25, refined_after_s <= 0.5 s) and configs/as1_assembly.toml
# (median moving frame <= 125 ms). Writes bench/results/viewer-<scene>.json (the viewer's timings file: every
# frame, the load average before and after, the commit and machine) and bench/results/viewer.md, a table of
# them. Frame rates on a shared host are distorted by whatever else runs: the load is in each file.
# Usage: bench/viewer_bench.sh [STRATA_VIEW] (default build/viewer/strata-view)
set -euo pipefail
view=${1:-build/viewer/strata-view}
out=bench/results
mkdir -p "$out"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
chmod 700 "$XDG_RUNTIME_DIR"
for scene in default as1_assembly; do
  echo "== $scene" >&2
  xvfb-run -a -s "-screen 0 1024x768x24" "$view" "configs/$scene.toml" --size 800x640 --orbit 40 --timings "$out/viewer-$scene.json" >&2
done
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
# The issue's targets: (median moving frame, least median scale, most refined_after_s), None where it sets none.
targets = {'default': (0.066, 0.25, 0.5), 'as1_assembly': (0.125, None, None)}
def check(value, bound, most=True):
    if bound is None:
        return ''
    return ' (%s %s %g: %s)' % ('target', '<=' if most else '>=', bound, 'met' if (value <= bound if most else value >= bound) else 'missed')
rows = []
for scene, (frame, scale, refined) in targets.items():
    j = json.load(open(os.path.join(out, 'viewer-%s.json' % scene)))
    p, load = j['provenance'], j['load_average']
    m = j['median_moving_s']
    rows.append('| %s | %d | %.1f ms, %.1f frames/s%s | %.3f%s | %.3f s%s | %.2f / %.2f | %s |' % (
        scene, j['moving_frames'], m * 1e3, 1 / m, check(m * 1e3, frame * 1e3), j['median_moving_scale'],
        check(j['median_moving_scale'], scale, most=False), j['refined_after_s'], check(j['refined_after_s'], refined),
        load['before'][0], load['after'][0], p['git_commit'][:12]))
    cpu, threads = p['cpu'], p['hardware_threads']
md = ['# strata-view: moving frames and time to the exact image', '',
      'bench/viewer_bench.sh: `strata-view SCENE --size 800x640 --orbit 40 --timings FILE` under Xvfb (40 frames orbiting '
      '3 degrees each, then at rest until the full-resolution exact image), on the methods the viewer starts on '
      '(viewer-SCENE.json has every frame, its phases and the methods). Machine: %s, %d hardware threads, lavapipe for '
      'the window. Load average (1 min) before and after each run as the timings file records it: the host is shared '
      'by four developers, and their builds slow every frame.' % (cpu, threads), '',
      '| scene | moving frames | median moving frame | median scale | refined_after_s | load before / after | commit |',
      '| --- | --- | --- | --- | --- | --- | --- |'] + rows
open(os.path.join(out, 'viewer.md'), 'w').write('\n'.join(md) + '\n')
print('\n'.join(md))
PY
