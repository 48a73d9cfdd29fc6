"""Checks that ParaView's OpenFOAM reader reads a case's parcels: positions and U at a time.

    xvfb-run -a pvpython scripts/paraview-lagrangian.py CASE TIME EXPECT.json [PVD]

EXPECT.json holds {"cloud": "kinematicCloud", "positions": [[x, y, z], ...], "U": [[u, v, w], ...],
"rtol": 1e-6} as read from the case's own files (by the caller). The parcels ParaView reports must be
the same in number, and equal in position and velocity to rtol relative to the largest magnitude
(ParaView keeps single precision). With PVD (a collection written by `coarsefoam vtk`), the cloud's
block of that collection at TIME, read by ParaView's PVD reader, must give the same parcels too.
Prints one line `PARAVIEW_LAGRANGIAN {json}`; exit 1 on a mismatch.
"""

import json
import os
import sys

from paraview import servermanager
from paraview.simple import OpenFOAMReader, PVDReader, UpdatePipeline
from vtkmodules.numpy_interface import dataset_adapter as dsa


def _load_leaves():
    """`leaves` from paraview-check.py (one copy of the composite-data walk)."""
    import importlib.util

    here = os.path.dirname(os.path.abspath(__file__))
    spec = importlib.util.spec_from_file_location("paraview_check", os.path.join(here, "paraview-check.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.leaves


leaves = _load_leaves()


def parcels(data, polydata_only):
    """Positions and U of the parcels in the leaves of `data` (only its poly data if asked)."""
    pts, us = [], []
    for leaf in leaves(data):
        if leaf is None or leaf.GetNumberOfPoints() == 0:
            continue
        if polydata_only and not leaf.IsA("vtkPolyData"):
            continue
        w = dsa.WrapDataObject(leaf)
        pts.extend(w.Points.tolist())
        if "U" in w.PointData.keys():
            us.extend(w.PointData["U"].tolist())
    return pts, us


def compare(pts, us, want_p, want_u, rtol):
    """(ok, max relative position difference, max relative velocity difference)."""
    ok = len(pts) == len(want_p) and len(us) == len(want_u)
    scale_p = max([abs(c) for p in want_p for c in p] + [1e-30])
    scale_u = max([abs(c) for u in want_u for c in u] + [1e-30])
    dp = du = 0.0
    if ok:
        for a, b in zip(pts, want_p):
            dp = max(dp, max(abs(x - y) for x, y in zip(a, b)) / scale_p)
        for a, b in zip(us, want_u):
            du = max(du, max(abs(x - y) for x, y in zip(a, b)) / scale_u)
        ok = dp <= rtol and du <= rtol
    return ok, dp, du


def main():
    case, time, expect_file = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    pvd = sys.argv[4] if len(sys.argv) > 4 else None
    expect = json.load(open(expect_file))
    cloud = expect.get("cloud", "kinematicCloud")
    rtol = expect.get("rtol", 1e-6)
    foam = os.path.join(case, "case.foam")
    if not os.path.exists(foam):
        open(foam, "w").close()
    r = OpenFOAMReader(FileName=foam)
    r.MeshRegions = ["lagrangian/" + cloud]
    r.LagrangianArrays = ["U"]
    r.UpdatePipelineInformation()
    UpdatePipeline(time=time, proxy=r)
    pts, us = parcels(servermanager.Fetch(r), False)
    want_p, want_u = expect["positions"], expect["U"]
    ok, dp, du = compare(pts, us, want_p, want_u, rtol)
    result = {"parcels": len(pts), "expected": len(want_p), "max_dx_rel": dp, "max_du_rel": du}
    if pvd is not None:
        v = PVDReader(FileName=pvd)
        v.UpdatePipelineInformation()
        UpdatePipeline(time=time, proxy=v)
        vp, vu = parcels(servermanager.Fetch(v), True)
        vok, vdp, vdu = compare(vp, vu, want_p, want_u, rtol)
        result.update({"vtk_parcels": len(vp), "vtk_max_dx_rel": vdp, "vtk_max_du_rel": vdu})
        ok = ok and vok
    result["ok"] = ok
    print("PARAVIEW_LAGRANGIAN " + json.dumps(result), flush=True)
    # ParaView may crash on exit under xvfb; leave at once with the verdict.
    os._exit(0 if ok else 1)


main()
