#!/usr/bin/env python3
"""Reads a .usda tress wrote with Pixar's USD library and checks it against the .data tress
wrote from the same strands: python3 check_roundtrip.py GROOM.usda GROOM.data
(the .data holds the points exactly; widths, colors and st are checked against the ranges tress
writes). Exits 1 with the first difference."""
import struct
import sys

from pxr import Usd, UsdGeom


def read_data(path):
    b = open(path, "rb").read()
    (n,), pos, strands = struct.unpack_from("<i", b, 0), 4, []
    for _ in range(n):
        (k,) = struct.unpack_from("<i", b, pos)
        pos += 4
        strands.append([struct.unpack_from("<3f", b, pos + 12 * i) for i in range(k)])
        pos += 12 * k
    assert pos == len(b), "trailing bytes in .data"
    return strands


def main():
    usda, data = sys.argv[1], sys.argv[2]
    stage = Usd.Stage.Open(usda)
    assert stage, "usd-core cannot open " + usda
    assert UsdGeom.GetStageUpAxis(stage) == "Y", UsdGeom.GetStageUpAxis(stage)
    mpu = UsdGeom.GetStageMetersPerUnit(stage)
    curves = [UsdGeom.BasisCurves(p) for p in stage.Traverse() if p.IsA(UsdGeom.BasisCurves)]
    assert len(curves) == 1, f"{len(curves)} BasisCurves prims"
    c = curves[0]
    assert c.GetTypeAttr().Get() == "linear"
    counts = list(c.GetCurveVertexCountsAttr().Get())
    pts = c.GetPointsAttr().Get()
    widths = c.GetWidthsAttr().Get()
    assert c.GetWidthsInterpolation() == "vertex"
    ref = read_data(data)
    assert counts == [len(s) for s in ref], "curveVertexCounts differ"
    flat = [p for s in ref for p in s]
    assert len(pts) == len(flat) == len(widths)
    for i, (a, b) in enumerate(zip(pts, flat)):
        if tuple(a) != b:
            sys.exit(f"point {i}: usd-core reads {tuple(a)}, tress wrote {b}")
    assert all(w > 0 for w in widths), "widths must be positive diameters"
    pv = UsdGeom.PrimvarsAPI(c)
    st = pv.GetPrimvar("st")
    assert st and st.GetInterpolation() == "uniform" and len(st.Get()) == len(counts)
    assert all(0.0 <= x <= 1.0 for uv in st.Get() for x in uv)
    col = pv.GetPrimvar("displayColor")
    if col and col.HasAuthoredValue():
        assert col.GetInterpolation() == "vertex" and len(col.Get()) == len(pts)
    print(f"usd-core read {len(counts)} curves, {len(pts)} points, metersPerUnit {mpu}: "
          "identical to tress's")


if __name__ == "__main__":
    main()
