"""Makes the Brazilian-disc meshes of the `brazilian` verification cases.

Run with `python3 make_brazilian.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
A disc of diameter 0.1 m and thickness 0.02 m (axis z) with the lateral surface split into a top
and a bottom loading strip of 2α = 15° each (physical surfaces "top_strip", "bottom_strip"), the
rest "side"; one physical volume "rock"; MSH 4.1 binary at three element sizes.

`brazilian_aligned_*`: the disc is cut along the loaded diameter (the plane x = 0) into two halves
meshed conformingly, so that a plane of element faces runs through the centre along the
theoretical crack path. (`aligned=False` gives the plain unstructured disc; on it the splitting
strength came out 48 % high at 5 mm elements under rigid strips: the zig-zag crack path along
inclined faces needs more load, a known orientation bias of FDEM.)
"""
import math

import gmsh

R, T, HALF = 0.05, 0.02, math.radians(7.5)


def disc(name, size, aligned):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("brazilian")
    geo = gmsh.model.geo
    c = geo.addPoint(0, 0, 0)
    top, bottom = math.pi / 2, 3 * math.pi / 2
    if aligned:
        angles = [top - HALF, top, top + HALF, bottom - HALF, bottom, bottom + HALF]
        strips = {"top_strip": [0, 1], "bottom_strip": [3, 4], "side": [2, 5]}
    else:
        angles = [top - HALF, top + HALF, bottom - HALF, bottom + HALF]
        strips = {"top_strip": [0], "bottom_strip": [2], "side": [1, 3]}
    pts = [geo.addPoint(R * math.cos(a), R * math.sin(a), 0) for a in angles]
    n = len(pts)
    arcs = [geo.addCircleArc(pts[i], c, pts[(i + 1) % n]) for i in range(n)]
    if aligned:
        # the diameter from the top (index 1) to the bottom (index 4) splits the disc in two
        cut = geo.addLine(pts[1], pts[4])
        left = geo.addPlaneSurface([geo.addCurveLoop([arcs[1], arcs[2], arcs[3], -cut])])
        right = geo.addPlaneSurface([geo.addCurveLoop([arcs[4], arcs[5], arcs[0], cut])])
        faces = [left, right]
    else:
        faces = [geo.addPlaneSurface([geo.addCurveLoop(arcs)])]
    volumes, lateral = [], {}
    for f in faces:
        out = geo.extrude([(2, f)], 0, 0, T)
        volumes.append(out[1][1])
        for e in out[2:]:
            lateral.setdefault(f, []).append(e[1])
    geo.synchronize()
    gmsh.model.addPhysicalGroup(3, volumes, name="rock")
    # lateral surfaces: classify each swept face by the angle of its centre
    groups = {k: [] for k in strips}
    for f, sides in lateral.items():
        for tag in sides:
            bb = gmsh.model.getBoundingBox(2, tag)
            cx, cy = 0.5 * (bb[0] + bb[3]), 0.5 * (bb[1] + bb[4])
            r = math.hypot(cx, cy)
            if r < 0.5 * R:
                continue  # the cut plane x = 0, not on the rim
            a = math.atan2(cy, cx) % (2 * math.pi)
            if abs(a - top) <= HALF + 1e-9:
                groups["top_strip"].append(tag)
            elif abs(a - bottom) <= HALF + 1e-9:
                groups["bottom_strip"].append(tag)
            else:
                groups["side"].append(tag)
    for k, tags in groups.items():
        gmsh.model.addPhysicalGroup(2, tags, name=k)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(name)
    gmsh.finalize()


for label, size in [("coarse", 0.010), ("medium", 0.007), ("fine", 0.005)]:
    disc(f"brazilian_aligned_{label}.msh", size, aligned=True)
