"""Breakdown pressure against the stress difference: the borehole-breakdown demo run at four
values of σ_H (σ_h = 5 MPa, σ_v = 12 MPa, T = 5 MPa), its peak injection pressure beside
Hubbert–Willis's 3σ_h − σ_H + T. Run from anywhere: python3 python/examples/breakdown_sweep.py
(about a minute a run on 2 cores; outputs in out/sweep/)."""

import os

import hfdem

here = os.path.dirname(os.path.abspath(__file__))
demos = os.path.join(here, "..", "..", "cases", "demos")
template = open(os.path.join(demos, "borehole-breakdown.ron")).read()


def replace(text, old, new):
    if old not in text:
        raise ValueError(f"the scene has no {old!r} to replace")
    return text.replace(old, new)


sigma_h, tensile = 5e6, 5e6
print("σ_H − σ_h (MPa)  breakdown (MPa)  Hubbert–Willis (MPa)  difference  breaks  wall (s)")
for d_s in [5e6, 3e6, 1.5e6, 0.0]:
    sigma_H = sigma_h + d_s
    scene = replace(template, "(-5e6, -10e6, -12e6,", f"(-5e6, {-sigma_H:.6g}, -12e6,")
    scene = replace(scene, 'Pressure(on: "ymax", value: 10e6)', f'Pressure(on: "ymax", value: {sigma_H:.6g})')
    out = hfdem.run(scene, base=demos, output=f"out/sweep/dS={d_s / 1e6:g}MPa", force=True)
    r = hfdem.read(out)
    peak = r.series["injection_pressure"].max()
    hw = 3 * sigma_h - sigma_H + tensile
    print(
        f"{d_s / 1e6:15.1f}  {peak / 1e6:15.2f}  {hw / 1e6:20.2f}  {peak / hw - 1:+9.1%}"
        f"  {r.record['summary']['break_events']:6d}  {r.record['summary']['wall_s']:8.1f}"
    )
