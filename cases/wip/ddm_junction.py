"""A plane-strain displacement-discontinuity (boundary-element) solution of the `crossing` case's
elastic problem, the reference the case's header (13) compares with: a crack of half-length 0.4 m
on z = 0 under a net pressure, ending at two frictional interfaces x = ±0.4 m (Coulomb, μ = tan 30°,
the joints' penalty p/h of 12 mm cells as contact stiffness, no fluid), in an infinite medium
under σ_xx = −σ_H, σ_zz = −σ_h. Constant elements with Crouch & Starfield's kernels (Boundary
Element Methods in Solid Mechanics, 1983, §5.2); contact states (stick, slip, open) iterated to a
fixed point in one load step.

    python3 ddm_junction.py --validate            # the kernels against Westergaard's fields
    SH=4.5e6 python3 ddm_junction.py 0.605e6      # σ_n and τ along the interface at p_net (Pa)
    SH=4.5e6 python3 ddm_junction.py --bonded 0.605e6

Needs numpy. Not part of the test suite: a check made by hand.
"""
import os
import sys

import numpy as np


E, nu = 20e9, 0.2
G = E / (2 * (1 + nu))
C = 1.0 / (4 * np.pi * (1 - nu))

def local_stress(xb, yb, a):
    """Stresses (sxx, syy, sxy) in element-local axes per unit Ds and per unit Dn (C&S sign: D = u- - u+)."""
    xm, xp = xb - a, xb + a
    r1, r2 = xm**2 + yb**2, xp**2 + yb**2
    fxy = C * (yb / r1 - yb / r2)
    fxx = C * (xm / r1 - xp / r2)
    fyy = -fxx
    fxyy = C * ((xm**2 - yb**2) / r1**2 - (xp**2 - yb**2) / r2**2)
    fyyy = 2 * C * yb * (xm / r1**2 - xp / r2**2)
    s_ds = (2 * G * (2 * fxy + yb * fxyy), 2 * G * (-yb * fxyy), 2 * G * (fyy + yb * fyyy))
    s_dn = (2 * G * (fyy + yb * fyyy), 2 * G * (fyy - yb * fyyy), 2 * G * (-yb * fxyy))
    return s_ds, s_dn

class Elements:
    def __init__(self, segs):
        # segs: list of (x1, y1, x2, y2)
        s = np.array(segs, float)
        self.c = 0.5 * (s[:, :2] + s[:, 2:])
        d = s[:, 2:] - s[:, :2]
        self.a = 0.5 * np.hypot(d[:, 0], d[:, 1])
        self.t = d / (2 * self.a)[:, None]           # tangent (local x)
        self.n = np.stack([-self.t[:, 1], self.t[:, 0]], 1)  # normal (local y)

def rot_to_global(sl, t, n):
    sxx, syy, sxy = sl
    # local tensor S = sxx t t + syy n n + sxy (t n + n t)
    g = np.zeros(np.shape(sxx) + (2, 2))
    for i in range(2):
        for k in range(2):
            g[..., i, k] = sxx * t[i] * t[k] + syy * n[i] * n[k] + sxy * (t[i] * n[k] + n[i] * t[k])
    return g

def influence(els, pts, pt_t, pt_n):
    """A[i, j, r, c]: traction component r (0 shear along pt_t, 1 normal along pt_n) at point i per unit
    D_c (0 shear, 1 normal) of element j."""
    N, M = len(pts), len(els.a)
    A = np.zeros((N, M, 2, 2))
    for j in range(M):
        t, n = els.t[j], els.n[j]
        rel = pts - els.c[j]
        xb, yb = rel @ t, rel @ n
        s_ds, s_dn = local_stress(xb, yb, els.a[j])
        for c, sl in enumerate((s_ds, s_dn)):
            g = rot_to_global(sl, t, n)
            trac = np.einsum('pik,pk->pi', g, pt_n)
            A[:, j, 0, c] = np.einsum('pi,pi->p', trac, pt_t)
            A[:, j, 1, c] = np.einsum('pi,pi->p', trac, pt_n)
    return A

def stress_at(els, D, pts):
    out = np.zeros((len(pts), 2, 2))
    for j in range(len(els.a)):
        t, n = els.t[j], els.n[j]
        rel = pts - els.c[j]
        s_ds, s_dn = local_stress(rel @ t, rel @ n, els.a[j])
        out += D[j, 0] * rot_to_global(s_ds, t, n) + D[j, 1] * rot_to_global(s_dn, t, n)
    return out


def validate():
    a, p = 0.4, 1e6
    N = 400
    xs = -a * np.cos(np.linspace(0, np.pi, N + 1))
    els = Elements([(xs[k], 0, xs[k + 1], 0) for k in range(N)])
    A = influence(els, els.c, els.t, els.n)
    # pressure p on the faces: normal traction -p, shear 0
    Ann = A[:, :, 1, 1]
    Dn = np.linalg.solve(Ann, -p * np.ones(N))
    w = -Dn  # opening
    Ep = E / (1 - nu**2)
    exact = 4 * p / Ep * np.sqrt(a**2 - els.c[:, 0]**2)
    k = np.argmin(abs(els.c[:, 0]))
    print('centre opening', w[k], exact[k], w[k] / exact[k] - 1)
    # field along x = a (interface line), against Westergaard
    D = np.stack([np.zeros(N), Dn], 1)
    z = np.array([0.005, 0.01, 0.02, 0.05, 0.1])
    pts = np.stack([np.full_like(z, a), z], 1)
    S = stress_at(els, D, pts)
    zeta = a + 1j * z
    r = np.sqrt(zeta - a) * np.sqrt(zeta + a)
    Z = p * (zeta / r - 1); Zp = -p * a * a / r**3
    sxx = Z.real - z * Zp.imag; syy = Z.real + z * Zp.imag; txy = -z * Zp.real
    for i in range(len(z)):
        print(f'z {z[i]:.3f} ddm sxx {S[i,0,0]/1e6:7.3f} syy {S[i,1,1]/1e6:7.3f} sxy {S[i,0,1]/1e6:7.3f} | W {sxx[i]/1e6:7.3f} {syy[i]/1e6:7.3f} {txy[i]/1e6:7.3f}')
    # mode II: uniform shear tau on faces -> slip; field off the line vs Westergaard mode II
    Ass = A[:, :, 0, 0]
    tau = 1e6
    Ds = np.linalg.solve(Ass, -tau * np.ones(N))
    D2 = np.stack([Ds, np.zeros(N)], 1)
    S2 = stress_at(els, D2, pts)
    Z2 = tau * (zeta / r - 1); Z2p = -tau * a * a / r**3
    sxx2 = 2 * Z2.imag + z * Z2p.real; syy2 = -z * Z2p.real; txy2 = Z2.real - z * Z2p.imag
    print('slip centre', -Ds[k], 4 * tau / Ep * np.sqrt(a**2))
    for i in range(len(z)):
        print(f'II z {z[i]:.3f} ddm {S2[i,0,0]/1e6:7.3f} {S2[i,1,1]/1e6:7.3f} {S2[i,0,1]/1e6:7.3f} | W {sxx2[i]/1e6:7.3f} {syy2[i]/1e6:7.3f} {txy2[i]/1e6:7.3f}')



def main():
    if "--validate" in sys.argv:
        validate()
        sys.exit(0)
    a, sh = 0.4, 1e6
    sH = float(os.environ.get("SH", "4.5e6"))
    mu = np.tan(np.radians(30))
    kpen = 2e11 / 0.012          # the FDEM joint's p/h on 12 mm cells
    bonded = '--bonded' in sys.argv
    # HF: x in [-a, a], cosine-graded towards both tips
    Nh = 240
    xs = -a * np.cos(np.linspace(0, np.pi, Nh + 1))
    segs = [(xs[k], 0, xs[k + 1], 0) for k in range(Nh)]
    # interfaces x = ±a, z in [-2, 2], geometric grading from 1 mm at z = 0
    zs = [0.0]; dz = 0.001
    while zs[-1] < 2.0:
        zs.append(min(2.0, zs[-1] + dz)); dz *= 1.06
    zs = np.array(zs); zfull = np.concatenate([-zs[:0:-1], zs])
    iface = []
    for sgn in (1, -1):
        for k in range(len(zfull) - 1):
            iface.append((sgn * a, zfull[k], sgn * a, zfull[k + 1]))
    els = Elements(segs + iface)
    M = len(els.a); hf = np.arange(Nh); itf = np.arange(Nh, M)
    A = influence(els, els.c, els.t, els.n)          # [i, j, r, c]
    # the interface normal: local y = (-t_y, t_x); for segments going up (+z) at x = +a, n = (-1, 0)
    def solve(pnet):
        state = np.zeros(M, int)   # 0 stick, 1 slip+, -1 slip-, 2 open  (interface only)
        for it in range(200):
            K = np.zeros((2 * M, 2 * M)); b = np.zeros(2 * M)
            for i in range(M):
                rs, rn = 2 * i, 2 * i + 1
                if i < Nh:
                    K[rs, :] = A[i, :, 0, :].ravel(); b[rs] = 0.0
                    K[rn, :] = A[i, :, 1, :].ravel(); b[rn] = -pnet
                    continue
                st = 0 if bonded else state[i]
                if st == 2:    # open: total traction zero
                    K[rs, :] = A[i, :, 0, :].ravel(); b[rs] = 0.0
                    K[rn, :] = A[i, :, 1, :].ravel(); b[rn] = sH
                else:
                    K[rn, :] = A[i, :, 1, :].ravel(); K[rn, rn] += kpen   # A D + k Dn = 0 (penalty)
                    if st == 0:
                        K[rs, :] = A[i, :, 0, :].ravel(); K[rs, rs] += kpen
                    else:      # traction_s = st * mu * (sH - induced_n)
                        K[rs, :] = A[i, :, 0, :].ravel() + st * mu * A[i, :, 1, :].ravel(); b[rs] = st * mu * sH
            D = np.linalg.solve(K, b).reshape(M, 2)
            if bonded:
                return D, state
            tr = np.einsum('ijrc,jc->ir', A, D)
            sn_tot = -sH + tr[:, 1]; ts = tr[:, 0]
            new = state.copy()
            for i in itf:
                if state[i] == 2:
                    if -D[i, 1] < 0:   # closed again (negative opening)
                        new[i] = 0
                elif sn_tot[i] >= 0:
                    new[i] = 2
                elif state[i] == 0:
                    if abs(ts[i]) > mu * -sn_tot[i]:
                        new[i] = int(np.sign(ts[i]))
                else:
                    if np.sign(-D[i, 0]) != state[i] and abs(D[i, 0]) > 0:   # slip against its traction
                        new[i] = 0
            if (new == state).all():
                return D, state
            state = new
        print('no convergence'); return D, state
    for pnet in [float(v) for v in sys.argv[1:] if not v.startswith('--')]:
        D, state = solve(pnet)
        tr = np.einsum('ijrc,jc->ir', A, D)
        K1 = pnet * np.sqrt(np.pi * a)
        sel = [i for i in itf if els.c[i, 0] > 0 and els.c[i, 1] > 0]
        sel.sort(key=lambda i: els.c[i, 1])
        print(f'p_net {pnet/1e6:.3f} MPa (K {K1/1e6:.2f})', 'bonded' if bonded else 'frictional',
              'slip/open zone to z =', max([els.c[i, 1] for i in sel if state[i] != 0], default=0))
        for zz in [0.005, 0.01, 0.015, 0.02, 0.03, 0.047, 0.06, 0.09, 0.12]:
            i = min(sel, key=lambda i: abs(els.c[i, 1] - zz))
            print(f'  z {els.c[i,1]*100:5.2f} cm  sn {(-sH + tr[i,1])/1e6:6.2f}  tau {tr[i,0]/1e6:6.2f}  state {state[i]}')
        # the far side: sigma_zz just beyond the interface on z = 0
        pts = np.array([[a + d, 0.0] for d in (0.002, 0.004, 0.008, 0.016, 0.03)])
        S = stress_at(els, D, pts)
        print('  far side sigma_zz (x - a = 2, 4, 8, 16, 30 mm):', ' '.join(f'{(-sh + S[k,1,1])/1e6:.2f}' for k in range(len(pts))))


if __name__ == "__main__":
    main()
