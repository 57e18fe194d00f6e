#!/usr/bin/env python3
"""Writes the USD groom fixtures of tests/data/usd with Pixar's USD library (pip: usd-core).

Run once at development time (the files are committed): python3 scripts/usd/make_fixtures.py OUTDIR
Each fixture comes with OUTDIR/<name>.expected.json: what usd-core itself reads back (the
composed local-to-world matrix, the control points in world space, counts, widths and primvars
with their interpolation, upAxis, metersPerUnit), which the Rust tests compare tress against.
"""
import json
import math
import os
import sys

from pxr import Gf, Sdf, Usd, UsdGeom, UsdUtils, Vt


def strand(root, n, length, wave, phase):
    """A strand of n points growing from root along +z (the Z-up stage's up), gently waved."""
    pts = []
    for i in range(n):
        t = i / (n - 1)
        pts.append(Gf.Vec3f(root[0] + wave * math.sin(phase + 4.0 * t),
                            root[1] + wave * math.cos(phase + 3.0 * t),
                            root[2] + length * t))
    return pts


def linear_stage(path):
    """Z-up, centimetres; a transformed Xform over two BasisCurves prims (linear), one of them
    under a second Xform; vertex widths, uniform displayColor and st, constant widths."""
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    root = UsdGeom.Xform.Define(stage, "/groom")
    stage.SetDefaultPrim(root.GetPrim())
    x = UsdGeom.Xformable(root)
    x.AddTranslateOp().Set(Gf.Vec3d(1.0, -2.0, 3.0))
    x.AddRotateXYZOp().Set(Gf.Vec3f(10.0, 20.0, 30.0))
    x.AddScaleOp().Set(Gf.Vec3f(2.0, 2.0, 2.0))

    c = UsdGeom.BasisCurves.Define(stage, "/groom/front")
    c.CreateTypeAttr(UsdGeom.Tokens.linear)
    counts, pts, widths = [], [], []
    for s in range(3):
        n = 4 + s
        p = strand((0.3 * s, 0.1 * s, 0.0), n, 2.0 + 0.5 * s, 0.1, s)
        counts.append(n)
        pts += p
        widths += [0.02 * (1.0 - 0.5 * i / (n - 1)) for i in range(n)]
    c.CreateCurveVertexCountsAttr(counts)
    c.CreatePointsAttr(pts)
    c.CreateWidthsAttr(widths)
    c.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
    pv = UsdGeom.PrimvarsAPI(c)
    col = pv.CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.uniform)
    col.Set([Gf.Vec3f(0.8, 0.2, 0.1), Gf.Vec3f(0.1, 0.7, 0.2), Gf.Vec3f(0.2, 0.3, 0.9)])
    st = pv.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.uniform)
    st.Set([Gf.Vec2f(0.1, 0.2), Gf.Vec2f(0.5, 0.6), Gf.Vec2f(0.9, 0.8)])

    sub = UsdGeom.Xform.Define(stage, "/groom/back")
    UsdGeom.Xformable(sub).AddTranslateOp().Set(Gf.Vec3d(0.0, 5.0, 0.0))
    UsdGeom.Xformable(sub).AddRotateZOp().Set(90.0)
    c2 = UsdGeom.BasisCurves.Define(stage, "/groom/back/curls")
    c2.CreateTypeAttr(UsdGeom.Tokens.linear)
    c2.CreateCurveVertexCountsAttr([5, 5])
    c2.CreatePointsAttr(strand((0.0, 0.0, 0.0), 5, 1.5, 0.3, 0.0) +
                        strand((0.5, 0.0, 0.0), 5, 1.5, 0.3, 1.0))
    c2.CreateWidthsAttr([0.03])
    c2.SetWidthsInterpolation(UsdGeom.Tokens.constant)
    col2 = UsdGeom.PrimvarsAPI(c2).CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray,
                                                UsdGeom.Tokens.constant)
    col2.Set([Gf.Vec3f(0.5, 0.4, 0.3)])
    stage.GetRootLayer().Save()
    return stage


def cubic_stage(path):
    """Y-up, metres: one BasisCurves prim per cubic basis (bezier, bspline, catmullRom pinned),
    varying widths, vertex displayColor."""
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, "/hair")
    stage.SetDefaultPrim(root.GetPrim())
    UsdGeom.Xformable(root).AddTranslateOp().Set(Gf.Vec3d(0.0, 1.5, 0.0))
    specs = [("bez", UsdGeom.Tokens.bezier, UsdGeom.Tokens.nonperiodic, 7, 2),
             ("bsp", UsdGeom.Tokens.bspline, UsdGeom.Tokens.nonperiodic, 6, 2),
             ("cat", UsdGeom.Tokens.catmullRom, UsdGeom.Tokens.pinned, 5, 2)]
    for name, basis, wrap, n, curves in specs:
        c = UsdGeom.BasisCurves.Define(stage, "/hair/" + name)
        c.CreateTypeAttr(UsdGeom.Tokens.cubic)
        c.CreateBasisAttr(basis)
        c.CreateWrapAttr(wrap)
        c.CreateCurveVertexCountsAttr([n] * curves)
        pts = []
        for k in range(curves):
            pts += [Gf.Vec3f(0.01 * k + 0.002 * math.sin(i), -0.03 * i, 0.001 * i * i)
                    for i in range(n)]
        c.CreatePointsAttr(pts)
        if basis == UsdGeom.Tokens.bezier:
            seg = (n - 4) // 3 + 1
        elif wrap == UsdGeom.Tokens.pinned:
            seg = n - 1
        else:
            seg = n - 3
        c.CreateWidthsAttr([0.0001 * (1 + j) for _ in range(curves) for j in range(seg + 1)])
        c.SetWidthsInterpolation(UsdGeom.Tokens.varying)
        col = UsdGeom.PrimvarsAPI(c).CreatePrimvar(
            "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex)
        col.Set([Gf.Vec3f(i / n, 0.5, 1.0 - i / n) for _ in range(curves) for i in range(n)])
    stage.GetRootLayer().Save()
    return stage


def expected(stage):
    """What usd-core reads: per BasisCurves prim, world matrix, world-space control points."""
    out = {"upAxis": UsdGeom.GetStageUpAxis(stage),
           "metersPerUnit": UsdGeom.GetStageMetersPerUnit(stage), "prims": []}
    cache = UsdGeom.XformCache()
    for prim in stage.Traverse():
        if not prim.IsA(UsdGeom.BasisCurves):
            continue
        c = UsdGeom.BasisCurves(prim)
        m = cache.GetLocalToWorldTransform(prim)
        pts = c.GetPointsAttr().Get()
        world = [list(m.Transform(Gf.Vec3d(*p))) for p in pts]
        pv = UsdGeom.PrimvarsAPI(prim)
        entry = {"path": str(prim.GetPath()),
                 "type": c.GetTypeAttr().Get(), "basis": c.GetBasisAttr().Get(),
                 "wrap": c.GetWrapAttr().Get(),
                 "counts": list(c.GetCurveVertexCountsAttr().Get()),
                 "world_points": world,
                 "widths": list(c.GetWidthsAttr().Get()),
                 "widths_interpolation": c.GetWidthsInterpolation(),
                 "matrix": [list(m.GetRow(i)) for i in range(4)]}
        for name in ["displayColor", "st"]:
            p = pv.GetPrimvar(name)
            if p and p.HasAuthoredValue():
                entry[name] = [list(v) for v in p.Get()]
                entry[name + "_interpolation"] = p.GetInterpolation()
        out["prims"].append(entry)
    return out


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(__file__), "..", "..", "tests", "data", "usd")
    os.makedirs(outdir, exist_ok=True)
    for name, make, ext in [("linear_zup", linear_stage, "usda"),
                            ("cubic_yup", cubic_stage, "usdc")]:
        path = os.path.join(outdir, name + "." + ext)
        stage = make(path)
        with open(os.path.join(outdir, name + ".expected.json"), "w") as f:
            json.dump(expected(stage), f, indent=1, sort_keys=True)
            f.write("\n")
    # The same linear stage as a .usdz package (a zip holding a .usdc).
    tmp = os.path.join(outdir, "linear_zup_pkg.usdc")
    src = Usd.Stage.Open(os.path.join(outdir, "linear_zup.usda"))
    src.Export(tmp)
    UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(tmp), os.path.join(outdir, "linear_zup.usdz"))
    os.remove(tmp)


if __name__ == "__main__":
    main()
