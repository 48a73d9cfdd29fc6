"""Checks a mesh as ParaView sees it: number of cells and total volume.

Run with ParaView's Python under a virtual X server:

    xvfb-run -a pvpython scripts/paraview-check.py INPUT [options]

INPUT is one of
  * a `.vtu` file (ours): cells, original cells (distinct `cellID` values) and volume;
  * a `.pvd` collection: every time step is checked;
  * an OpenFOAM case directory: read through an empty `case.foam` file (created if absent) with
    ParaView's OpenFOAM reader, internalMesh only, once with polyhedra decomposed (the reader's
    default) and once kept as VTK_POLYHEDRON; the latter count is the mesh's own cell count.

Expectations come from the command line or from a JSON file (`--expect FILE` with keys `cells`,
`vtk_cells`, `volume`, `area`, `rtol`); a command-line value wins. Data without 3D cells (patches)
is a surface: its area (sum of the polygons') is checked instead of volumes. Figures are printed, and one line
`PARAVIEW_RESULT {json}` for programs. Exit status 1 on any mismatch (or a cell of non-positive
volume), 2 on bad usage.
"""

import argparse
import json
import math
import os
import sys

from paraview import servermanager
from paraview.simple import (
    CellSize,
    ColorBy,
    ForceTime,
    GetActiveViewOrCreate,
    IntegrateVariables,
    OpenFOAMReader,
    PVDReader,
    ResetCamera,
    SaveScreenshot,
    Show,
    UpdatePipeline,
    XMLUnstructuredGridReader,
)
from vtkmodules.numpy_interface import dataset_adapter as dsa


def leaves(data):
    """The non-composite data sets inside `data` (itself if it is not a composite)."""
    if data is None:
        return []
    if data.IsA("vtkCompositeDataSet"):
        out = []
        it = data.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            out.append(it.GetCurrentDataObject())
            it.GoToNextItem()
        return out
    return [data]


def figures(source):
    """Cells, distinct cellID values, total and smallest cell volume of `source`'s output."""
    UpdatePipeline(proxy=source)
    data = servermanager.Fetch(source)
    n_cells = sum(d.GetNumberOfCells() for d in leaves(data))
    ids = set()
    for d in leaves(data):
        arr = d.GetCellData().GetArray("cellID")
        if arr is not None:
            ids.update(int(arr.GetValue(i)) for i in range(arr.GetNumberOfTuples()))
    size = CellSize(Input=source)
    size.ComputeVertexCount = 0
    size.ComputeLength = 0
    size.ComputeArea = 1
    size.ComputeVolume = 1
    size.ComputeSum = 0
    sized = servermanager.Fetch(size)
    vol_sum = 0.0
    vol_min = math.inf
    area_sum = 0.0
    n_3d = 0
    for d in leaves(sized):
        for i in range(d.GetNumberOfCells()):
            if d.GetCell(i).GetCellDimension() == 3:
                n_3d += 1
        v = dsa.WrapDataObject(d).CellData["Volume"]
        a = dsa.WrapDataObject(d).CellData["Area"]
        if len(v):
            vol_sum += float(v.sum())
            vol_min = min(vol_min, float(v.min()))
        if len(a):
            area_sum += float(a.sum())
    integ = IntegrateVariables(Input=source)
    integ.DivideCellDataByVolume = 0
    integrated = servermanager.Fetch(integ)
    arr = integrated.GetCellData().GetArray("Volume")
    vol_int = float(arr.GetValue(0)) if arr is not None else 0.0
    return {
        "vtk_cells": n_cells,
        "cells_3d": n_3d,
        "area": area_sum,
        "cells": len(ids) if ids else None,
        "volume": vol_int,
        "volume_cellsize_sum": vol_sum,
        "min_cell_volume": vol_min,
    }


def render(source, png, colour):
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 600]
    disp = Show(source, view)
    disp.SetRepresentationType("Surface With Edges")
    if colour:
        ColorBy(disp, ("CELLS", colour))
    view.CameraPosition = [1.0, -1.5, 1.2]
    view.CameraFocalPoint = [0.0, 0.0, 0.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    ResetCamera(view)
    SaveScreenshot(png, view, ImageResolution=[800, 600])


def close(a, b, rtol):
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("input", help=".vtu, .pvd or OpenFOAM case directory")
    ap.add_argument("--expect", help="JSON file of expected values")
    ap.add_argument("--cells", type=int, help="expected mesh (original) cells")
    ap.add_argument("--vtk-cells", type=int, help="expected VTK cells (after decomposition)")
    ap.add_argument("--volume", type=float, help="expected total volume (m^3)")
    ap.add_argument("--area", type=float, help="expected total area of 2D cells (m^2)")
    ap.add_argument("--rtol", type=float, help="relative tolerance of the volume (default 1e-9)")
    ap.add_argument("--png", help="render the mesh to this PNG file")
    args = ap.parse_args()

    expect = {}
    if args.expect:
        with open(args.expect) as f:
            expect = json.load(f)
    for key in ("cells", "vtk_cells", "volume", "area", "rtol"):
        v = getattr(args, key)
        if v is not None:
            expect[key] = v
    rtol = float(expect.get("rtol", 1e-9))

    path = args.input
    results = []  # (label, figures)
    if os.path.isdir(path):
        foam = os.path.join(path, "case.foam")
        if not os.path.exists(foam):
            open(foam, "w").close()
        decomposed = OpenFOAMReader(FileName=foam)
        decomposed.MeshRegions = ["internalMesh"]
        decomposed.CellArrays = []
        decomposed.SkipZeroTime = 0
        decomposed.Decomposepolyhedra = 1
        f_dec = figures(decomposed)
        kept = OpenFOAMReader(FileName=foam)
        kept.MeshRegions = ["internalMesh"]
        kept.CellArrays = []
        kept.SkipZeroTime = 0
        kept.Decomposepolyhedra = 0
        f_kept = figures(kept)
        # The polyhedral reading counts the mesh's own cells; the decomposed one is what foamToVTK
        # style files should equal in VTK cells.
        f_dec["cells"] = f_kept["vtk_cells"]
        f_kept["cells"] = f_kept["vtk_cells"]
        results.append(("openfoam-decomposed", f_dec))
        results.append(("openfoam-polyhedra", f_kept))
        render_source, colour = kept, None
    elif path.endswith(".pvd"):
        reader = PVDReader(FileName=path)
        tv = reader.TimestepValues
        try:
            times = [float(t) for t in tv]
        except TypeError:  # a single time step comes as a number
            times = [float(tv)]
        for t in times:
            # ForceTime makes every filter downstream (and Fetch) see this time step.
            at = ForceTime(Input=reader, ForcedTime=t, IgnorePipelineTime=1)
            results.append(("pvd t=%g" % t, figures(at)))
        render_source, colour = reader, "cellID"
    elif path.endswith(".vtu"):
        reader = XMLUnstructuredGridReader(FileName=[path])
        results.append(("vtu", figures(reader)))
        render_source, colour = reader, "cellID"
    else:
        print("paraview-check: INPUT must be a .vtu, a .pvd or a case directory: %s" % path)
        return 2

    ok = True
    for label, f in results:
        print(
            "%s: vtk_cells=%d cells=%s volume=%.17g (cell-size sum %.17g) min_cell_volume=%.6g"
            " area=%.17g"
            % (
                label,
                f["vtk_cells"],
                f["cells"],
                f["volume"],
                f["volume_cellsize_sum"],
                f["min_cell_volume"],
                f["area"],
            )
        )
        if f["vtk_cells"] == 0:
            print("  MISMATCH: no cell read")
            ok = False
        if f["cells_3d"] > 0 and not f["min_cell_volume"] > 0.0:
            print("  MISMATCH: a cell has non-positive volume %g" % f["min_cell_volume"])
            ok = False
        if "cells" in expect and f["cells"] != expect["cells"]:
            print("  MISMATCH: cells %s, expected %d" % (f["cells"], expect["cells"]))
            ok = False
        # Only our files and the reader's decomposed output are comparable in VTK cells.
        if "vtk_cells" in expect and label != "openfoam-polyhedra" and f["vtk_cells"] != expect["vtk_cells"]:
            print("  MISMATCH: vtk_cells %d, expected %d" % (f["vtk_cells"], expect["vtk_cells"]))
            ok = False
        if "volume" in expect:
            for key in ("volume", "volume_cellsize_sum"):
                if not close(f[key], expect["volume"], rtol):
                    print(
                        "  MISMATCH: %s %.17g, expected %.17g (rtol %g)"
                        % (key, f[key], expect["volume"], rtol)
                    )
                    ok = False
        if "area" in expect and not close(f["area"], expect["area"], rtol):
            print("  MISMATCH: area %.17g, expected %.17g (rtol %g)" % (f["area"], expect["area"], rtol))
            ok = False
    print("PARAVIEW_RESULT " + json.dumps({"input": path, "ok": ok, "results": dict(results)}))
    if args.png:
        render(render_source, args.png, colour)
        print("wrote %s" % args.png)
    return 0 if ok else 1


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # Skip the interpreter's teardown: with a render window open under Xvfb it can die with a GLX
    # error after everything was written, which would turn a pass into a failure.
    os._exit(code)
