"""Makes the penny-crack meshes of the `sneddon` verification case.

Run with `python3 make_sneddon.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
A quarter block 0 ≤ x, y ≤ 5 m, −5 ≤ z ≤ 5 m, split at z = 0 into the volumes "lower" and "upper";
their interface holds the quarter disc "crack" of radius R = 1 m about the z axis (its circular
front conforms to the mesh). Element size h (SIZES) within R/2 of the disc, growing to
0.8 m at 4R from it; MSH 4.1 binary at three resolutions.
"""
import gmsh

R, L = 1.0, 5.0
import os
SIZE_MAX = float(os.environ.get("SIZE_MAX", 0.8))
DIST_MIN = float(os.environ.get("DIST_MIN", 0.5))
TIP = float(os.environ.get("TIP", 2.5))
SIZES = [("coarse", R / 6), ("medium", R / 10), ("fine", R / 16)]
for name, h in SIZES:
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("sneddon")
    occ = gmsh.model.occ
    lower = occ.addBox(0, 0, -L, L, L, L)
    upper = occ.addBox(0, 0, 0, L, L, L)
    disc = occ.addDisk(0, 0, 0, R, R)
    quad = occ.addRectangle(0, 0, 0, L, L)
    crack, _ = occ.intersect([(2, disc)], [(2, quad)])
    out, _ = occ.fragment([(3, lower), (3, upper)], crack)
    occ.synchronize()
    vols = {"lower": [], "upper": []}
    for dim, tag in gmsh.model.getEntities(3):
        bb = gmsh.model.getBoundingBox(dim, tag)
        vols["lower" if bb[2] < -0.5 * L else "upper"].append(tag)
    cracks = []
    for dim, tag in gmsh.model.getEntities(2):
        bb = gmsh.model.getBoundingBox(dim, tag)
        if abs(bb[2]) < 1e-5 and abs(bb[5]) < 1e-5 and bb[3] < R + 1e-5 and bb[4] < R + 1e-5:
            cracks.append(tag)
    for n, v in vols.items():
        gmsh.model.addPhysicalGroup(3, v, name=n)
    gmsh.model.addPhysicalGroup(2, cracks, name="crack")
    dist = gmsh.model.mesh.field.add("Distance")
    gmsh.model.mesh.field.setNumbers(dist, "SurfacesList", cracks)
    gmsh.model.mesh.field.setNumber(dist, "Sampling", 60)
    thr = gmsh.model.mesh.field.add("Threshold")
    gmsh.model.mesh.field.setNumber(thr, "InField", dist)
    gmsh.model.mesh.field.setNumber(thr, "SizeMin", h)
    gmsh.model.mesh.field.setNumber(thr, "SizeMax", SIZE_MAX)
    gmsh.model.mesh.field.setNumber(thr, "DistMin", DIST_MIN)
    gmsh.model.mesh.field.setNumber(thr, "DistMax", 4.0 * R)
    # the front (the circular edge of the crack): finer still, for the √(R − r) opening
    front = [
        t
        for _, t in gmsh.model.getBoundary([(2, c) for c in cracks], oriented=False)
        if abs(gmsh.model.getBoundingBox(1, t)[3] - gmsh.model.getBoundingBox(1, t)[0]) > 1e-3
        and abs(gmsh.model.getBoundingBox(1, t)[4] - gmsh.model.getBoundingBox(1, t)[1]) > 1e-3
    ]
    dfront = gmsh.model.mesh.field.add("Distance")
    gmsh.model.mesh.field.setNumbers(dfront, "CurvesList", front)
    gmsh.model.mesh.field.setNumber(dfront, "Sampling", 200)
    tip = gmsh.model.mesh.field.add("Threshold")
    gmsh.model.mesh.field.setNumber(tip, "InField", dfront)
    gmsh.model.mesh.field.setNumber(tip, "SizeMin", h / TIP)
    gmsh.model.mesh.field.setNumber(tip, "SizeMax", h + 0.3 * R)
    gmsh.model.mesh.field.setNumber(tip, "DistMin", 0.05 * R)
    gmsh.model.mesh.field.setNumber(tip, "DistMax", 0.35 * R)
    both = gmsh.model.mesh.field.add("Min")
    gmsh.model.mesh.field.setNumbers(both, "FieldsList", [thr, tip])
    gmsh.model.mesh.field.setAsBackgroundMesh(both)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.Optimize", 1)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(f"sneddon_{name}.msh")
    print(name, h, len(gmsh.model.mesh.getElementsByType(4)[0]), "tets")
    gmsh.finalize()
