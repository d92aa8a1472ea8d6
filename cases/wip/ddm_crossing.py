"""A plane-strain boundary-element model of the `crossing` case's crossing itself, the crack's tip at the
interface or growing to it: the reference that the case's header (15) compares the FDEM with. Same elastic problem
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
at fixed p, the growth of a pressurised crack) before p reaches σ_H. Arrest (`run`): p reaches
σ_H first. That is a rule, not an outcome of the model: from there a conductive interface would
take the fluid and open (a hydraulic T); the sealed interface modelled here need not open (the
approach below shows it staying closed at the junction with p above σ_H).

`run_approach` (`--approach`) instead grows the crack from the notch (|x| < 4 cm) with the same
law, driven by the injected volume (incompressible, p an unknown), as the FDEM's committed case;
there arrest is computed: the FDEM run's whole volume injected without a crossing.

    SH=4.5e6 python3 ddm_crossing.py          # one σ_H (Pa); -v prints every load step
    SH=4.5e6 python3 ddm_crossing.py --approach   # the crack growing to the interface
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
g_i = float(os.environ.get('GI', '48'))          # G_I (J/m²) of the far side (with --approach, also the crack's path)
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


def contact_rows(st, i, R, D, Af, J, res, sH):
    """Residual and Jacobian rows of interface element i in contact: the penalty across it, and
    along it the penalty (st = 0, stuck) or Coulomb's |τ| = μ|σ_n| (st = ±1, sliding)."""
    rs, rn = 2 * i, 2 * i + 1
    res[rn] = R[rn] + kpen * D[rn]; J[rn, rn] += kpen
    if st == 0:
        res[rs] = R[rs] + kpen * D[rs]; J[rs, rs] += kpen
    else:
        res[rs] = R[rs] + st * mu * (R[rn] - sH)
        J[rs, :Af.shape[1]] = Af[rs, :] + st * mu * Af[rn, :]


def interface_states(state, R, D, itf, sH):
    """The interface elements' next states (0 stuck, ±1 sliding, 2 open) from the induced
    tractions R and the displacement discontinuities D."""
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
    return new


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
                else:                                           # in contact
                    contact_rows(st, i, R, D, Af, J, res, sH)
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
            new = interface_states(state, R, D, itf, sH)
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


NOTCH = 0.04
V_END = 2 * 1.2e-6 * 0.6 / 0.012   # the FDEM's injected volume per unit thickness, both wings (m²)


def run_approach(sH, verbose=False):
    """The crack grows from the notch (|x| < NOTCH) along z = 0 with the same cohesive law, the
    fluid in its broken part, driven by the injected volume (incompressible; the pressure p an
    unknown), towards the interfaces: as the FDEM's committed case. Crossing as in run();
    arrest: the whole volume of the FDEM's run injected without it."""
    inner = graded(H0, 1.06, 0.002, a - NOTCH)          # from the junction inward
    xs = np.concatenate([np.linspace(0, NOTCH, 11), (a - inner[::-1])[1:]])
    xs = np.concatenate([-xs[:0:-1], xs])
    line = [(xs[k], 0, xs[k + 1], 0) for k in range(len(xs) - 1)]
    fx = graded(H0, 1.06, 0.02, 0.3)
    for sgn in (1, -1):
        for k in range(len(fx) - 1):
            x1, x2 = a + fx[k], a + fx[k + 1]
            line.append((x1, 0, x2, 0) if sgn > 0 else (-x2, 0, -x1, 0))
    zs = graded(H0, 1.06, 0.05, 2.0)
    zfull = np.concatenate([-zs[:0:-1], zs])
    iface = [(sgn * a, zfull[k], sgn * a, zfull[k + 1]) for sgn in (1, -1) for k in range(len(zfull) - 1)]
    els = Elements(line + iface)
    M = len(els.a)
    iline, itf = np.arange(len(line)), np.arange(len(line), M)
    A = influence(els, els.c, els.t, els.n)
    Af = A.reshape(M, M, 2, 2).transpose(0, 2, 1, 3).reshape(2 * M, 2 * M)
    o0 = -sh / kpen
    xl = els.c[iline, 0]
    far = np.abs(xl) > a
    dist_far = np.abs(xl) - a
    dist_itf = np.abs(els.c[itf, 1])
    side_itf = np.sign(els.c[itf, 0]); zsgn_itf = np.sign(els.c[itf, 1])
    length = 2 * els.a
    dmax = np.where(np.abs(xl) < NOTCH, 1.0, 0.0)
    state = np.zeros(len(itf), int)
    order = {s_: np.array([k for k in np.argsort(np.abs(xl)) if np.sign(xl[k]) == s_]) for s_ in (1, -1)}

    def wet(dmax, state):
        wl = np.zeros(len(iline), bool); wi = np.zeros(len(itf), bool); reached = {}
        for s_ in (1, -1):
            at_junction = True
            for k in order[s_]:
                if far[k] and not at_junction:
                    break
                if dmax[k] < 1.0:
                    if not far[k]:
                        at_junction = False
                    if far[k] or not at_junction:
                        if far[k]:
                            break
                        continue
                wl[k] = True
            # the near side wet up to the junction: its last element broken and joined
            near = [k for k in order[s_] if not far[k]]
            reached[s_] = all(wl[k] for k in near)
            if not reached[s_]:
                wl[[k for k in order[s_] if far[k]]] = False
                continue
            for zs_ in (1, -1):
                idx = np.where((side_itf == s_) & (zsgn_itf == zs_))[0]
                for k in idx[np.argsort(dist_itf[idx])]:
                    if state[k] != 2:
                        break
                    wi[k] = True
        # the wet line must be contiguous from the centre: cut at the first dry element
        for s_ in (1, -1):
            cut = False
            for k in order[s_]:
                if cut:
                    wl[k] = False
                elif not wl[k]:
                    cut = True
        return wl, wi, reached

    def newton(V, D, p, dmax, state, wl, wi):
        D = D.copy()
        n = 2 * M
        for it in range(50):
            R = Af @ D
            J = np.zeros((n + 1, n + 1)); J[:n, :n] = Af
            res = np.zeros(n + 1)
            for k, i in enumerate(iline):
                rs, rn = 2 * i, 2 * i + 1
                J[rs, :] = 0; J[rs, rs] = 1; res[rs] = D[rs]
                if wl[k]:
                    res[rn] = R[rn] - sh + p; J[rn, n] = 1
                    res[n] += (-D[rn] + o0) * length[i]; J[n, rn] -= length[i]
                    continue
                t, dt, _ = law(-D[rn] + o0, dmax[k])
                res[rn] = -sh + R[rn] - t
                J[rn, rn] += dt
            for k, i in enumerate(itf):
                rs, rn = 2 * i, 2 * i + 1
                st = state[k]
                if st == 2:
                    res[rs] = R[rs]
                    res[rn] = R[rn] - sH
                    if wi[k]:
                        res[rn] += p; J[rn, n] = 1
                        res[n] += (-D[rn] - sH / kpen) * length[i]; J[n, rn] -= length[i]
                else:
                    contact_rows(st, i, R, D, Af, J, res, sH)
            res[n] -= V
            step = np.linalg.solve(J, -res)
            D += step[:n]; p += step[n]
            if it > 0 and np.max(np.abs(step[:n])) < 1e-12:
                return D, p
        return None

    def settle(V, D, p, dmax, state):
        dmax, state = dmax.copy(), state.copy()
        for outer in range(60):
            wl, wi, reached = wet(dmax, state)
            out = newton(V, D, p, dmax, state, wl, wi)
            if out is None:
                return 'newton', D, p, dmax, state
            D, p = out
            R = Af @ D
            before = dmax.copy()
            for k, i in enumerate(iline):
                if not wl[k]:
                    dmax[k] = law(-D[2 * i + 1] + o0, dmax[k])[2]
            new = interface_states(state, R, D, itf, sH)
            wl2, wi2, _ = wet(dmax, new)
            if (new == state).all() and (wl2 == wl).all() and (wi2 == wi).all():
                return 'ok', D, p, dmax, state
            state = new
        return 'unsettled', D, p, dmax, state

    D = np.zeros(2 * M); p = sh; V = 0.0
    dV0, dV_min = V_END / 200, V_END / 200 / 256
    dV = dV0
    while V < V_END:
        trial = min(V_END, V + dV)
        status, D1, p1, dmax1, state1 = settle(trial, D, p, dmax, state)
        if status != 'ok':
            if dV / 2 < dV_min:
                return status, p, V, dmax, state
            dV /= 2
            continue
        V, D, p, dmax, state = trial, D1, p1, dmax1, state1
        dV = min(dV0, 2 * dV)
        near_broken = max([abs(xl[k]) for k in range(len(iline)) if not far[k] and dmax[k] >= 1.0], default=0)
        reach = max([dist_far[k] for k in range(len(iline)) if far[k] and dmax[k] >= 1.0], default=0.0)
        wl, wi, _ = wet(dmax, state)
        if verbose:
            print(f'  V {V:.3e} m²  p {p/1e6:6.3f} MPa  crack broken to x = {near_broken:.3f} m, far side broken to '
                  f'{reach*100:5.2f} cm; interface open to {max([dist_itf[k] for k in range(len(itf)) if state[k] == 2], default=0)*100:5.2f} cm '
                  f'(wet to {max([dist_itf[k] for k in range(len(itf)) if wi[k]], default=0)*100:5.2f}), '
                  f'slip to {max([dist_itf[k] for k in range(len(itf)) if state[k] in (1, -1)], default=0)*100:5.2f} cm')
        if reach > BEYOND:
            return 'crossing', p, V, dmax, state
    return 'arrest', p, V, dmax, state


if __name__ == '__main__':
    vals = [2e6, 2.5e6, 3e6, 3.5e6, 4e6, 4.5e6, 5e6, 6.5e6] if '--sweep' in sys.argv else [float(os.environ.get('SH', '4.5e6'))]
    for sH in vals:
        thr = (0.35 + 0.35 / mu) / 1.06 * (ft + sh)
        if '--approach' in sys.argv:
            out, p, V, dmax, state = run_approach(sH, verbose='-v' in sys.argv)
            print(f'σ_H {sH/1e6:4.2f} MPa (ratio {sH/thr:.2f} of Renshaw–Pollard), approach: {out} at p = {p/1e6:.3f} MPa, V = {V:.3e} m²')
            continue
        out, p, dmax, state = run(sH, verbose='-v' in sys.argv)
        print(f'σ_H {sH/1e6:4.2f} MPa (ratio {sH/thr:.2f} of Renshaw–Pollard): {out} at p = {p/1e6:.3f} MPa')
