#!/usr/bin/env python3
"""bench/cluster_model.py against closed forms worked out by hand: the Amdahl split of a step's two times,
and the predicted period of two layouts from a calibration whose every term is a round number.
Usage: cluster_model_test.py BENCH_DIR"""
import math
import sys

sys.path.insert(0, sys.argv[1])
import cluster_model as cm  # noqa: E402


def close(a, b):
    assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12), (a, b)


# t(T) = serial + parallel / T through (1, t1) and (n, tn).
close(cm.amdahl(2.0, 1.25, 2)[0], 0.5)
close(cm.amdahl(2.0, 1.25, 2)[1], 1.5)
close(cm.amdahl(3.0, 1.5, 4)[1], 2.0)  # 3 = s + p, 1.5 = s + p / 4
assert cm.amdahl(2.0, 0.9, 2) == (0.0, 2.0), "faster than linear: all parallel"
assert cm.amdahl(1.0, 1.2, 2) == (1.0, 0.0), "slower on more threads: all serial"
assert cm.amdahl(1.0, 1.0, 1) == (0.0, 1.0)


def record(threads, project, sort, composite, image):
    frames = [{"frame": f, "project": project, "sort": sort, "composite": composite, "assemble": 0.0, "write": image}
              for f in range(3)]
    return {"ranks": [{"frames": frames}], "provenance": {"hardware_threads": 2, "load_average": 0.0, "git_commit": "0" * 12},
            "stats": {"tets": 1_000_000, "segments": 10_000_000}, "scene": {"image": {"width": 100, "height": 100}},
            "period": project + sort + composite + image, "modules": {"projector": {"params": {"threads": threads}}}}


# Projection 4 s on one thread, 2.5 s on two: 1 s serial, 3 core-seconds parallel. Sorting and compositing 2 s
# and 1 s: all parallel. The image 0.5 s. Copies at 16 GB/s: the frame's 160 MB of segments 0.01 s.
cal = cm.Calibration(record(2, 2.5, 0.4, 0.6, 0.5), 1.6e10, 0.0, record(1, 4.0, 0.8, 1.2, 0.5), 0.0)
close(cal.s_proj * cal.cells, 1.0)
close(cal.p_proj * cal.cells, 3.0)
close(cal.s_sc * cal.segments, 0.0)
close(cal.p_sc * cal.segments, 2.0)
close(cal.image, 0.5)

# Two ranks pinned to a core each, one thread each: the projection rank's 1 + 3 s set the period; the
# compositor's core does 2 s + the gather's 0.01 s + the receive copy (160 MB + 80 kB of offsets) + 0.5 s.
period, bound = cm.predict(cal, 1, 1, 1, [0, 0], 2, None, 1, 0.0)
close(period, 4.0)
assert bound == "rank 0 (projection)", bound

# Three ranks of one thread on 2 cores: every core-second of the node over its 2 cores. Projection 2 × (0.5 +
# 1.5) s; the compositor 2 + 0.01 (gather) + 2 × 0.005005 (two shares received) + 0.5 (image).
period, bound = cm.predict(cal, 2, 1, 1, [0, 0, 0], 2, None, None, 0.0)
close(period, (4.0 + 2.0 + 0.01 + 2 * (5e6 * 16 + 1e4 * 8) / 1.6e10 + 0.5) / 2)
assert bound == "node 0's cores", bound

# A projection rank of 2 threads on a node of its own: its serial second is not shared, 1 + 3 / 2 s (an
# all-parallel split would give 2 s), the compositor on another node 2 / 2 + 0.01 / 2 + 0.5 s.
period, bound = cm.predict(cal, 1, 1, 2, [0, 1], 2, (1e12, 0.0), None, 0.0)
close(period, 2.5)
assert bound == "rank 0 (projection)", bound

# A receive between ranks of one node at its own rate (vader's CMA, slower than memcpy): the three-rank
# layout's two shares at 4 GB/s, the gather still at 16.
cma = cm.Calibration(record(2, 2.5, 0.4, 0.6, 0.5), 1.6e10, 0.0, record(1, 4.0, 0.8, 1.2, 0.5), 0.0, 4e9)
period, bound = cm.predict(cma, 2, 1, 1, [0, 0, 0], 2, None, None, 0.0)
close(period, (4.0 + 2.0 + 0.01 + 2 * (5e6 * 16 + 1e4 * 8) / 4e9 + 0.5) / 2)
assert bound == "node 0's cores", bound
# Four projection ranks on nodes of their own (1 s each), two compositors sharing a fifth node: compositor 0's
# main thread sets the period, its half of the lists 1 s + its gather 0.005 s + the image 0.5 s + the other
# compositor's tile (100 × 100 / 2 pixels of 16 B) received at 4 GB/s.
period, bound = cm.predict(cma, 4, 2, 1, [0, 1, 2, 3, 4, 4], 2, (1e12, 0.0), None, 0.0)
close(period, 1.0 + 0.005 + 0.5 + 5e3 * 16 / 4e9)
assert bound == "rank 4 (compositing)", bound

# Without the one-thread run every step is taken as parallel: 2 threads × 2.5 s of projection.
flat = cm.Calibration(record(2, 2.5, 0.4, 0.6, 0.5), 1.6e10)
close(flat.s_proj, 0.0)
close(flat.p_proj * flat.cells, 5.0)
# Repetitions pooled: the median period, and every timed frame of all of them behind the steps' medians
# (projection 1, 2 and 6 s in three repetitions of 3 frames: a median of 2 s, where a mean would say 3).
reps = [("r1", record(1, 1.0, 0.1, 0.1, 0.1)), ("r2", record(1, 2.0, 0.1, 0.1, 0.1)), ("r3", record(1, 6.0, 0.1, 0.1, 0.1))]
both = cm.pooled(reps)
close(both["period"], 2.3)
assert len(both["ranks"][0]["frames"]) == 9
close(cm.steps(both["ranks"][0])["project"], 2.0)
close(reps[0][1]["period"], 1.3)
assert len(reps[0][1]["ranks"][0]["frames"]) == 3, "the repetitions themselves unchanged"

print("ok: cluster_model's Amdahl split and five layouts' periods match the closed forms")
