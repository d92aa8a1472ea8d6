"""A plane-strain boundary-element model of the `crossing` case's crossing itself, with its tip at the
interface: the reference that the case's header (15) compares the FDEM with. Same elastic problem
as ddm_junction.py (a crack of half-length a = 0.4 m on z = 0 ending at frictional interfaces
x = ±a, σ_xx = −σ_H, σ_zz = −σ_h, Crouch & Starfield's constant elements), now with
- a cohesive far side: elements on z = 0 beyond each interface with the FDEM joint's normal law
  (hfdem-joint: k = p/h up to the in-situ offset, the (2x − x²) f_t rise to the peak opening
  o_p = 2 f_t/k, then Munjiza's z(D) f_t with D = (o − o_p)/o_c, o_c = G_I/(f_t ∫z)), its shear
  zero by the symmetry about z = 0;
- the fluid: the crack's pressure p on its faces, on the broken far-side elements joined to it
  and on the open interface elements joined to the junction (the FDEM's sealed interface and
  `network: Broken`); a nearly inviscid fluid, so one pressure;
- quasi-static loading by p, raised in steps of 20 kPa from σ_h, halved where no equilibrium is
  found; at each p the far side by Newton on the law's tangent and the interface's
  stick/slip/open states by a fixed point, the damage irreversible.
Crossing: the far side breaks (D = 1) beyond `BEYOND` of the interface, or loses equilibrium (a
limit point: no equilibrium a step beyond p for steps down to 200 Pa; its process zone runs away
at fixed p, the growth of a pressurised crack) before p reaches σ_H. Arrest: p reaches σ_H first, where the
interface opened at the junction and filled takes the fluid (under p control it would open
without bound; under the FDEM's rate control the pressure stays there).

    SH=4.5e6 python3 ddm_crossing.py          # one σ_H (Pa); -v prints every load step
    python3 ddm_crossing.py --sweep           # σ_H = 2, 2.5, 3, 3.5, 4, 4.5, 5, 6.5 MPa
    PHI=0 SH=4.5e6 python3 ddm_crossing.py    # another friction angle (degrees; default 30)
    GI=3 H0=2.5e-4 SH=4.5e6 python3 ddm_crossing.py   # a brittle far side, finer elements

Needs numpy. Not part of the test suite: a check made by hand.
"""
import os
import sys

import numpy as np

from ddm_junction import Elements, influence

E, nu = 20e9, 0.2
a, sh = 0.4, 1e6
ft = 5e6
g_i = float(os.environ.get('GI', '48'))          # the far side's G_I (J/m²)
H0 = float(os.environ.get('H0', '0.001'))         # the smallest element (m), at the junction
mu = np.tan(np.radians(float(os.environ.get('PHI', '30'))))   # the residual friction angle
kpen = 2e11 / 0.012          # the FDEM joint's p/h on 12 mm cells
BEYOND = 0.02
ZA, ZB, ZC = 0.63, 1.8, 6.0


def z_of(d):
    d = np.clip(d, 0.0, 1.0)
    e = np.exp(d * (ZA + ZC * ZB) / ((ZA + ZB) * (1 - ZA - ZB)))
    return (1 - (ZA + ZB - 1) / (ZA + ZB) * e) * (ZA * (1 - d) + ZB * (1 - d) ** 6)


_dd = np.linspace(0, 1, 4001)
Z_INT = np.trapezoid(z_of(_dd), _dd)
op = 2 * ft / kpen
oc = g_i / (ft * Z_INT)


def law(o, dmax):
    """Normal traction (tension positive), its tangent d t/d o, and the damage, for total opening o."""
    d = max(dmax, min(1.0, (o - op) / oc)) if o > op else dmax
    if d >= 1.0:
        return (kpen * o, kpen, 1.0) if o < 0 else (0.0, 0.0, 1.0)
    if o < 0:
        return kpen * o, kpen, d
    z = z_of(d)
    if o <= op:
        x = o / op
        return (2 * x - x * x) * z * ft, (2 - 2 * x) * z * ft / op, d
    # on the envelope while D grows with o; dz/dD by a difference
    h = 1e-7
    dz = (z_of(min(1.0, d + h)) - z_of(max(0.0, d - h))) / (min(1.0, d + h) - max(0.0, d - h))
    return z * ft, (dz * ft / oc if d > dmax else 0.0), d


def graded(h0, ratio, hmax, length):
    xs = [0.0]
    h = h0
    while xs[-1] < length - 1e-12:
        xs.append(min(length, xs[-1] + h))
        h = min(hmax, h * ratio)
    return np.array(xs)


def build():
    # the crack: 1 mm at each tip, growing by 1.06 to 2 cm
    half = graded(H0, 1.06, 0.02, a)
    xs = np.concatenate([-a + half, (a - half[::-1])[1:]])
    xs = np.unique(np.round(xs, 12))
    hf = [(xs[k], 0, xs[k + 1], 0) for k in range(len(xs) - 1)]
    far = []
    fx = graded(H0, 1.06, 0.02, 0.3)
    for sgn in (1, -1):
        for k in range(len(fx) - 1):
            x1, x2 = a + fx[k], a + fx[k + 1]
            far.append((sgn * x1, 0, sgn * x2, 0) if sgn > 0 else (-x2, 0, -x1, 0))
    zs = graded(H0, 1.06, 0.05, 2.0)
    zfull = np.concatenate([-zs[:0:-1], zs])
    iface = []
    for sgn in (1, -1):
        for k in range(len(zfull) - 1):
            iface.append((sgn * a, zfull[k], sgn * a, zfull[k + 1]))
    els = Elements(hf + far + iface)
    n_hf, n_far = len(hf), len(far)
    return els, np.arange(n_hf), np.arange(n_hf, n_hf + n_far), np.arange(n_hf + n_far, len(els.a))


def run(sH, verbose=False):
    els, ihf, ifar, itf = build()
    M = len(els.a)
    A = influence(els, els.c, els.t, els.n)
    Af = A.reshape(M, M, 2, 2).transpose(0, 2, 1, 3).reshape(2 * M, 2 * M)  # rows (i, r), cols (j, c)
    o0_far = -sh / kpen            # the far side's in-situ offset (compressed by σ_h)
    dist_far = np.abs(np.abs(els.c[ifar, 0]) - a)
    dist_itf = np.abs(els.c[itf, 1])
    side_far = np.sign(els.c[ifar, 0]); side_itf = np.sign(els.c[itf, 0])
    zsgn_itf = np.sign(els.c[itf, 1])

    def wet(dmax, state):
        """The fluid's reach: broken far-side elements and open interface elements joined to the
        junction (contiguous from it)."""
        wet_far = np.zeros(len(ifar), bool); wet_itf = np.zeros(len(itf), bool)
        for side in (1, -1):
            idx = np.where(side_far == side)[0]
            for k in idx[np.argsort(dist_far[idx])]:
                if dmax[k] < 1.0:
                    break
                wet_far[k] = True
            for zs in (1, -1):
                idx = np.where((side_itf == side) & (zsgn_itf == zs))[0]
                for k in idx[np.argsort(dist_itf[idx])]:
                    if state[k] != 2:
                        break
                    wet_itf[k] = True
        return wet_far, wet_itf

    def newton(p, D, dmax, state, wet_far, wet_itf):
        """The far side by Newton on the law's tangent, the interface states fixed; None if it
        does not converge in 50 iterations."""
        D = D.copy()
        for it in range(50):
            R = Af @ D
            J = Af.copy()
            res = np.zeros(2 * M)
            for i in ihf:
                res[2 * i] = R[2 * i]
                res[2 * i + 1] = R[2 * i + 1] - (sh - p)        # total normal traction −p
            for k, i in enumerate(ifar):
                rs, rn = 2 * i, 2 * i + 1
                J[rs, :] = 0; J[rs, rs] = 1; res[rs] = D[rs]   # no slip on the symmetry line
                if wet_far[k]:
                    res[rn] = R[rn] - sh + p
                    continue
                t, dt, _ = law(-D[rn] + o0_far, dmax[k])
                res[rn] = -sh + R[rn] - t                       # −σ_h + induced = t(o), o = −Dn + o₀
                J[rn, rn] += dt
            for k, i in enumerate(itf):
                rs, rn = 2 * i, 2 * i + 1
                st = state[k]
                if st == 2:                                     # open: −p if filled, else free
                    res[rs] = R[rs]
                    res[rn] = R[rn] - sH + (p if wet_itf[k] else 0.0)
                else:                                           # in contact: the penalty
                    res[rn] = R[rn] + kpen * D[rn]; J[rn, rn] += kpen
                    if st == 0:
                        res[rs] = R[rs] + kpen * D[rs]; J[rs, rs] += kpen
                    else:                                       # sliding: |τ| = μ|σ_n|
                        res[rs] = R[rs] + st * mu * (R[rn] - sH)
                        J[rs, :] = Af[rs, :] + st * mu * Af[rn, :]
            step = np.linalg.solve(J, -res)
            D += step
            if it > 0 and np.max(np.abs(step)) < 1e-12:
                return D
        return None

    def settle(p, D, dmax, state):
        """Equilibrium at pressure p from a state: ('ok' | 'newton' | 'unsettled', D, dmax, state)."""
        dmax, state = dmax.copy(), state.copy()
        for outer in range(60):
            wet_far, wet_itf = wet(dmax, state)
            Dn = newton(p, D, dmax, state, wet_far, wet_itf)
            if Dn is None:
                return 'newton', D, dmax, state
            D = Dn
            R = Af @ D
            for k, i in enumerate(ifar):          # commit the damage
                if not wet_far[k]:
                    dmax[k] = law(-D[2 * i + 1] + o0_far, dmax[k])[2]
            new = state.copy()
            for k, i in enumerate(itf):
                sn = -sH + R[2 * i + 1]; ts = R[2 * i]
                if state[k] == 2:
                    if -D[2 * i + 1] - sH / kpen < 0:   # the faces back in contact
                        new[k] = 0
                elif sn >= 0:
                    new[k] = 2
                elif state[k] == 0:
                    if abs(ts) > mu * -sn:
                        new[k] = int(np.sign(ts))
                elif np.sign(-D[2 * i]) != state[k] and abs(D[2 * i]) > 0:   # slid back
                    new[k] = 0
            newly_broken = any(dmax[k] >= 1.0 and not wet_far[k] for k in range(len(ifar)))
            if (new == state).all() and not newly_broken:
                return 'ok', D, dmax, state
            state = new
        return 'unsettled', D, dmax, state

    dmax = np.zeros(len(ifar))
    state = np.zeros(len(itf), int)    # 0 stick, ±1 slip, 2 open
    D = np.zeros(2 * M)
    p = sh
    dp0, dp_min = 0.02e6, 200.0
    dp = dp0
    while p < sH:
        trial = min(sH, p + dp)
        status, D1, dmax1, state1 = settle(trial, D, dmax, state)
        if status != 'ok':
            # halve the load step from the last equilibrium: a limit point (no equilibrium beyond
            # it, the far side running away at fixed p) fails at every step size
            if dp / 2 < dp_min:
                return ('runaway' if dmax.max() > 0 else status, trial, dmax, state)
            dp /= 2
            continue
        p, D, dmax, state = trial, D1, dmax1, state1
        dp = min(dp0, 2 * dp)
        reach = max([dist_far[k] for k in range(len(ifar)) if dmax[k] >= 1.0], default=0.0)
        if verbose:
            print(f'  p {p/1e6:7.4f} MPa  far side: D>0 to {max([dist_far[k] for k in range(len(ifar)) if dmax[k] > 0], default=0)*100:5.2f} cm, '
                  f'broken to {reach*100:5.2f} cm; interface open to {max([dist_itf[k] for k in range(len(itf)) if state[k] == 2], default=0)*100:5.2f} cm, '
                  f'slip to {max([dist_itf[k] for k in range(len(itf)) if state[k] in (1, -1)], default=0)*100:5.2f} cm')
        if reach > BEYOND:
            return ('crossing', p, dmax, state)
    return ('arrest', p, dmax, state)


if __name__ == '__main__':
    vals = [2e6, 2.5e6, 3e6, 3.5e6, 4e6, 4.5e6, 5e6, 6.5e6] if '--sweep' in sys.argv else [float(os.environ.get('SH', '4.5e6'))]
    for sH in vals:
        out, p, dmax, state = run(sH, verbose='-v' in sys.argv)
        thr = (0.35 + 0.35 / mu) / 1.06 * (ft + sh)
        print(f'σ_H {sH/1e6:4.2f} MPa (ratio {sH/thr:.2f} of Renshaw–Pollard): {out} at p = {p/1e6:.3f} MPa')
