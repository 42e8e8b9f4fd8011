"""Render snapshots of a CFD-DEM case with ParaView (pvpython): the fluid
velocity magnitude on the slab's mid-plane, the particles on top of it as
discs of their true diameter coloured by their speed, like the paper's Fig. 4.
Run it through tools/renderSnapshots (which supplies an X server when there
is none); see that script for the options.
"""
import argparse
import math
import os
import sys

from paraview import servermanager as sm
from paraview.simple import (ColorBy, CreateView, FeatureEdges, GetColorTransferFunction, GetScalarBar,
                             OpenFOAMReader, SaveScreenshot, Show, Slice, Text, Transform)
from vtkmodules.util.numpy_support import vtk_to_numpy


def fail(msg):
    sys.exit(f"renderSnapshots: {msg}")


def parse_args():
    ap = argparse.ArgumentParser(prog="renderSnapshots")
    ap.add_argument("case", nargs="?", default=".")
    ap.add_argument("-t", "--times", nargs="+", help="times to render (written time folders); default: latest")
    ap.add_argument("--all", action="store_true", help="render every written time")
    ap.add_argument("-o", "--output", help="folder for the PNGs (default <case>/plots)")
    ap.add_argument("--cloud", default="demCloud", help="cloud name (output { cloudName } of demProperties)")
    ap.add_argument("--xrange", nargs=2, type=float, metavar=("X0", "X1"), help="show only this x range [m]")
    ap.add_argument("--width", type=int, default=1800, help="image width [px]")
    ap.add_argument("--fluid-max", type=float, help="top of the fluid |U| colour scale [m/s]")
    ap.add_argument("--particle-max", type=float, help="top of the particle |u_p| colour scale [m/s]")
    return ap.parse_args()


def find_foam_file(case):
    for f in sorted(os.listdir(case)):
        if f.endswith((".foam", ".OpenFOAM")):
            return os.path.join(case, f)
    path = os.path.join(case, os.path.basename(os.path.abspath(case)) + ".foam")
    open(path, "a").close()  # what paraFoam does: an empty file naming the case
    return path


def blocks_of(source):
    data = sm.Fetch(source)
    out = {}
    it = data.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        out[it.GetCurrentMetaData().Get(data.NAME())] = it.GetCurrentDataObject()
        it.GoToNextItem()
    return out


def max_magnitude(block, where, name):
    if block is None:
        return 0.0
    arrays = block.GetCellData() if where == "CELLS" else block.GetPointData()
    a = arrays.GetArray(name)
    if a is None or a.GetNumberOfTuples() == 0:
        return 0.0
    v = vtk_to_numpy(a)
    return float(math.sqrt((v * v).sum(axis=1).max()))


def nice_ceiling(x):
    """x rounded up to 1, 2, 2.5 or 5 times a power of ten (for colour bars)."""
    if x <= 0:
        return 1.0
    e = 10 ** math.floor(math.log10(x))
    return next(m * e for m in (1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10) if m * e >= x * (1 - 1e-9))


def ticks(top):
    """Evenly spaced labels 0..top (3 to 6 intervals, a round step when one
    fits) and a printf format showing them without needless digits."""
    e = 10 ** math.floor(math.log10(top)) if top > 0 else 1.0
    step = top / 5
    for m in (0.1, 0.2, 0.25, 0.5, 1, 2, 2.5, 5):
        k = top / (m * e)
        if 3 <= round(k) <= 6 and abs(k - round(k)) < 1e-6:
            step = m * e
            break
    n = int(round(top / step))
    digits = 0
    while digits < 6 and abs(step * 10 ** digits - round(step * 10 ** digits)) > 1e-9:
        digits += 1
    return [i * step for i in range(n + 1)], f"%-.{digits}f"


def main():
    a = parse_args()
    case = os.path.abspath(a.case)
    if not os.path.isdir(os.path.join(case, "constant", "polyMesh")):
        fail(f"{case}: no constant/polyMesh (not a meshed OpenFOAM case)")
    reader = OpenFOAMReader(FileName=find_foam_file(case))
    region = f"lagrangian/{a.cloud}"
    regions = list(reader.GetProperty("MeshRegions").Available)
    has_cloud = region in regions
    if not has_cloud:
        clouds = [r for r in regions if r.startswith("lagrangian/")]
        print(f"renderSnapshots: no cloud '{a.cloud}' in {case} (clouds: {clouds or 'none'}; "
              "rust-dem writes it with output { cloud on; }); rendering the fluid only", file=sys.stderr)
    reader.MeshRegions = ["internalMesh"]
    reader.CellArrays = ["U"]
    # A second reader for the particles only (the cloud as its own dataset).
    cloud = None
    if has_cloud:
        cloud = OpenFOAMReader(FileName=reader.FileName)
        cloud.MeshRegions = [region]
        cloud.CellArrays = []
        cloud.LagrangianArrays = ["U", "d"]

    times = list(reader.TimestepValues)
    if not times:
        fail(f"{case}: no time folders with fields")
    if a.all:
        chosen = times
    elif a.times:
        chosen = []
        for s in a.times:
            t = float(s)
            near = min(times, key=lambda x: abs(x - t))
            if abs(near - t) > 1e-9 * max(1.0, abs(t)):
                fail(f"no written time {s} in {case} (written: {' '.join(f'{x:g}' for x in times)})")
            chosen.append(near)
    else:
        chosen = [times[-1]]

    # Geometry: the slab spans z in [z0, z1]; the fluid is shown on its
    # mid-plane, the particles are moved in front of it (camera on +z).
    reader.UpdatePipeline(chosen[0])
    mesh = blocks_of(reader)["internalMesh"]
    x0, x1, y0, y1, z0, z1 = mesh.GetBounds()
    if a.xrange:
        x0, x1 = a.xrange
    thickness = z1 - z0

    # One colour range for all snapshots, so that they can be compared.
    fluid_max, part_max = a.fluid_max, a.particle_max
    if fluid_max is None or part_max is None:
        fm = pm = 0.0
        for t in chosen:
            reader.UpdatePipeline(t)
            fm = max(fm, max_magnitude(blocks_of(reader).get("internalMesh"), "CELLS", "U"))
            if cloud is not None:
                cloud.UpdatePipeline(t)
                pm = max(pm, max_magnitude(blocks_of(cloud).get(a.cloud), "POINTS", "U"))
        # Both scales default to the same range (both are speeds): a particle
        # coloured like its background by the two maps moves with the fluid.
        top = nice_ceiling(max(fm, pm))
        fluid_max = fluid_max or top
        part_max = part_max or top

    mid = Slice(Input=reader)
    mid.SliceType = "Plane"
    mid.SliceType.Origin = [0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)]
    mid.SliceType.Normal = [0, 0, 1]
    edges = FeatureEdges(Input=mid)  # pipe walls and the orifice plate

    # Layout in pixels: a title band, the slab, a band with the colour bars.
    width = a.width
    metres_per_px = (x1 - x0) / (0.97 * width)
    plot_h = (y1 - y0) / metres_per_px
    top_band, bottom_band = 56, 130
    height = int(round(top_band + plot_h + bottom_band))
    height += height % 2

    view = CreateView("RenderView")
    view.ViewSize = [width, height]
    view.OrientationAxesVisibility = 0
    view.Background = [1, 1, 1]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.CameraParallelProjection = 1

    mid.UpdatePipeline(chosen[0])
    fluid = Show(mid, view)
    ColorBy(fluid, ("CELLS", "U", "Magnitude"))
    flut = GetColorTransferFunction("U")
    flut.ApplyPreset("Cool to Warm", True)
    flut.AutomaticRescaleRangeMode = "Never"
    flut.RescaleTransferFunction(0.0, fluid_max)

    outline = Show(edges, view)
    ColorBy(outline, None)
    outline.AmbientColor = outline.DiffuseColor = [0, 0, 0]
    outline.LineWidth = 2.0

    if has_cloud:
        # The particles, moved in front of the mid-plane.
        front = Transform(Input=cloud)
        front.Transform.Translate = [0, 0, 2 * thickness]
        front.UpdatePipeline(chosen[0])
        parts = Show(front, view)
        parts.SetRepresentationType("Point Gaussian")
        parts.ShaderPreset = "Sphere"
        parts.ScaleByArray = 1
        parts.SetScaleArray = ["POINTS", "d"]
        parts.UseScaleFunction = 0
        parts.GaussianRadius = 0.5  # radius = 0.5 d
        # A colour map of their own, although the array is also called U.
        parts.UseSeparateColorMap = 1
        ColorBy(parts, ("POINTS", "U", "Magnitude"))
        plut = GetColorTransferFunction("U", parts, separate=True)
        plut.ApplyPreset("Black-Body Radiation", True)
        plut.AutomaticRescaleRangeMode = "Never"
        plut.RescaleTransferFunction(0.0, part_max)
        parts.LookupTable = plut

    def bar(lut, rep, title, x, top):
        b = GetScalarBar(lut, view)
        b.Title = title
        b.ComponentTitle = ""
        b.Orientation = "Horizontal"
        b.WindowLocation = "Any Location"
        b.Position = [x, 0.03]
        b.ScalarBarLength = 0.36
        b.TitleColor = b.LabelColor = [0, 0, 0]
        b.TitleFontSize = b.LabelFontSize = 16
        labels, fmt = ticks(top)
        b.UseCustomLabels = 1
        b.CustomLabels = labels
        b.LabelFormat = fmt
        b.AddRangeLabels = 0
        b.DrawTickLabels = 1
        b.Visibility = 1
        rep.SetScalarBarVisibility(view, True)
        return b

    flut.RescaleTransferFunction(0.0, fluid_max)
    bar(flut, fluid, "fluid velocity magnitude [m/s]", 0.08, fluid_max)
    if has_cloud:
        bar(plut, parts, "particle speed [m/s]", 0.56, part_max)

    label = Text(Text="")
    label_rep = Show(label, view)
    label_rep.WindowLocation = "Upper Center"
    label_rep.FontSize = 20
    label_rep.Color = [0, 0, 0]

    # Camera: looking at the slab along -z, parallel projection, the slab's
    # centre placed in the middle of the band between title and colour bars.
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    below_centre_px = (top_band + 0.5 * plot_h) - 0.5 * height
    focal = [cx, cy + below_centre_px * metres_per_px, z1]
    view.CameraFocalPoint = focal
    view.CameraPosition = [focal[0], focal[1], z1 + 1.0]
    view.CameraViewUp = [0, 1, 0]
    view.CameraParallelScale = 0.5 * height * metres_per_px

    out_dir = a.output or os.path.join(case, "plots")
    os.makedirs(out_dir, exist_ok=True)
    for t in chosen:
        view.ViewTime = t
        n = 0
        if cloud is not None:
            cloud.UpdatePipeline(t)
            block = blocks_of(cloud).get(a.cloud)
            n = block.GetNumberOfPoints() if block is not None else 0
        label.Text = f"t = {t:g} s" + (f"    {n} particles in the domain" if has_cloud else "")
        path = os.path.join(out_dir, f"snapshot_{t:g}.png")
        SaveScreenshot(path, view, ImageResolution=[width, height], TransparentBackground=0)
        print(f"renderSnapshots: wrote {path} (t = {t:g} s, {n} particles, fluid |U| 0..{fluid_max:g} m/s, "
              f"particles |u_p| 0..{part_max:g} m/s)")


if __name__ == "__main__":
    main()
