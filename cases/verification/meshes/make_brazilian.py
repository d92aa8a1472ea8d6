"""Makes the Brazilian-disc meshes of the `brazilian` verification case.

Run with `python3 make_brazilian.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
A disc of diameter 0.1 m and thickness 0.02 m (axis z), with the lateral surface split into a top
and a bottom loading strip of 2α = 15° each (physical surfaces "top_strip", "bottom_strip"), the
rest "side"; one physical volume "rock". Written as MSH 4.1 binary at three element sizes.
"""
import math

import gmsh

R, T, HALF = 0.05, 0.02, math.radians(7.5)
for name, size in [("coarse", 0.010), ("medium", 0.007), ("fine", 0.005)]:
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("brazilian")
    geo = gmsh.model.geo
    c = geo.addPoint(0, 0, 0)
    angles = [math.pi / 2 - HALF, math.pi / 2 + HALF, 3 * math.pi / 2 - HALF, 3 * math.pi / 2 + HALF]
    pts = [geo.addPoint(R * math.cos(a), R * math.sin(a), 0) for a in angles]
    arcs = [geo.addCircleArc(pts[i], c, pts[(i + 1) % 4]) for i in range(4)]
    loop = geo.addCurveLoop(arcs)
    face = geo.addPlaneSurface([loop])
    out = geo.extrude([(2, face)], 0, 0, T)
    geo.synchronize()
    # extrude returns [top face, volume, lateral faces in the order of the arcs]
    volume = out[1][1]
    lateral = [e[1] for e in out[2:6]]
    gmsh.model.addPhysicalGroup(3, [volume], name="rock")
    gmsh.model.addPhysicalGroup(2, [lateral[0]], name="top_strip")
    gmsh.model.addPhysicalGroup(2, [lateral[2]], name="bottom_strip")
    gmsh.model.addPhysicalGroup(2, [lateral[1], lateral[3]], name="side")
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(f"brazilian_{name}.msh")
    gmsh.finalize()
