#!/usr/bin/env bash
# The viewer under Xvfb, scripted, every figure against one derived without it:
#  1. the fastest exact methods by default (by this CPU's features): the refined image of the scene's own
#     view equals `strata render` with those methods; an orbit, a move that cancels the refinement, and
#     the saved view, which `strata render` reproduces; the timings file's frames;
#  2. a Vulkan method set (--set starts on it) against `strata render`, the validation layer silent;
#  3. split view: the window left of the divider is A's render, right of it B's, and the panel's figures
#     are `strata compare` of the two renders (a known difference: exact against Ns samples from a table of
#     4 entries, 14% at most on this scene; one sample per segment of the full table differs by less than
#     1/255 here, too little to see);
#  4. difference map: every pixel the colour Inferno (matplotlib's) gives |A - B| / max, the max as
#     strata's renders give it; B against the exact reference: `strata compare` of the reference's render;
#  5. a broken mesh opened: the error in the panel, the last good scene kept; a good one opened and shown;
#  6. the colour-map presets: at most 16 control points, the opacity unchanged, the colour within 1/255 of
#     ParaView's preset as VTK evaluates it.
# Usage: viewer_test.sh STRATA STRATA_VIEW SOURCE_DIR WORK_DIR
set -euo pipefail
if [ -z "${STRATA_VIEWER_TEST_X:-}" ]; then
  # One X server for every run below.
  exec env STRATA_VIEWER_TEST_X=1 xvfb-run -a -s "-screen 0 1024x768x24" "$0" "$@"
fi
strata=$1 view=$2 src=$3 work=$4
py=/usr/bin/python3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
scene=$src/configs/default.toml
small=(--set image.width=160 --set image.height=128)
run_view() { timeout 180 "$view" "$@" --validation > view.log 2>&1 || { cat view.log; echo "strata-view failed: $*"; exit 1; }; }
# Largest absolute difference of two EXR images, from `strata compare`.
max_abs() { "$strata" compare "$1" "$2" | "$py" -c "import json, sys; print(json.load(sys.stdin)['max_abs'])"; }
at_most() { "$py" -c "import sys; sys.exit(0 if float('$1') <= float('$2') else 1)" || { echo "$3: $1 > $2"; exit 1; }; }
# A method set of a timings file as --set arguments, one a line.
sets_of() {
  "$py" - "$1" "$2" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1]))['methods'][sys.argv[2]]
for kind in ('projector', 'sorter', 'compositor'):
    v = m[kind]
    if isinstance(v, str):
        print('--set'); print('render.%s=%s' % (kind, v))
    else:
        for k, x in v.items():
            print('--set'); print('render.%s.%s=%s' % (kind, k, json.dumps(x) if not isinstance(x, str) else x))
EOF
}

# 1. Fast by default.
run_view "$scene" "${small[@]}" --size 900x600 --orbit 4 --interrupt-refinement --timings t1.json --screenshot shot1.png \
  --save-view view1.toml
mapfile -t a1 < <(sets_of t1.json A)
"$strata" render "$scene" "${small[@]}" "${a1[@]}" -o own1 > /dev/null
at_most "$(max_abs own1.exr shot1.exr)" 1e-6 "the refined image of the scene's view against strata render"
"$strata" render view1.toml -o view1r > /dev/null
at_most "$(max_abs view1r.exr view1.exr)" 1e-6 "the saved view against strata render of it"
"$py" - t1.json <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
flags = open('/proc/cpuinfo').read().split('flags')[1].split('\n')[0].split()
want = 'halfspace8' if {'avx512f', 'avx512vl', 'avx512dq'} <= set(flags) else 'avx2' if 'avx2' in flags else \
       'sse' if 'sse4_1' in flags else 'scalar'
a = j['methods']['A']
assert a['projector'] == want, ('projector', a['projector'], want)
assert a['compositor'] == {'name': 'cpu', 'method': 'exact', 'fused': True}, a['compositor']
frames = j['frames']
moving = [f for f in frames if f['moving']]
assert len(moving) == 5, ('4 orbit steps and the interrupting one', len(moving))
assert all(f['total'] > 0 and 0 < f['scale'] <= 1 for f in frames), frames
assert not frames[-1]['moving'] and frames[-1]['scale'] == 1.0, frames[-1]
assert j['refined_after_s'] > 0 and j['cancelled_refinements'] >= 1, (j['refined_after_s'], j['cancelled_refinements'])
EOF

# 2. A Vulkan method set, named by --set.
vk=(--set render.sorter=radix --set render.compositor=exact)
run_view "$scene" "${vk[@]}" "${small[@]}" --size 400x200 --frames 2 --screenshot shot2.png --timings t2.json
"$strata" render "$scene" "${vk[@]}" "${small[@]}" -o own2 > /dev/null
at_most "$(max_abs own2.exr shot2.exr)" 1e-4 "the Vulkan methods' refined image against strata render"

# 3. Split view; 4. difference map and B against the exact reference.
bkeys=(compositor.method=sampled compositor.table_size=4)
b=(); for k in "${bkeys[@]}"; do b+=(--set "render.$k"); done
run_view "$scene" --size 560x240 --frames 1 --compare "${bkeys[@]}" --view split --divider 0.4 \
  --timings t3.json --window-screenshot w3.png --save-view a3.toml
run_view "$scene" --size 560x240 --frames 1 --compare "${bkeys[@]}" --view difference \
  --timings t4.json --window-screenshot w4.png --save-view a4.toml
run_view "$scene" --size 560x240 --frames 1 --compare "${bkeys[@]}" --view b-reference \
  --timings t5.json --save-view a5.toml
for n in 3 4; do
  "$strata" render a$n.toml -o A$n > /dev/null
  "$strata" render a$n.toml "${b[@]}" -o B$n > /dev/null
  "$strata" compare A$n.exr B$n.exr > cmp$n.json
done
"$strata" render a5.toml "${b[@]}" -o B5 > /dev/null
"$strata" render a5.toml "${b[@]}" --set render.compositor=reference --set render.sorter=cpu -o R5 > /dev/null
"$strata" compare R5.exr B5.exr > cmp5.json
"$py" - <<'EOF'
import json, struct, zlib
import numpy as np
from PIL import Image
from matplotlib import cm

def read_exr(path):
    """(h, w, 4) RGBA of a scanline OpenEXR file of float channels, uncompressed or ZIP(S), as strata writes."""
    data = open(path, 'rb').read()
    assert struct.unpack_from('<I', data, 0)[0] == 20000630, path + ': not OpenEXR'
    pos, attrs = 8, {}
    while data[pos] != 0:
        end = data.index(b'\0', pos); name = data[pos:end].decode(); pos = data.index(b'\0', end + 1) + 1
        size = struct.unpack_from('<i', data, pos)[0]; attrs[name] = data[pos + 4:pos + 4 + size]; pos += 4 + size
    pos += 1
    x0, y0, x1, y1 = struct.unpack('<4i', attrs['dataWindow'])
    w, h, comp = x1 - x0 + 1, y1 - y0 + 1, attrs['compression'][0]
    names, c = [], attrs['channels']
    while c[0] != 0:
        end = c.index(b'\0'); assert struct.unpack_from('<i', c, end + 1)[0] == 2, 'float channels only'
        names.append(c[:end].decode()); c = c[end + 17:]
    lines = {0: 1, 2: 1, 3: 16}[comp]
    out = np.zeros((h, w, len(names)), np.float32)
    for off in struct.unpack_from('<%dQ' % ((h + lines - 1) // lines), data, pos):
        y, size = struct.unpack_from('<ii', data, off)
        n = min(lines, y1 - y + 1)
        raw = data[off + 8:off + 8 + size]
        if comp != 0 and size < n * w * 4 * len(names):
            t = np.frombuffer(zlib.decompress(raw), np.uint8).astype(np.int64)
            t = ((np.cumsum(t - 128) + 128) & 0xff).astype(np.uint8)  # undo the byte predictor
            b = np.empty_like(t); half = (len(t) + 1) // 2
            b[0::2], b[1::2] = t[:half], t[half:]  # undo the split into even and odd bytes
        else:
            b = np.frombuffer(raw, np.uint8)
        out[y - y0:y - y0 + n] = np.frombuffer(b.tobytes(), np.float32).reshape(n, len(names), w).transpose(0, 2, 1)
    return out[:, :, [names.index(k) for k in 'RGBA']]


def same_figures(t, c, what):
    for k in ('rmse', 'max_abs', 'psnr', 'share_off_8bit'):
        assert abs(t[k] - c[k]) <= 1e-9 * max(1.0, abs(c[k])), (what, k, t[k], c[k])

def crop(n):
    t = json.load(open('t%d.json' % n))
    x, y, w, h = t['image_area']
    win = np.asarray(Image.open('w%d.png' % n).convert('RGB')).astype(int)[y:y + h, x:x + w]
    return t, win

# Split: A left of the divider, B right of it, bit for bit; the figures strata compare's.
t, win = crop(3)
a = np.asarray(Image.open('A3.png').convert('RGB')).astype(int)
b = np.asarray(Image.open('B3.png').convert('RGB')).astype(int)
assert win.shape == a.shape == b.shape, (win.shape, a.shape)
cmp = json.load(open('cmp3.json'))
assert cmp['max_abs'] > 1 / 255, 'the two methods should differ visibly'
same_figures(t['comparison'], cmp, 'split')
d = t['divider_image_px']
assert abs(d - 0.4 * a.shape[1]) <= 1, d
cols = np.arange(a.shape[1])
left, right = cols < d - 24, cols > d + 24   # the divider, its handle and its labels lie between
assert (win[:, left] == a[:, left]).all(), 'left of the divider is not A'
assert (win[:, right] == b[:, right]).all(), 'right of the divider is not B'
assert (a[:, right] != b[:, right]).any(), 'A and B should differ on the right'

# Difference map: Inferno of |A - B| (largest over R, G, B, A) over its maximum.
t, win = crop(4)
same_figures(t['comparison'], json.load(open('cmp4.json')), 'difference')
diff = np.abs(read_exr('A4.exr') - read_exr('B4.exr')).max(axis=2)
top = float(diff.max())
assert abs(t['comparison']['difference_top'] - top) <= 1e-7 * top, (t['comparison']['difference_top'], top)
lut = (np.asarray(cm.get_cmap('inferno')(np.linspace(0, 1, 1024)))[:, :3] * 255).round()
near = ((win[:, :, None, :] - lut[None, None, :, :]) ** 2).sum(axis=3).argmin(axis=2) / 1023.0
err = np.abs(near - diff / top)
assert err.max() <= 0.02, ('difference colours', err.max())
assert (diff > 0.5 * top).any() and (diff < 0.01 * top).any(), 'the map should show both small and large differences'

# B against the exact reference.
same_figures(json.load(open('t5.json'))['comparison'], json.load(open('cmp5.json')), 'b-reference')
EOF

# 5. Opening data: a broken mesh keeps the last good scene; a good one is shown.
head -c 3000 "$src/tests/data/elbow.vtk" > broken.vtk
run_view "$scene" "${small[@]}" --size 400x200 --frames 1 --open broken.vtk --timings t6.json --screenshot shot6.png
at_most "$(max_abs own1.exr shot6.exr)" 1e-6 "the last good scene after a broken mesh"
"$py" -c "
import json; e = json.load(open('t6.json'))['panel_error']
assert 'broken.vtk' in e, e
print('panel said:', e)"
run_view "$scene" --size 400x240 --frames 1 --open "$src/tests/data/elbow.vtk" --timings t7.json --save-view view7.toml
"$py" -c "import json; e = json.load(open('t7.json'))['panel_error']; assert e == '', e"
grep -q 'elbow.vtk' view7.toml || { echo "the opened mesh is not the view's"; exit 1; }
"$strata" render view7.toml -o view7r > /dev/null
at_most "$(max_abs view7r.exr view7.exr)" 1e-6 "the opened mesh's view against strata render of it"

# 6. Colour-map presets.
for preset in "Cool to Warm" Viridis Inferno Black-Body Grayscale; do
  run_view "$scene" --set image.width=64 --set image.height=64 --size 300x120 --frames 1 --colour-map "$preset" --save-view "cm-$preset.toml"
done
"$py" - "$src/configs/default.toml" <<'EOF'
import sys, tomllib
import numpy as np
import vtk
from matplotlib import cm

def preset(name):
    f = vtk.vtkColorTransferFunction()
    if name in ('Viridis', 'Inferno'):  # 256 entries, between which ParaView's lookup tables interpolate
        c = cm.get_cmap(name.lower()).colors
        pts, space = [(i / 255, *c[i]) for i in range(256)], 'rgb'
    else:
        pts, space = {'Cool to Warm': ([(0, 0.23137254902, 0.298039215686, 0.752941176471), (0.5, 0.865, 0.865, 0.865),
                                        (1, 0.705882352941, 0.0156862745098, 0.149019607843)], 'diverging'),
                      'Black-Body': ([(0, 0, 0, 0), (0.4, 0.901960784314, 0, 0), (0.8, 0.901960784314, 0.901960784314, 0), (1, 1, 1, 1)], 'rgb'),
                      'Grayscale': ([(0, 0, 0, 0), (1, 1, 1, 1)], 'rgb')}[name]
    f.SetColorSpaceToDiverging() if space == 'diverging' else f.SetColorSpaceToRGB()
    for x, r, g, b in pts:
        f.AddRGBPoint(x, r, g, b)
    return f

old = np.array(tomllib.load(open(sys.argv[1], 'rb'))['transfer_function']['points'])
xs = np.linspace(0, 1, 4097)
for name in ('Cool to Warm', 'Viridis', 'Inferno', 'Black-Body', 'Grayscale'):
    p = np.array(tomllib.load(open('cm-%s.toml' % name, 'rb'))['transfer_function']['points'])
    assert 2 <= len(p) <= 16, (name, len(p))
    assert set(old[:, 0]) <= set(p[:, 0]), (name, 'every s of the old points kept')
    assert np.allclose(p[:, 4], np.interp(p[:, 0], old[:, 0], old[:, 4]), rtol=0, atol=1e-12), (name, 'opacity changed')
    f = preset(name)
    ref = np.array([f.GetColor(x) for x in xs])
    got = np.stack([np.interp(xs, p[:, 0], p[:, c]) for c in (1, 2, 3)], axis=1)
    err = np.abs(got - ref).max() * 255
    assert err <= 1.0, (name, err)
    print('%s: %d points, within %.2f/255' % (name, len(p), err))
EOF
echo "ok: viewer (fast default, orbit, cancel, saved view, Vulkan, split, difference, reference, open, colour maps)"
