#!/usr/bin/python3
"""The peer on the same chart: each benchmark scene rendered with VTK 9.1's unstructured-grid volume
mappers (ProjectedTetrahedra, RayCast, ZSweep), same orthographic view and transfer function, their
re-renders timed and their images measured against strata's truth. Usage (under an X display, e.g.
xvfb-run): vtk_peer.py RESULTS_DIR [REPEATS] [--scene NAME]... [--mapper NAME]... Writes
RESULTS_DIR/vtk.json and RESULTS_DIR/vtk/*.png; with --scene, only those scenes are rendered (with --mapper,
only those mappers) and their runs replace theirs in vtk.json.

A scene the matrix turns a degree a frame (`orbit`, in its scene.json) is re-rendered the same way: each
timed re-render turns the camera about its up axis by `orbit` degrees, the last one on the scene's own view
(the image scored), so VTK, like strata, does each frame's view-dependent work (its cell sort) and no more;
a scene without it is re-rendered from the same view after mapper.Modified(), as before.

VTK's mappers take opacity as attenuation per unit distance, tau = opacity / unit: the opacity points are
tau / max(tau) with unit distance 1 / max(tau). Colour and opacity share their points, since VTK 9.1
builds its tables from the colour points alone."""
import argparse
import json
import os
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support

MAPPERS = {
    "ProjectedTetrahedra": vtk.vtkProjectedTetrahedraMapper,
    "RayCast": vtk.vtkUnstructuredGridVolumeRayCastMapper,
    "ZSweep": vtk.vtkUnstructuredGridVolumeZSweepMapper,
}


def read_png(path):
    r = vtk.vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = numpy_support.vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)
    return np.flipud(a[:, :, :3]).astype(np.float64) / 255.0


def render(mesh_path, rec, mapper_name, repeats):
    reader = vtk.vtkUnstructuredGridReader()
    reader.SetFileName(mesh_path)
    reader.Update()
    grid = reader.GetOutput()
    grid.GetPointData().SetActiveScalars(grid.GetPointData().GetArrayName(0))
    lo, hi = rec["transfer_function"]["range"]
    pts = rec["transfer_function"]["points"]
    tau_max = max(max(p[4] for p in pts), 1e-12)
    colour = vtk.vtkColorTransferFunction()
    opacity = vtk.vtkPiecewiseFunction()
    for s, r, g, b, tau in pts:
        raw = lo + s * (hi - lo)
        colour.AddRGBPoint(raw, r, g, b)
        opacity.AddPoint(raw, tau / tau_max)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0 / tau_max)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    mapper = MAPPERS[mapper_name]()
    mapper.SetInputData(grid)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(*rec["image"]["background"])
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    w, h = rec["image"]["width"], rec["image"]["height"]
    win.SetSize(w, h)
    cam = ren.GetActiveCamera()
    c = rec["camera"]
    target = np.array(c["target"])
    d = np.array(c["direction"])
    up = np.array(c["up"])
    far = 10.0 * max(c["height"], c["width"])
    cam.ParallelProjectionOn()
    cam.SetFocalPoint(*target)
    cam.SetViewUp(*up)
    cam.SetParallelScale(c["height"] / 2.0)
    cam.SetClippingRange(far * 0.01, far * 3.0)
    orbit = rec.get("orbit", 0.0)

    def look(degrees):  # strata's orbit (core/camera.cpp): d turned about up by Rodrigues' formula
        a = np.radians(degrees)
        v = d * np.cos(a) + np.cross(up, d) * np.sin(a) + up * np.dot(up, d) * (1.0 - np.cos(a))
        cam.SetPosition(*(target - far * v / np.linalg.norm(v)))

    look(-repeats * orbit)
    win.Render()  # first render: builds the mapper's structures, not timed
    times = []
    for k in range(repeats):
        if orbit:
            look((k - repeats + 1) * orbit)
        else:
            mapper.Modified()
        t = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t)
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    img = grab.GetOutput()
    a = numpy_support.vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, 3)
    return np.flipud(a).astype(np.float64) / 255.0, times, img


def accuracy(truth, test):
    d = np.abs(truth - test)
    rmse = float(np.sqrt(np.mean(d * d)))
    return {"rmse": rmse, "max_abs": float(d.max()), "psnr": None if rmse == 0 else float(-20 * np.log10(rmse)),
            "share_off_8bit": float(np.mean(np.any(d > 1.5 / 255, axis=2)))}


def main(results_dir, repeats=3, only=(), mappers=tuple(MAPPERS)):
    out = {"vtk_version": vtk.vtkVersion.GetVTKVersion(), "runs": []}
    out_path = os.path.join(results_dir, "vtk.json")
    if only and os.path.exists(out_path):
        out["runs"] = [r for r in json.load(open(out_path))["runs"] if r["scene"] not in only or r["mapper"] not in mappers]
    out["load_average"] = os.getloadavg()[0]
    os.makedirs(os.path.join(results_dir, "vtk"), exist_ok=True)
    scenes_dir = os.path.join(results_dir, "scenes")
    for scene in sorted(os.listdir(scenes_dir)):
        if only and scene not in only:
            continue
        sdir = os.path.join(scenes_dir, scene)
        rec = json.load(open(os.path.join(sdir, "scene.json")))
        truth = read_png(os.path.join(sdir, "truth.png"))
        for name in mappers:
            print(f"vtk: {scene} with {name}...", file=sys.stderr)
            try:
                image, times, vimg = render(os.path.join(sdir, "mesh.vtk"), rec, name, repeats)
            except Exception as e:  # a mapper VTK cannot run here is reported, not fatal
                out["runs"].append({"scene": scene, "mapper": name, "status": "failed", "error": str(e)})
                continue
            png = os.path.join("vtk", f"{scene}_{name}.png")
            writer = vtk.vtkPNGWriter()
            writer.SetFileName(os.path.join(results_dir, png))
            writer.SetInputData(vimg)
            writer.Write()
            out["runs"].append({"scene": scene, "mapper": name, "status": "ok",
                                "seconds": sorted(times)[len(times) // 2], "times": times,
                                "orbit": rec.get("orbit", 0.0), "load_average": os.getloadavg()[0],
                                "accuracy": accuracy(truth, image), "image": png})
    json.dump(out, open(out_path, "w"), indent=1)


if __name__ == "__main__":
    args = argparse.ArgumentParser()
    args.add_argument("results_dir")
    args.add_argument("repeats", nargs="?", type=int, default=3)
    args.add_argument("--scene", action="append", default=[])
    args.add_argument("--mapper", action="append", default=[], choices=list(MAPPERS))
    a = args.parse_args()
    main(a.results_dir, a.repeats, tuple(a.scene), tuple(a.mapper) or tuple(MAPPERS))
