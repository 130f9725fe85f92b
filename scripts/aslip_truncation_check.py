#!/usr/bin/env python3
"""Issue 14 investigation (not a hopstab job; run: /usr/bin/python3 scripts/aslip_truncation_check.py
GAMMA N_SAMPLES): is the active SLIP approximate map's error the first-order truncation of the
Mathieu expansion (Piovan & Byl sec. III-A), or the small-angle step? Stance with l_c = 0 (one settled segment, leg length exact under the
cancellation), compared with the full nonlinear angle equation:
  N : theta'' = (-2 l' theta' - g cos theta) / l                      (exact, eq. 2)
  L : u'' = u (l'' + g) / l, u = l alpha                               (small angle, all orders: eq. 8)
  M1: u = u0 + eps u1 (first order, R frozen at r0 = l0, as sec. III-A)
Take-off where F = 0 with l_nl on each method's own angle; flight to apex exact. PE against N.
Samples as Fig. 8 (y in [1, 2.5] m, xdot in [0.3, 3] m/s, theta_td in [85, 150] deg, l_c = 0, no
saturation), seeded. N matches hopstab's numerical map (the check point is the centre of
jobs/aslip_fig5.ini: next apex 1.47790 m, 1.71078 m/s). M1 differs from lib/models/aslip_approx in
one respect: it expands over the whole stance, where the C++ restarts the expansion at the
bottom of the stance (segment boundaries)."""
import python_env  # re-runs under /usr/bin/python3, or one line naming what is missing

python_env.require('numpy', 'scipy')

import sys
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

g, M, l0 = 9.81, 80.0, 1.0


def stance(y, xdot, th, gamma, method):
    k = gamma * M * g / l0
    w = np.sqrt(k / M)
    ytd = l0 * np.sin(th)
    if y <= ytd:
        return None
    ydot = -np.sqrt(2 * g * (y - ytd))
    er = np.array([np.cos(th), np.sin(th)])
    et = np.array([-np.sin(th), np.cos(th)])
    v = np.array([xdot, ydot])
    ld0, thd0 = v @ er, (v @ et) / l0
    B = ld0 / w  # l = l0 + B sin(w t)
    L = lambda t: l0 + B * np.sin(w * t)
    Ld = lambda t: B * w * np.cos(w * t)
    Ldd = lambda t: -B * w * w * np.sin(w * t)
    lnl_td = (g * np.sin(th) - l0 * thd0 ** 2) / w ** 2
    if lnl_td <= 0:
        return None
    T = np.linspace(0, 2 * np.pi / w, 4001)
    if method == "N":
        f = lambda t, s: [s[1], (-2 * Ld(t) * s[1] - g * np.cos(s[0])) / L(t)]
        sol = solve_ivp(f, (0, T[-1]), [th, thd0], t_eval=T, rtol=1e-11, atol=1e-12, dense_output=True)
        ang = lambda t: sol.sol(t)  # theta, thetadot
    else:
        a0, ad0 = th - np.pi / 2, thd0
        u00, ud00 = l0 * a0, ld0 * a0 + l0 * ad0
        if method == "L":
            f = lambda t, s: [s[1], s[0] * (Ldd(t) + g) / L(t)]
            sol = solve_ivp(f, (0, T[-1]), [u00, ud00], rtol=1e-11, atol=1e-12, dense_output=True)
            U = lambda t: sol.sol(t)
        else:  # M1: R = r0 = l0 (l_c = 0), wosc = B sin(w t) = a cos(w t + beta)
            R = l0
            lam = np.sqrt(g / R)
            eps = abs(B) / R
            delta = w ** 2 + g / R
            osc = lambda t: np.sin(w * t) * np.sign(B)  # cos(w t + beta)
            u0 = lambda t: u00 * np.cosh(lam * t) + ud00 / lam * np.sinh(lam * t)
            u0d = lambda t: u00 * lam * np.sinh(lam * t) + ud00 * np.cosh(lam * t)
            f = lambda t, s: [s[1], lam ** 2 * s[0] - delta * u0(t) * osc(t)]
            sol = solve_ivp(f, (0, T[-1]), [0.0, 0.0], rtol=1e-11, atol=1e-13, dense_output=True)
            U = lambda t: np.array([u0(t) + eps * sol.sol(t)[0], u0d(t) + eps * sol.sol(t)[1]])

        def ang(t):
            u, ud = U(t)
            a = u / L(t)
            ad = (ud - Ld(t) * a) / L(t)
            return np.array([np.pi / 2 + a, ad])

    def h(t):
        thv, thdv = ang(t)
        if method == "N":
            lnl = (g * np.sin(thv) - L(t) * thdv ** 2) / w ** 2
        else:
            lnl = (g * np.cos(thv - np.pi / 2) - L(t) * thdv ** 2) / w ** 2
        return l0 + lnl - L(t)

    tb = np.pi / (2 * w)
    ts = np.linspace(tb, 1.5 * np.pi / w, 400)
    hs = np.array([h(t) for t in ts])
    idx = np.where((hs[:-1] > 0) & (hs[1:] <= 0))[0]
    if len(idx) == 0:
        return None
    tto = brentq(h, ts[idx[0]], ts[idx[0] + 1], xtol=1e-13)
    thv, thdv = ang(tto)
    l, ld = L(tto), Ld(tto)
    xd = ld * np.cos(thv) - l * thdv * np.sin(thv)
    yd = ld * np.sin(thv) + l * thdv * np.cos(thv)
    yto = l * np.sin(thv)
    if yd <= 0 or xd <= 0:
        return None
    return yto + yd ** 2 / (2 * g), xd


if __name__ == "__main__":
    gamma = float(sys.argv[1]) if len(sys.argv) > 1 else 20
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 400
    print("check point y=1.4 xdot=2 th=103 deg:", {m: stance(1.4, 2.0, np.radians(103), gamma, m) for m in "NLM"} if gamma == 20 else "")
    rng = np.random.default_rng(8)
    pe = {m: ([], []) for m in "LM"}
    for _ in range(n):
        y, xd, th = rng.uniform(1, 2.5), rng.uniform(0.3, 3), np.radians(rng.uniform(85, 150))
        ref = stance(y, xd, th, gamma, "N")
        if ref is None or ref[0] < l0:
            continue
        res = {m: stance(y, xd, th, gamma, m) for m in "LM"}
        if any(r is None for r in res.values()):
            continue
        for m, r in res.items():
            pe[m][0].append(100 * abs(r[0] - ref[0]) / ref[0])
            pe[m][1].append(100 * abs(r[1] - ref[1]) / ref[1])
    for m, (py, pv) in pe.items():
        print(f"gamma {gamma:g} {m}: n={len(py)} PE_y mean {np.mean(py):.2f} median {np.median(py):.2f} | PE_xdot mean {np.mean(pv):.2f} median {np.median(pv):.2f}")
