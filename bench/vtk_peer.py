#!/usr/bin/python3
"""The peer on the same chart: each benchmark scene rendered with VTK 9.1's unstructured-grid volume
mappers (ProjectedTetrahedra, RayCast, ZSweep), same orthographic view and transfer function, their
re-renders timed and their images measured against strata's truth. Usage (under an X display, e.g.
xvfb-run): vtk_peer.py RESULTS_DIR [REPEATS]. Writes RESULTS_DIR/vtk.json and RESULTS_DIR/vtk/*.png.

VTK's mappers take opacity as attenuation per unit distance, tau = opacity / unit: the opacity points are
tau / max(tau) with unit distance 1 / max(tau). Colour and opacity share their points, since VTK 9.1
builds its tables from the colour points alone."""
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
    far = 10.0 * max(c["height"], c["width"])
    cam.ParallelProjectionOn()
    cam.SetFocalPoint(*target)
    cam.SetPosition(*(target - far * d))
    cam.SetViewUp(*c["up"])
    cam.SetParallelScale(c["height"] / 2.0)
    cam.SetClippingRange(far * 0.01, far * 3.0)
    win.Render()  # first render: builds the mapper's structures, not timed
    times = []
    for _ in range(repeats):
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
    return np.flipud(a).astype(np.float64) / 255.0, sorted(times)[len(times) // 2], img


def accuracy(truth, test):
    d = np.abs(truth - test)
    rmse = float(np.sqrt(np.mean(d * d)))
    return {"rmse": rmse, "max_abs": float(d.max()), "psnr": None if rmse == 0 else float(-20 * np.log10(rmse)),
            "share_off_8bit": float(np.mean(np.any(d > 1.5 / 255, axis=2)))}


def main(results_dir, repeats=3):
    out = {"vtk_version": vtk.vtkVersion.GetVTKVersion(), "runs": []}
    os.makedirs(os.path.join(results_dir, "vtk"), exist_ok=True)
    scenes_dir = os.path.join(results_dir, "scenes")
    for scene in sorted(os.listdir(scenes_dir)):
        sdir = os.path.join(scenes_dir, scene)
        rec = json.load(open(os.path.join(sdir, "scene.json")))
        truth = read_png(os.path.join(sdir, "truth.png"))
        for name in MAPPERS:
            print(f"vtk: {scene} with {name}...", file=sys.stderr)
            try:
                image, seconds, vimg = render(os.path.join(sdir, "mesh.vtk"), rec, name, repeats)
            except Exception as e:  # a mapper VTK cannot run here is reported, not fatal
                out["runs"].append({"scene": scene, "mapper": name, "status": "failed", "error": str(e)})
                continue
            png = os.path.join("vtk", f"{scene}_{name}.png")
            writer = vtk.vtkPNGWriter()
            writer.SetFileName(os.path.join(results_dir, png))
            writer.SetInputData(vimg)
            writer.Write()
            out["runs"].append({"scene": scene, "mapper": name, "status": "ok", "seconds": seconds,
                                "accuracy": accuracy(truth, image), "image": png})
    json.dump(out, open(os.path.join(results_dir, "vtk.json"), "w"), indent=1)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3)
