#!/usr/bin/env python3
"""A scipy `solve_ivp` peer of rail's profile-contact ODE (issue 22 item 8):
the restrained wheelset of models/wheelset_s1002.toml (2 DOF, S1002 on
UIC60 1:40, Polach, mu 0.3) on straight ideal track, the same nonlinear
equations transcribed in Python from rail-core/src/analysis/wheelrail/
{profile.rs, normal.rs, creep/polach.rs} and rail-model/src/profile/table.rs
(`WheelsetTable::at`), integrated by `scipy.integrate.solve_ivp` on the
contact table rail exported.

Inputs (not timed): DIR/table.json (`WheelsetTable::export`, every
tabulated state) and DIR/rail.json (M, K, C of the model, the law's
constants, `ProfileWheelRail::forces` at a few states, rail's runs with
their CPU times and 1 kHz series), both written by

    cargo run --release --example nonlinear_cpu_time -- DIR

The equations, `x = [q; q']`, `q = [y, psi]`:

    M q'' = -(K_susp + K_other) q - (C_susp + C_other) q' + [F_y, M_z](y, y', psi, psi', v)

with `F_y, M_z` the profile contact's (profile.rs module docs): the table at
`y` (linear interpolation, jumps kept as steps), the creepages of every
contact, the normal problem (vertical and roll equilibrium by Newton, the
Hertz approach per contact) solved twice around Polach's creep forces, the
forces and yaw moment on the wheelset.

Checks (they fail the run, exit 1):

* the peer's `F_y`, `M_z`, and every contact's normal force, creepages and
  creep forces against rail's at the exported states: within 1e-9 of the
  axle load `W` for forces, 1e-9 W x 1 m for moments, 1e-9 for creepages
  (both are the same double-precision formulas: differences are rounding,
  1e-12 relative and below when written);
* per speed the two runs: the largest difference of `y` over the first
  0.25 s within 1 % of the 3 mm start (30 um: the first one and a half
  hunting periods, before the first flange impact at 240 km/h, 0.3 s,
  after which the two integrators' different steps through the impacts
  part them by 0.1 mm within the second); where the motion lives
  (amplitude above 0.1 mm) the amplitude (half peak-to-peak of `y` over the
  last 2 s) and the frequency (up-crossings of `y - mean` over the last
  4 s) within 2 % of rail's; a decayed run must have decayed in both (below
  1 um) and stay within 60 um of rail's over the whole run. On a cycle the
  two runs drift apart in phase (each integrator's phase error at rtol
  1e-4, 5e-4 relative in frequency at 180 km/h: 0.3 mm after 10 s; at
  240 km/h the flange impacts part them faster), so the whole run is
  compared by amplitude and frequency there.

The integrator: `solve_ivp(method=METHOD)` with rail's tolerances, rtol 1e-4
and atol 1e-7 on displacements, 1e-7 x 2 pi 10 Hz on rates (rail's
Rosenbrock23 weighs the rates so, nonlinear.rs), the same largest step 5 ms
and first step 0.1 ms, and the states at 1 kHz by `t_eval` (solve_ivp's
dense output, as rail writes its 1 kHz series by cubic Hermite between its
steps). Radau is the default here: an implicit method, like rail's
(Rosenbrock, L-stable), for an ODE with a stiff flange contact (the
flank's Hertz stiffness over the wheelset mass); BDF and LSODA are timed
beside it with `--methods`. benches/run_all.py takes the ratio against the
fastest of the three, LSODA on every case measured (it switches between
Adams and BDF by itself: no Jacobian at all on the tread cycle at
180 km/h, 16,605 in the flange cycle at 240 km/h).

    python3 benches/nonlinear_peer.py DIR [--methods Radau,BDF,LSODA] [--repeat 3]

The coach (`--coach`, after `nonlinear_cpu_time DIR --coach-peer=SECONDS`):
models/emu17_s1002.toml with Polach's law at 100 km/h from the same 3 mm
start, its 17 x 17 M, K, C from rail and the same forces at each of its
four wheelsets (y and yaw DOFs only), one solve_ivp run with the first
method; every wheelset's `y` within 1 % of the start over the first 0.25 s.
"""

import argparse
import bisect
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

# Fields of a contact in the order the peer keeps them.
FIELDS = ("track_y_m", "track_z_m", "rolling_radius_m", "contact_angle_rad", "gap_m", "a1", "b1", "approach1",
          "wheel_u_m", "share")
TY, TZ, R, ANG, GAP, A1, B1, AP1, WU, SH = range(10)
K11, K22, K23 = 10, 11, 12


def faded(c, share):
    """A second contact with its share of the Hertz load scaled (table.rs)."""
    return c[:SH] + (c[SH] * share,) + c[SH + 1:]


class ContactLost(Exception):
    pass


class Table:
    """`WheelsetTable::at` (rail-model/src/profile/table.rs) on the export."""

    def __init__(self, doc):
        self.ys = [s["y_m"] for s in doc["states"]]
        self.states = []
        for s in doc["states"]:
            cs = [[None if c is None else tuple(c.get(f, 1.0) if f == "share" else c[f] for f in FIELDS)
                   + tuple(c["kalker"]) for c in side]
                  for side in s["contacts"]]
            self.states.append((s["y_m"], s["roll_rad"], s["roll_slope_rad_m"], s["axle_z_m"], cs))
        self.r0 = 0.5 * (doc["nominal_radius_m"][0] + doc["nominal_radius_m"][1])
        m = doc["material"]
        self.shear = m["youngs_modulus_pa"] / (2.0 * (1.0 + m["poisson"]))
        self.lo, self.hi = self.ys[0], self.ys[-1]

    def at(self, y):
        """(roll, roll slope, axle z, [[contact, second] per side]) at `y`."""
        if not (self.lo <= y <= self.hi):
            raise ContactLost(f"lateral shift {y * 1e3:.3f} mm outside the table")
        n = len(self.ys)
        k = min(max(bisect.bisect_right(self.ys, y) - 1, 0), n - 2)
        a, b = self.states[k], self.states[k + 1]
        dy = b[0] - a[0]
        if dy < 1e-10:
            s = a if y - a[0] < b[0] - y else b
            return s[1], s[2], s[3], s[4]
        t = min(max((y - a[0]) / dy, 0.0), 1.0)
        near = a if t < 0.5 else b
        contacts = []
        for side in range(2):
            pa, pb = a[4][side], b[4][side]
            c = list(near[4][side])
            if pa[0] is not None and pb[0] is not None:
                c[0] = tuple(p + t * (q - p) for p, q in zip(pa[0], pb[0]))
            # The second contact: interpolated on one branch, faded across a
            # cell where it appears, vanishes or changes branch (table.rs).
            p2, q2 = pa[1], pb[1]
            if p2 is not None and q2 is not None and abs(p2[WU] - q2[WU]) < 1e-3:
                c[1] = tuple(p + t * (q - p) for p, q in zip(p2, q2))
            elif p2 is not None and q2 is not None:
                c[1] = faded(p2, 1.0 - 2.0 * t) if t < 0.5 else faded(q2, 2.0 * t - 1.0)
            elif p2 is not None:
                c[1] = faded(p2, 1.0 - t)
            elif q2 is not None:
                c[1] = faded(q2, t)
            else:
                c[1] = None
            contacts.append(c)
        return a[1] + t * (b[1] - a[1]), a[2], a[3] + t * (b[3] - a[3]), contacts


def polach(sx, sy, psi, a, b, q, mu, g, c11, c22, c23):
    """Polach (1999), k_A = k_S = 1 (creep/polach.rs): [T_x, T_y]."""
    if not (q > 0.0 and a > 0.0 and b > 0.0):
        return 0.0, 0.0
    syc = sy + psi * a if abs(sy + psi * a) > abs(sy) else sy
    sc = math.hypot(sx, syc)
    if sc == 0.0:
        return 0.0, 0.0
    s = math.hypot(sx, sy)
    cjj = math.sqrt((c11 * sx / s) ** 2 + (c22 * sy / s) ** 2) if s > 0.0 else c22
    eps = math.pi * g * a * b * cjj * sc / (4.0 * q * mu)
    f = 2.0 * q * mu / math.pi * (eps / (1.0 + eps * eps) + math.atan(eps))
    ks = 1.0 + 6.3 * (1.0 - math.exp(-a / b))
    eps_psi = 8.0 / 3.0 * g * b * math.sqrt(a * b) / (q * mu) * c23 * sc / ks
    e2 = eps_psi * eps_psi
    delta = (e2 - 1.0) / (e2 + 1.0)
    km = eps_psi * (delta ** 3 / 3.0 - delta * delta / 2.0 + 1.0 / 6.0) - max(1.0 - delta * delta, 0.0) ** 1.5 / 3.0
    fys = 9.0 / 16.0 * a * q * mu * ks * km * psi / sc
    return -f * sx / sc, -f * sy / sc + fys


def _normal(c, ds):
    """N(d) and dN/dd of one contact (normal.rs `normal_with`)."""
    p = (ds - c[1]) * c[3]
    if p <= 0.0 or c[4] <= 0.0:
        return 0.0, 0.0
    x = p / c[4]
    r = math.sqrt(x)
    return c[8] * x * r, c[8] * 1.5 * r * c[3] / c[4]


def _side_vertical(cs, s, ds):
    v = dv = 0.0
    for c in cs:
        if c[0] != s:
            continue
        sg = -1.0 if s == 0 else 1.0
        n, dn = _normal(c, ds)
        v += n * c[3] + sg * c[7] * n * c[2]
        dv += dn * (c[3] + sg * c[7] * c[2])
    return v, dv


def _roll_moment(cs, d):
    """normal.rs `roll_moment`: the roll moment at the approaches d and its slopes."""
    m = 0.0
    dm = [0.0, 0.0]
    for c in cs:
        side, _, sn, cn, _, ly, lz, ratio, _ = c
        sg = -1.0 if side == 0 else 1.0
        n, dn = _normal(c, d[side])
        t = ratio * n
        m += ly * (-n * cn - sg * t * sn) - lz * (-sg * n * sn + t * cn)
        dm[side] += dn * (ly * (-cn - sg * ratio * sn) - lz * (-sg * sn + ratio * cn))
    return m, dm


def _approach_for(cs, s, q, w):
    """normal.rs `approach_for`: the approach at which wheel s carries q."""
    if q <= 0.0:
        return 0.0
    lo = hi = 0.0
    for c in cs:
        if c[0] == s and c[4] > 0.0 and c[8] > 0.0:
            cn = max(c[3], 1e-3)
            hi = max(hi, c[1] + c[4] * (q / (c[8] * cn)) ** (2.0 / 3.0) / cn)
    if not hi > 0.0:
        return None
    k = 0
    while _side_vertical(cs, s, hi)[0] < q:
        hi *= 2.0
        k += 1
        if k > 60:
            return None
    d = hi
    for _ in range(100):
        v, dv = _side_vertical(cs, s, d)
        r = v - q
        if abs(r) <= 1e-12 * w:
            break
        if r > 0.0:
            hi = d
        else:
            lo = d
        newton = d - r / dv if dv != 0.0 else float("nan")
        d = newton if dv > 0.0 and lo < newton < hi else 0.5 * (lo + hi)
        if hi - lo <= 1e-15:
            break
    return d


def _solve_bracketed(cs, w):
    """normal.rs `solve_bracketed`: Q_L in [0, W], M(Q_L) = 0 (normal forces)."""
    def at(q_l):
        a, b = _approach_for(cs, 0, q_l, w), _approach_for(cs, 1, w - q_l, w)
        if a is None or b is None:
            return None
        return [a, b], _roll_moment(cs, [a, b])[0]

    def finish(d):
        return [_normal(c, d[c[0]])[0] for c in cs]

    e0, e1 = at(0.0), at(w)
    if e0 is None or e1 is None:
        if e0 is not None:
            return finish(e0[0])
        if e1 is not None:
            return finish(e1[0])
        return finish([0.0, 0.0])
    (d0, m0), (d1, m1) = e0, e1
    if m0 == 0.0:
        return finish(d0)
    if math.copysign(1.0, m0) == math.copysign(1.0, m1):
        return finish(d0) if m0 > 0.0 else finish(d1)
    a, fa, b, fb = 0.0, m0, w, m1
    best = d0
    side = 0
    for _ in range(100):
        q = (a * fb - b * fa) / (fb - fa)
        if not a < q < b:
            q = 0.5 * (a + b)
        r = at(q)
        if r is None:
            break
        d, m = r
        best = d
        if abs(m) <= 1e-10 * w or b - a <= 1e-12 * w:
            break
        if math.copysign(1.0, m) == math.copysign(1.0, fa):
            a, fa = q, m
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = q, m
            if side == 1:
                fa *= 0.5
            side = 1
    return finish(best)


def normal_solve(cs, w):
    """The normal problem (normal.rs `solve`, load transfer on): per contact
    (side, gap, sin, cos, approach1, l_y, l_z, T_y per newton of N, share);
    the normal forces. The lateral creep force is in proportion to N
    (`creep_ratio`, the default `proportional_creep`); where Newton's step
    takes a wheel's approach below 0, the bracketed form (a wheel that lifts)."""
    d = [0.0, 0.0]
    for s in range(2):
        first = next((c for c in cs if c[0] == s and c[1] == 0.0), None) or next((c for c in cs if c[0] == s), None)
        if first is not None:
            c = max(first[3], 1e-3)
            d[s] = first[1] + first[4] * (0.5 * w / c) ** (2.0 / 3.0) / c
    for _ in range(30):
        if d[0] < 0.0 or d[1] < 0.0:
            return _solve_bracketed(cs, w)
        (vl, dvl), (vr, dvr) = _side_vertical(cs, 0, d[0]), _side_vertical(cs, 1, d[1])
        v, dv = [vl, vr], [dvl, dvr]
        m, dm = _roll_moment(cs, d)
        r0, r1 = v[0] + v[1] - w, m
        if abs(r0) <= 1e-10 * w and abs(r1) <= 1e-10 * w:
            break
        det = dv[0] * dm[1] - dv[1] * dm[0]
        if not (abs(det) > 0.0) or not math.isfinite(det):
            break
        d[0] += (-r0 * dm[1] + r1 * dv[1]) / det
        d[1] += (-r1 * dv[0] + r0 * dm[0]) / det
    if d[0] < 0.0 or d[1] < 0.0:
        return _solve_bracketed(cs, w)
    return [_normal(c, d[c[0]])[0] for c in cs]


class Wheelset:
    """The profile contact's forces (profile.rs `forces`, default options:
    roll-rate creepage and load transfer on, wheels at v / r0, the creep
    force in proportion to the normal force in the second normal problem),
    straight ideal track."""

    def __init__(self, table, w, mu):
        self.t, self.w, self.mu = table, w, mu

    def forces(self, y, dy, yaw, dyaw, v, detail=False):
        t = self.t
        phi, slope, axle_z, contacts = t.at(y)
        dphi = slope * dy
        r0 = t.r0
        work = []
        for side in range(2):
            sg = -1.0 if side == 0 else 1.0
            for c in contacts[side]:
                if c is None:
                    continue
                ly, lz = c[TY] - y, c[TZ] - axle_z
                sd, cd = math.sin(c[ANG]), math.cos(c[ANG])
                xi = (r0 - c[R]) / r0 - ly * dyaw / v
                eta = (dy / v - yaw * lz / r0 - dphi * lz / v) / cd
                spin = -sg * sd / r0 + (dyaw / v - phi / r0) * cd
                work.append((side, sg, c, ly, lz, sd, cd, (xi, eta, spin)))
        nc = [[wk[0], wk[2][GAP], wk[5], wk[6], wk[2][AP1], wk[3], wk[4], 0.0, wk[2][SH]] for wk in work]
        n = normal_solve(nc, self.w)
        creep = []
        for p in range(2):
            creep = []
            for k, wk in enumerate(work):
                c = wk[2]
                cb = max(n[k], 0.0) ** (1.0 / 3.0)
                creep.append(polach(*wk[7], c[A1] * cb, c[B1] * cb, n[k], self.mu, t.shear, c[K11], c[K22], c[K23]))
            if p == 0:
                for k in range(len(nc)):
                    nc[k][7] = creep[k][1] / n[k] if n[k] > 0.0 else 0.0
                n = normal_solve(nc, self.w)
        fy_sum = mz = 0.0
        out = []
        for k, wk in enumerate(work):
            side, sg, c, ly, lz, sd, cd, cr = wk
            tx, ty = creep[k]
            fy = -sg * n[k] * sd + ty * cd
            x = -(ly - sg * lz * math.tan(c[ANG])) * yaw
            fy_sum += fy
            mz += x * fy - ly * tx
            if detail:
                out.append({"side": side, "normal_n": n[k], "creepage": list(cr), "creep_n": [tx, ty]})
        return (fy_sum, mz, out) if detail else (fy_sum, mz)


class Ode:
    def __init__(self, rail, wheelset, run):
        self.m = np.array(rail["mass"])
        self.k = np.array(rail["k_susp"]) + np.array(run["k_other"])
        self.c = np.array(rail["c_susp"]) + np.array(run["c_other"])
        self.n = len(self.m)
        self.iy, self.ipsi = rail["y_index"], rail["yaw_index"]
        self.ws, self.v = wheelset, run["speed_m_s"]
        self.evals = 0

    def __call__(self, _t, x):
        self.evals += 1
        n = self.n
        q, qd = x[:n], x[n:]
        f = -(self.k @ q) - (self.c @ qd)
        fy, mz = self.ws.forces(q[self.iy], qd[self.iy], q[self.ipsi], qd[self.ipsi], self.v)
        f[self.iy] += fy
        f[self.ipsi] += mz
        return np.concatenate((qd, f / self.m))


class CoachOde:
    """The coach's equations (the wheelset's with every wheelset's forces
    at its own DOFs: each wheelset of emu17_s1002 has y and yaw only)."""

    def __init__(self, c, table, mu):
        self.m = np.array(c["mass"])
        self.k = np.array(c["k_susp"]) + np.array(c["k_other"])
        self.c = np.array(c["c_susp"]) + np.array(c["c_other"])
        self.n = len(self.m)
        self.v = c["speed_m_s"]
        for w in c["wheelsets"]:
            if w["z"] is not None or w["roll"] is not None:
                raise ValueError(f"wheelset {w['name']}: vertical or roll DOF, not posed by the peer")
        self.ws = [(w["y_index"], w["yaw_index"], Wheelset(table, w["axle_load_n"], mu)) for w in c["wheelsets"]]

    def __call__(self, _t, x):
        n = self.n
        q, qd = x[:n], x[n:]
        f = -(self.k @ q) - (self.c @ qd)
        for iy, ipsi, ws in self.ws:
            fy, mz = ws.forces(q[iy], qd[iy], q[ipsi], qd[ipsi], self.v)
            f[iy] += fy
            f[ipsi] += mz
        return np.concatenate((qd, f / self.m))


def coach(directory, method="LSODA"):
    """The coach run of `--coach-peer=SECONDS` (rail.json "coach_peer"):
    rail's CPU, the peer's (one run), and the largest difference of each
    wheelset's `y` over the first 0.25 s and over the run."""
    d = Path(directory)
    rail = json.loads((d / "rail.json").read_text())
    c = rail["coach_peer"]
    table = Table(json.loads((d / "table.json").read_text()))
    ode = CoachOde(c, table, rail["mu"])
    it = rail["integrator"]
    n = ode.n
    atol = np.array([it["atol"]] * n + [it["atol"] * it["rate_atol_factor"]] * n)
    t_eval = np.arange(int(round(c["duration_s"] * rail["rate_hz"])) + 1) / rail["rate_hz"]
    t = time.process_time()
    sol = solve_ivp(ode, (0.0, c["duration_s"]), np.array(c["start"], dtype=float), method=method, t_eval=t_eval,
                    rtol=it["rtol"], atol=atol, max_step=it["h_max"], first_step=1e-4)
    cpu = time.process_time() - t
    if not sol.success:
        raise RuntimeError(sol.message)
    q = int(0.25 * rail["rate_hz"]) + 1
    diffs = [(w["name"], float(np.abs(np.array(w["y"])[:q] - sol.y[w["y_index"]][:q]).max()),
              float(np.abs(np.array(w["y"]) - sol.y[w["y_index"]]).max())) for w in c["wheelsets"]]
    return {"duration_s": c["duration_s"], "rail_cpu_s": c["cpu_s"], "peer_cpu_s": cpu, "ratio": c["cpu_s"] / cpu,
            "method": method, "peer_nfev": int(sol.nfev), "rail_stats": c["stats"], "differences_m": diffs}


def integrate(ode, rail, method):
    it = rail["integrator"]
    n = ode.n
    atol = np.array([it["atol"]] * n + [it["atol"] * it["rate_atol_factor"]] * n)
    dur, rate = rail["duration_s"], rail["rate_hz"]
    t_eval = np.arange(int(round(dur * rate)) + 1) / rate
    sol = solve_ivp(ode, (0.0, dur), np.array(rail["start"], dtype=float), method=method, t_eval=t_eval,
                    rtol=it["rtol"], atol=atol, max_step=it["h_max"], first_step=1e-4)
    if not sol.success:
        raise RuntimeError(f"solve_ivp {method}: {sol.message}")
    return sol


def amplitude(y, rate, window_s=2.0):
    w = y[-int(window_s * rate):]
    return 0.5 * (w.max() - w.min())


def frequency(y, rate, window_s=4.0):
    """From the up-crossings of `y - mean` over the last `window_s` [Hz]."""
    w = y[-int(window_s * rate):]
    w = w - w.mean()
    k = np.nonzero((w[:-1] < 0.0) & (w[1:] >= 0.0))[0]
    if len(k) < 2:
        return None
    t = (k + w[k] / (w[k] - w[k + 1])) / rate
    return (len(t) - 1) / (t[-1] - t[0])


def check_forces(rail, ws):
    """Peer forces against rail's at the exported states: (worst, list of failures)."""
    w = rail["axle_load_n"]
    worst = {"force": 0.0, "moment": 0.0, "creepage": 0.0}
    bad = []
    for s in rail["forces"]:
        fy, mz, cs = ws.forces(s["y"], s["dy"], s["yaw"], s["dyaw"], s["speed_m_s"], detail=True)
        errs = {"force": [abs(fy - s["force_y_n"])], "moment": [abs(mz - s["moment_z_n_m"])], "creepage": []}
        if len(cs) != len(s["contacts"]):
            bad.append(f"y {s['y']}: {len(cs)} contacts, rail {len(s['contacts'])}")
            continue
        for p, r in zip(cs, s["contacts"]):
            errs["force"] += [abs(p["normal_n"] - r["normal_n"])] + [abs(a - b) for a, b in zip(p["creep_n"], r["creep_n"])]
            errs["creepage"] += [abs(a - b) for a, b in zip(p["creepage"], r["creepage"])]
        for k, e in errs.items():
            e = max(e) / (w if k != "creepage" else 1.0)
            worst[k] = max(worst[k], e)
            if e > 1e-9:
                bad.append(f"{k} at y {s['y']}, v {s['speed_m_s']:.2f}: {e:.2e}")
    return worst, bad


def compare(rail_y, peer_y, rate, start):
    """The run check of the module docs: (figures, failures)."""
    a_r, a_p = amplitude(rail_y, rate), amplitude(peer_y, rate)
    f_r, f_p = frequency(rail_y, rate), frequency(peer_y, rate)
    first = int(0.25 * rate) + 1
    diff_1s = float(np.abs(rail_y[:first] - peer_y[:first]).max())
    diff = float(np.abs(rail_y - peer_y).max())
    fig = {"amplitude_rail_m": a_r, "amplitude_peer_m": a_p, "frequency_rail_hz": f_r, "frequency_peer_hz": f_p,
           "max_difference_first_quarter_s_m": diff_1s, "max_difference_m": diff}
    bad = []
    if diff_1s > 0.01 * start:
        bad.append(f"largest difference of y over the first 0.25 s {diff_1s:.2e} m above 1 % of the {start} m start")
    if max(a_r, a_p) > 1e-4:
        if abs(a_p / a_r - 1.0) > 0.02:
            bad.append(f"amplitude {a_p:.4e} m against rail's {a_r:.4e} m")
        if f_r is None or f_p is None or abs(f_p / f_r - 1.0) > 0.02:
            bad.append(f"frequency {f_p} Hz against rail's {f_r} Hz")
    elif max(a_r, a_p) > 1e-6:
        bad.append(f"amplitudes {a_r:.2e} / {a_p:.2e} m: neither a decay below 1 um nor a cycle above 0.1 mm")
    elif diff > 0.02 * start:
        bad.append(f"largest difference of y {diff:.2e} m above 2 % of the {start} m start")
    return fig, bad


def peer(directory, methods=("Radau",), repeat=3):
    """Every check and timing: a dict for the results file (rows per speed
    and method) and the list of failures. `repeat`: runs per method, the
    best CPU time kept (a number, or a dict by method)."""
    d = Path(directory)
    rail = json.loads((d / "rail.json").read_text())
    table = Table(json.loads((d / "table.json").read_text()))
    ws = Wheelset(table, rail["axle_load_n"], rail["mu"])
    worst, bad = check_forces(rail, ws)
    rows = []
    rate, start = rail["rate_hz"], max(abs(x) for x in rail["start"])
    for run in rail["runs"]:
        rail_y = np.array(run["series"])[:, rail["y_index"]]
        for method in methods:
            best, sol, ode = math.inf, None, None
            for _ in range(repeat[method] if isinstance(repeat, dict) else repeat):
                ode = Ode(rail, ws, run)
                t = time.process_time()
                sol = integrate(ode, rail, method)
                best = min(best, time.process_time() - t)
            fig, why = compare(rail_y, sol.y[rail["y_index"]], rate, start)
            bad += [f"{run['speed_m_s'] * 3.6:.0f} km/h, {method}: {b}" for b in why]
            rows.append({"speed_kmh": round(run["speed_m_s"] * 3.6, 1), "method": method,
                         "rail_cpu_s": run["cpu_s"], "peer_cpu_s": best, "ratio": run["cpu_s"] / best,
                         "rail_steps": run["stats"]["steps"], "rail_rejected": run["stats"]["rejected"],
                         "rail_f_evals": run["stats"]["f_evals"], "rail_lu": run["stats"]["lu"],
                         "peer_f_evals": ode.evals, "peer_njev": int(sol.njev), "peer_nlu": int(sol.nlu),
                         **fig})
    return {"force_check": worst, "rows": rows, "rail": rail}, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--methods", default="Radau")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--coach", action="store_true", help="only the coach run of --coach-peer=SECONDS")
    args = ap.parse_args()
    if args.coach:
        r = coach(args.dir, args.methods.split(",")[0])
        print(r)
        start = max(abs(x) for x in json.loads((Path(args.dir) / "rail.json").read_text())["coach_peer"]["start"])
        bad = [f"{n}: y differs by {d:.2e} m over the first 0.25 s" for n, d, _ in r["differences_m"] if d > 0.01 * start]
        if bad:
            print("FAILED:\n  " + "\n  ".join(bad))
            sys.exit(1)
        return
    res, bad = peer(args.dir, tuple(args.methods.split(",")), args.repeat)
    print(f"force check (largest difference over W, W x 1 m, creepage): {res['force_check']}")
    for r in res["rows"]:
        print({k: (float(f"{v:.4g}") if isinstance(v, float) else v) for k, v in r.items()})
    if bad:
        print("FAILED:\n  " + "\n  ".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
