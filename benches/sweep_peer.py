#!/usr/bin/env python3
"""A numpy modal peer of `rail sweep` (issue 21): the RMS displacement of one
output versus speed, what an engineer's script does with numpy.

Setup (not timed): per speed the matrices of `rail matrices --json` and the
frequency grid, input PSD and lags of `rail response --refine 0 --json`
(the same 2000 log-spaced frequencies, the same track spectrum seen at the
speed). Timed (`sweep`): per speed A(v) = [0 I; -M^-1 K, -M^-1 C], one
`numpy.linalg.eig` and `inv` of the eigenvectors, the modal receptances of
the output to each input at every frequency in one vectorized expression,
`H_i(w) = sum_k (c V)_k ((V^-1 B)_ki + i w (V^-1 B_rate)_ki) / (i w - lambda_k)`,
the inputs combined with their lags, `S_x = |sum_i H_i e^{-i w tau_i}|^2 S_u`,
and the RMS by the same power-law/trapezoid rule as rail
(rail_core::linalg::quadrature::integrate).

    python3 benches/sweep_peer.py [target/release/rail]   # prints its RMS beside rail's
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def run(rail, *args):
    return json.loads(subprocess.run([rail, *args, "--json"], check=True, capture_output=True, text=True,
                                     cwd=ROOT).stdout)


def speeds_of(spec):
    body, unit = spec[:-4], spec[-4:]
    assert unit == "km/h", spec
    a, b, s = (float(x) for x in body.split(":"))
    return [f"{v:g}km/h" for v in np.arange(a, b + 0.5 * s, s)]


def setup(rail, model, output, speeds):
    cases = []
    for v in speeds_of(speeds):
        m = run(rail, "matrices", model, "--speed", v)
        try:
            r = run(rail, "response", model, "--speed", v, "--output", output, "--refine", "0")
        except subprocess.CalledProcessError:
            # Above the critical speed: no stationary response (rail says so
            # for that row; the peer's eigenvalue check would too).
            continue
        c = np.zeros(len(m["dofs"]))
        c[m["dofs"].index(output)] = 1.0
        cases.append({
            "M": np.array(m["M"]), "C": np.array(m["C"]), "K": np.array(m["K"]), "B": np.array(m["B"]),
            "B_rate": np.array(m["B_rate"]), "c": c, "f": np.array(r["f_hz"]), "su": np.array(r["input_psd"]),
            "lags": np.array(r["lags_s"]), "rail_rms": r["rms_displacement"], "speed_m_s": r["speed_m_s"],
        })
    return cases


def integrate(f, y):
    """rail_core::linalg::quadrature::integrate: power law per interval where
    both ends are > 0 and the log-log slope is within 6, else trapezoid."""
    a, b, ya, yb = f[:-1], f[1:], y[:-1], y[1:]
    lin = 0.5 * (b - a) * (ya + yb)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = b / a
        p = np.log(yb / ya) / np.log(r)
        e = p + 1.0
        part = np.where(np.abs(e) < 1e-9, ya * a * np.log(r), ya * a * (r ** e - 1.0) / e)
    ok = (a > 0) & (ya > 0) & (yb > 0) & (np.abs(p) <= 6.0) & np.isfinite(part)
    return float(np.sum(np.where(ok, part, lin)))


def sweep(cases):
    out = []
    for k in cases:
        n = k["M"].shape[0]
        minv = np.linalg.inv(k["M"])
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -minv @ k["K"]
        a[n:, n:] = -minv @ k["C"]
        bu = np.vstack([np.zeros_like(k["B"]), minv @ k["B"]])
        br = np.vstack([np.zeros_like(k["B_rate"]), minv @ k["B_rate"]])
        lam, v = np.linalg.eig(a)
        if lam.real.max() > 0:
            out.append(None)
            continue
        vinv = np.linalg.inv(v)
        cv = np.concatenate([k["c"], np.zeros(n)]) @ v
        pu, pr = vinv @ bu, vinv @ br
        w = 2 * np.pi * k["f"]
        d = cv[None, :] / (1j * w[:, None] - lam[None, :])
        h = d @ pu + (1j * w)[:, None] * (d @ pr)
        combined = (h * np.exp(-1j * w[:, None] * k["lags"][None, :])).sum(axis=1)
        sx = np.abs(combined) ** 2 * k["su"]
        out.append(np.sqrt(integrate(k["f"], sx)))
    return out


if __name__ == "__main__":
    rail = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "rail")
    cases = setup(rail, "emu17", "c.y", "10:100:10km/h")
    for k, rms in zip(cases, sweep(cases)):
        print(f"numpy {rms:.6e} m, rail {k['rail_rms']:.6e} m, ratio {rms / k['rail_rms']:.6f}")
