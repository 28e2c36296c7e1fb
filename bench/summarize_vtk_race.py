#!/usr/bin/python3
"""bench/vtk_race.sh's rounds as Markdown: per round strata's frame time (the median of its timed frames)
and VTK ProjectedTetrahedra's re-render time (the median of its re-renders), both on the same moving view,
with the load average each side saw; the medians over rounds, their ratio against the issue's target
(strata at least 2.5 × faster at lower RMSE, both scored as 8-bit PNGs against the truth)."""
import json
import os
import statistics
import sys

ENTRY = "paraview | defaults"


def main(out, rounds):
    rows = []
    for k in range(1, rounds + 1):
        s = next(r for r in json.load(open(os.path.join(out, f"strata-{k}.json")))["runs"] if r["id"] == ENTRY)
        v = next(r for r in json.load(open(os.path.join(out, f"vtk-{k}.json")))["runs"]
                 if r["scene"] == "paraview" and r["mapper"] == "ProjectedTetrahedra")
        rows.append((k, s, v))
    s0, v0 = rows[-1][1], rows[-1][2]
    prov = s0["provenance"]
    print("# strata's defaults against VTK on the ParaView-style scene\n")
    print(f"- scene: configs/paraview.toml, {s0['stats']['tets']:,} tetrahedra, {s0['stats']['segments']:,} segments "
          f"at {s0['image_size'][0]}², 9 transfer-function points; every frame turns the camera {s0['orbit']:g}° "
          "(strata's timed frames and VTK's re-renders alike), the last on the scene's own view, which is scored")
    def described(kind, m):
        given = [f"{p} = {json.dumps(m['params'][p])}" for p in ("method", "fused") if kind == "compositor" and p in m["params"]]
        return f"{kind} {m['name']}" + (f" ({', '.join(given)})" if given else "")

    used = [described(k, m) for k, m in s0["modules"].items() if not m.get("bypassed")]
    print(f"- strata: the matrix entry `{ENTRY}` (no module named): {', '.join(used)}; "
          f"median of {s0['repetitions']} timed frames after 1 warm-up")
    print(f"- VTK {json.load(open(os.path.join(out, f'vtk-{rounds}.json')))['vtk_version']} vtkProjectedTetrahedraMapper under "
          f"Xvfb (Mesa llvmpipe): median of {len(v0['times'])} re-renders after one untimed render")
    print(f"- git: {prov['git_commit']}; cpu: {prov['cpu']} × {prov['hardware_threads']}; {rounds} rounds, strata then VTK in each\n")
    print("| round | strata s / frame | (project + composite) | load | VTK s / re-render | load | VTK / strata |")
    print("| ---: | ---: | --- | ---: | ---: | ---: | ---: |")
    ratios = []
    for k, s, v in rows:
        ratio = v["seconds"] / s["total_s"]
        ratios.append(ratio)
        print(f"| {k} | {s['total_s']:.3f} | {s['phases']['project']:.3f} + {s['phases']['composite']:.3f} | "
              f"{s['provenance']['load_average']:.2f} | {v['seconds']:.3f} | {v['load_average']:.2f} | {ratio:.2f} |")
    strata_s = statistics.median(s["total_s"] for _, s, _ in rows)
    vtk_s = statistics.median(v["seconds"] for _, _, v in rows)
    print(f"\nMedians over the rounds: strata {strata_s:.3f} s a frame, VTK {vtk_s:.3f} s; VTK / strata "
          f"{vtk_s / strata_s:.2f} (the median of the rounds' own ratios: {statistics.median(ratios):.2f}).\n")
    sa, va = s0["accuracy_8bit"], v0["accuracy"]
    print("| | RMSE (8-bit PNG against the truth's) | max abs | pixels off by more than 1.5/255 |")
    print("| --- | ---: | ---: | ---: |")
    print(f"| strata defaults | {sa['rmse']:.2e} | {sa['max_abs']:.4f} | {sa['share_off_8bit'] * 100:.2f} % |")
    print(f"| VTK ProjectedTetrahedra | {va['rmse']:.2e} | {va['max_abs']:.4f} | {va['share_off_8bit'] * 100:.2f} % |")
    met = vtk_s / strata_s >= 2.5 and sa["rmse"] < va["rmse"]
    print(f"\nTarget (≥ 2.5 × faster a frame than VTK's re-render, at lower RMSE): {'met' if met else 'missed'}.")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
