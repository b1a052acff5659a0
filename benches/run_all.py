#!/usr/bin/env python3
"""Every row of issue 21's table, rail against its peer in the same run on
the same inputs, written to one results file per bench in benches/results/
(machine, date, commit, load average before and after, one row per case,
the ratio). The numbers quoted in README.md and docs/*.md are rendered from
these files and checked against them by `cargo test` (tests/integration/docs.rs):

    cargo build --release
    pip install numpy scipy                 # the peers only; rail needs neither
    python3 benches/run_all.py [--only stability,sweep,...] [--skip-slow] [--note TEXT]
    RAIL_UPDATE_DOCS=1 cargo test --test integration docs_   # re-render the quoted tables

Benches (each a results file benches/results/NAME.json):

- stability: `rail stability` on trains of 1, 2, 4, 8 emu17 coaches
  (benches/make_train.py), the whole process (CPU time, user + system),
  against the scipy peer of benches/eigen_peer.py in process (the same grid
  20:400:20 km/h and the same 0.001 km/h tolerance; single-threaded BLAS).
- stability_fine: `rail stability models/emu17_x8.toml --speeds
  1:500:0.25km/h` (1,997 speeds), wall and CPU; no peer (target < 30 s).
- sweep: `rail sweep emu17 --output c.y --refine 0` (2000 log-spaced
  frequencies, 12 speeds), the whole process, against a numpy modal peer
  (benches/sweep_peer.py) on the same matrices, grid, spectrum and lags.
- simulate: `rail simulate emu17 --speed 80km/h --length 1km --output c.y`
  (the default files: CSV and plots), the whole process, against
  scipy.signal.lsim on the same state space and the same sampled inputs.
- contact: `rail contact s1002 uic60 --points 2000`, the whole process
  (plots and CSV included); no peer (target < 50 ms).
- decomposition: one 34 x 34 decomposition of emu17's A(100 km/h) with
  vectors and V^-1, criterion's median of `cargo bench --bench eigen --
  new_decompose`, against numpy eig + inv, best of 200 in process.
- nonlinear: the profile-contact ODE (issue 22 item 8).
  `examples/nonlinear_cpu_time.rs` (release, in process, CPU time):
  `WheelsetTable::build` of S1002/UIC60 (best of 10, target < 100 ms), the
  continuation's constant-speed run of models/wheelset_s1002.toml for 10 s
  at 100, 180 and 240 km/h from its 3 mm start with the states at 1 kHz
  (best of 10), and models/emu17_s1002.toml at 100 km/h from the same
  start, 100 s with Polach and 10 s with the model's FASTSIM (best of 3,
  target <= 2 s per 100 s, no peer); against benches/nonlinear_peer.py, the
  same equations in Python on the exported table, `scipy.integrate.solve_ivp`
  LSODA (best of 3), BDF and Radau (one run each) at rail's tolerances, its
  forces and runs checked against rail's (the peer's docstring).
- nonlinear_coach: the same for models/emu17_s1002.toml with Polach's law,
  5 s at 100 km/h from the 3 mm start (17 DOF, four profile wheelsets),
  rail best of 3 against one LSODA run of the peer (`--coach`).
- study: `rail study emu17 --vary k_px=2e5:2e6:10 --vary
  lambda_e=0.05:0.4:10` (100 critical speeds, default grid, 0.001 km/h),
  CPU per variant on 1 and 2 threads; no peer (target <= 4 ms CPU).

Times on a shared machine: CPU time is the like-for-like measure; the
load average before and after each bench is recorded in its file.
"""

import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benches" / "results"
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

try:
    import numpy as np
    import scipy.linalg as sla  # noqa: F401
    from scipy import signal
except ImportError:
    sys.exit("numpy and scipy are needed for the peers (pip install numpy scipy); nothing measured")

import eigen_peer  # noqa: E402
import make_train  # noqa: E402
import nonlinear_peer  # noqa: E402
import sweep_peer  # noqa: E402


def machine():
    cpu = "unknown"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name"):
                cpu = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return {"cpu": cpu, "nproc": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "scipy": __import__("scipy").__version__}


def commit():
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True,
                           cwd=ROOT).stdout.strip()
    return r.stdout.strip() + ("+dirty" if dirty else "")


def load():
    return [round(x, 2) for x in os.getloadavg()]


def cpu_of(cmd, cwd=ROOT):
    """(CPU seconds user + system, wall seconds, stdout) of a child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=cwd)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{r.stderr}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall, r.stdout


def write(name, command, columns, rows, note, load_before):
    RESULTS.mkdir(parents=True, exist_ok=True)
    doc = {
        "bench": name,
        "command": command,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": commit(),
        "machine": machine(),
        "load_average": {"before": load_before, "after": load()},
        "note": note,
        "columns": columns,
        "rows": rows,
    }
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")
    for r in rows:
        print("  ", r)


def bench_stability(rail, note):
    lb = load()
    speeds = "20:400:20"
    start, stop, step = (float(x) for x in speeds.split(":"))
    grid = [v / 3.6 for v in np.arange(start, stop + 0.5 * step, step)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1, 2, 4, 8):
            model = Path(tmp) / f"train_{n}.toml"
            model.write_text(make_train.train(n, model))
            m1 = eigen_peer.matrices(str(rail), model, 1.0)
            c, w, out = cpu_of([rail, "stability", model, "--speeds", f"{speeds}km/h", "--json", "--out",
                                Path(tmp) / "plots"])
            vc = json.loads(out)["critical_speed_m_s"]
            peer = eigen_peer.Peer(m1)
            t = time.process_time()
            onsets = eigen_peer.peer_stability(peer, grid, 0.001 / 3.6)
            t_peer = time.process_time() - t
            rows.append({"coaches": n, "dof": 17 * n, "rail_cpu_s": round(c, 3), "rail_wall_s": round(w, 3),
                         "peer_cpu_s": round(t_peer, 3), "ratio": round(c / t_peer, 2),
                         "critical_kmh_rail": round(vc * 3.6, 2) if vc else None,
                         "critical_kmh_peer": round(onsets[0] * 3.6, 2) if onsets else None, "target": "<= 0.5"})
    write("stability", f"rail stability TRAIN --speeds {speeds}km/h --json (whole process) vs scipy in process",
          [["coaches", "coaches"], ["dof", "DOF"], ["rail_cpu_s", "rail [s CPU]"], ["peer_cpu_s", "scipy [s CPU]"],
           ["ratio", "rail / scipy"], ["critical_kmh_rail", "v_crit rail [km/h]"],
           ["critical_kmh_peer", "v_crit scipy [km/h]"]], rows, note, lb)


def bench_stability_fine(rail, note):
    lb = load()
    with tempfile.TemporaryDirectory() as tmp:
        c, w, out = cpu_of([rail, "stability", "models/emu17_x8.toml", "--speeds", "1:500:0.25km/h", "--json",
                            "--out", tmp])
    vc = json.loads(out)["critical_speed_m_s"]
    write("stability_fine", "rail stability models/emu17_x8.toml --speeds 1:500:0.25km/h --json",
          [["case", "case"], ["rail_wall_s", "wall [s]"], ["rail_cpu_s", "CPU [s]"], ["json_bytes", "JSON [bytes]"],
           ["target", "target"]],
          [{"case": "emu17_x8, 1997 speeds", "rail_wall_s": round(w, 2), "rail_cpu_s": round(c, 2),
            "json_bytes": len(out), "critical_kmh": round(vc * 3.6, 2) if vc else None, "target": "< 30 s"}],
          note, lb)


def bench_sweep(rail, note):
    lb = load()
    speeds = "10:120:10km/h"
    args = ["sweep", "emu17", "--speeds", speeds, "--output", "c.y", "--refine", "0", "--json"]
    c, w, out = cpu_of([rail, *args])
    mine = json.loads(out)
    setup = sweep_peer.setup(str(rail), "emu17", "c.y", speeds)
    t = time.process_time()
    peer = sweep_peer.sweep(setup)
    t_peer = time.process_time() - t
    by_speed = dict(zip(mine["speeds_m_s"], mine["rms_displacement"]))
    rel = max(abs(p / by_speed[k["speed_m_s"]] - 1) for k, p in zip(setup, peer) if p and by_speed.get(k["speed_m_s"]))
    write("sweep", "rail sweep emu17 --speeds 10:120:10km/h --output c.y --refine 0 (whole process) vs numpy modal peer",
          [["case", "case"], ["rail_cpu_s", "rail [s CPU]"], ["peer_cpu_s", "numpy [s CPU]"], ["ratio", "rail / numpy"],
           ["max_rel_rms_difference", "RMS difference"], ["target", "target"]],
          [{"case": "emu17, 2000 f x 12 v", "rail_cpu_s": round(c, 3), "rail_wall_s": round(w, 3),
            "peer_cpu_s": round(t_peer, 3), "ratio": round(c / t_peer, 2),
            "max_rel_rms_difference": float(f"{rel:.1e}"), "target": "<= 0.2"}], note, lb)


def bench_simulate(rail, note):
    lb = load()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        npz = Path(tmp) / "run.npz"
        base = ["simulate", "emu17", "--speed", "80km/h", "--length", "1km", "--output", "c.y", "--out", tmp]
        c, w, _ = cpu_of([rail, *base])
        c_bin, w_bin, _ = cpu_of([rail, *base, "--no-csv", "--npz", npz])
        z = np.load(npz)
        ss = json.loads(cpu_of([rail, "statespace", "emu17", "--speed", "80km/h", "--outputs",
                                "c.y;vel(c.y);acc(c.y)", "--json"])[2])
        a, b0, cc, d0 = (np.array(ss[k]) for k in ("A", "B0", "C", "D0"))
        u = z["inputs__u_m"].T
        t_s = z["t_s"]
        best = None
        for _ in range(3):
            t = time.process_time()
            signal.lsim((a, b0, cc, d0), u, t_s, interp=True)
            dt = time.process_time() - t
            best = dt if best is None else min(best, dt)
    for case, cpu, wall in (("default files (CSV + 3 SVG)", c, w), ("--no-csv --npz", c_bin, w_bin)):
        rows.append({"case": case, "samples": int(len(t_s)), "rail_cpu_s": round(cpu, 3), "rail_wall_s": round(wall, 3),
                     "peer_cpu_s": round(best, 3), "ratio": round(cpu / best, 3), "target": "<= 0.1"})
    write("simulate", "rail simulate emu17 --speed 80km/h --length 1km --output c.y (whole process) vs scipy lsim",
          [["case", "case"], ["samples", "samples"], ["rail_cpu_s", "rail [s CPU]"], ["peer_cpu_s", "lsim [s CPU]"],
           ["ratio", "rail / lsim"], ["target", "target"]], rows, note, lb)


def bench_contact(rail, note):
    lb = load()
    with tempfile.TemporaryDirectory() as tmp:
        c, w, _ = cpu_of([rail, "contact", "s1002", "uic60", "--points", "2000", "--out", tmp])
    write("contact", "rail contact s1002 uic60 --points 2000 (whole process, plots and CSV included)",
          [["case", "case"], ["rail_cpu_s", "CPU [s]"], ["rail_wall_s", "wall [s]"], ["target", "target"]],
          [{"case": "S1002 / UIC60, 2000 shifts", "rail_cpu_s": round(c, 3), "rail_wall_s": round(w, 3),
            "target": "< 0.05 s (the sweep)"}], note, lb)


def bench_decomposition(rail, note):
    lb = load()
    subprocess.run(["cargo", "bench", "--bench", "eigen", "--", "--warm-up-time", "1", "--measurement-time", "3",
                    "new_decompose"], cwd=ROOT, check=True, capture_output=True)
    est = next((TARGET / "criterion").rglob("new_decompose/new/estimates.json"))
    rail_us = json.loads(est.read_text())["median"]["point_estimate"] / 1e3
    a = eigen_peer.Peer(eigen_peer.matrices(str(rail), ROOT / "models" / "emu17.toml", 1.0)).a(100 / 3.6)
    best = float("inf")
    for _ in range(200):
        t = time.perf_counter()
        _w, vr = np.linalg.eig(a)
        np.linalg.inv(vr)
        best = min(best, time.perf_counter() - t)
    write("decomposition", "cargo bench --bench eigen -- new_decompose (median) vs numpy eig + inv (best of 200)",
          [["case", "case"], ["rail_us", "rail [us]"], ["peer_us", "numpy [us]"], ["ratio", "rail / numpy"],
           ["target", "target"]],
          [{"case": "emu17 A(100 km/h), 34 x 34", "rail_us": round(rail_us, 1), "peer_us": round(best * 1e6, 1),
            "ratio": round(rail_us / (best * 1e6), 2), "target": "<= 0.7"}], note, lb)


def bench_nonlinear(rail, note):
    lb = load()
    methods = ("LSODA", "BDF", "Radau")
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["cargo", "run", "--release", "--example", "nonlinear_cpu_time", "--", tmp, "--coach=100",
                        "--coach-fastsim=10"], cwd=ROOT, check=True, capture_output=True)
        res, bad = nonlinear_peer.peer(tmp, methods, {"LSODA": 3, "BDF": 1, "Radau": 1})
    if bad:
        sys.exit("nonlinear peer disagrees with rail:\n  " + "\n  ".join(bad))
    rail_doc = res["rail"]
    rows = [{"case": "S1002/UIC60 table build (1213 states)", "rail_cpu_s": round(rail_doc["table_build_cpu_s"], 4),
             "target": "< 0.1 s"}]
    by_speed = {}
    for r in res["rows"]:
        by_speed.setdefault(r["speed_kmh"], []).append(r)
    for v, rs in by_speed.items():
        peer = {r["method"]: r for r in rs}
        fastest = min(rs, key=lambda r: r["peer_cpu_s"])
        lead = peer["LSODA"]
        rows.append({
            "case": f"wheelset_s1002, 10 s at {v:g} km/h", "rail_cpu_s": round(lead["rail_cpu_s"], 4),
            **{f"{m.lower()}_cpu_s": round(peer[m]["peer_cpu_s"], 3) for m in methods},
            "ratio": round(lead["rail_cpu_s"] / fastest["peer_cpu_s"], 4), "fastest": fastest["method"],
            "amplitude_rail_mm": round(lead["amplitude_rail_m"] * 1e3, 4),
            "amplitude_peer_mm": round(lead["amplitude_peer_m"] * 1e3, 4),
            "frequency_rail_hz": None if lead["frequency_rail_hz"] is None else round(lead["frequency_rail_hz"], 3),
            "frequency_peer_hz": None if lead["frequency_peer_hz"] is None else round(lead["frequency_peer_hz"], 3),
            "rail_steps": lead["rail_steps"], "rail_rejected": lead["rail_rejected"],
            "rail_f_evals": lead["rail_f_evals"], "peer_f_evals": {m: peer[m]["peer_f_evals"] for m in methods},
            "target": "-"})
    # The item-8 row again at atol 1e-5 (docs/simulation.md, "What the
    # tolerances cost": the same flange cycle to 1 um and 0.02 %).
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["cargo", "run", "--release", "--example", "nonlinear_cpu_time", "--", tmp, "--coach=100",
                        "--only-coach", "--atol=1e-5"], cwd=ROOT, check=True, capture_output=True)
        loose = json.loads((Path(tmp) / "rail.json").read_text())
    for doc, label in ((rail_doc, ""), (loose, ", atol 1e-5")):
        for c in doc.get("coach", []):
            law = "Polach" if "Polach" in c["law"] else "FASTSIM" if "FASTSIM" in c["law"] else c["law"]
            rows.append({"case": f"emu17_s1002 ({law}), {c['duration_s']:g} s at 100 km/h{label}",
                         "rail_cpu_s": round(c["cpu_s"], 3),
                         "rail_steps": c["stats"]["steps"], "rail_rejected": c["stats"]["rejected"],
                         "amplitude_rail_mm": round(c["lead_amplitude_last_2s_m"] * 1e3, 3),
                         "frequency_rail_hz": None if c.get("lead_frequency_hz") is None
                         else round(c["lead_frequency_hz"], 3),
                         "target": "<= 2 s per 100 s"})
    fc = res["force_check"]
    write("nonlinear", "cargo run --release --example nonlinear_cpu_time (in process) vs "
          "benches/nonlinear_peer.py (solve_ivp, in process)",
          [["case", "case"], ["rail_cpu_s", "rail [s CPU]"], ["lsoda_cpu_s", "LSODA [s CPU]"],
           ["bdf_cpu_s", "BDF [s CPU]"], ["radau_cpu_s", "Radau [s CPU]"], ["ratio", "rail / fastest"],
           ["amplitude_rail_mm", "amplitude rail [mm]"], ["amplitude_peer_mm", "amplitude LSODA [mm]"],
           ["frequency_rail_hz", "f rail [Hz]"], ["frequency_peer_hz", "f LSODA [Hz]"], ["target", "target"]],
          rows, (note + " " if note else "") + f"Peer forces within {max(fc.values()):.0e} of rail's (over W, "
          "W x 1 m, creepage) at the 14 exported states.", lb)


def bench_nonlinear_coach(rail, note):
    """The coach emu17_s1002 (Polach) against the same peer for 5 s."""
    lb = load()
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["cargo", "run", "--release", "--example", "nonlinear_cpu_time", "--", tmp,
                        "--coach-peer=5", "--only-coach"], cwd=ROOT, check=True, capture_output=True)
        r = nonlinear_peer.coach(tmp, "LSODA")
    worst = max(d for _, d, _ in r["differences_m"])
    if worst > 3e-5:
        sys.exit(f"nonlinear coach peer disagrees with rail: {r['differences_m']}")
    write("nonlinear_coach", "cargo run --release --example nonlinear_cpu_time -- DIR --coach-peer=5 (in process) vs "
          "benches/nonlinear_peer.py --coach (solve_ivp LSODA, in process)",
          [["case", "case"], ["rail_cpu_s", "rail [s CPU]"], ["peer_cpu_s", "LSODA [s CPU]"], ["ratio", "rail / LSODA"],
           ["max_difference_um", "largest y difference [um]"]],
          [{"case": "emu17_s1002 (Polach), 5 s at 100 km/h", "rail_cpu_s": round(r["rail_cpu_s"], 3),
            "peer_cpu_s": round(r["peer_cpu_s"], 2), "ratio": round(r["ratio"], 4),
            "max_difference_um": round(max(d for _, _, d in r["differences_m"]) * 1e6, 1),
            "rail_steps": r["rail_stats"]["steps"], "rail_rejected": r["rail_stats"]["rejected"],
            "peer_nfev": r["peer_nfev"]}],
          (note + " " if note else "") + "Rail best of 3, the peer one run; the four wheelsets' y over the whole run.",
          lb)


def bench_study(rail, note):
    lb = load()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for jobs in (1, 2):
            c, w, _ = cpu_of([rail, "study", "emu17", "--vary", "k_px=2e5:2e6:10", "--vary", "lambda_e=0.05:0.4:10",
                              "--jobs", jobs, "--plot", Path(tmp) / "s.svg"])
            rows.append({"threads": jobs, "variants": 100, "rail_wall_s": round(w, 2), "rail_cpu_s": round(c, 2),
                         "cpu_ms_per_variant": round(c * 10, 1), "target": "<= 4"})
    write("study", "rail study emu17 --vary k_px=2e5:2e6:10 --vary lambda_e=0.05:0.4:10 --jobs N",
          [["threads", "threads"], ["rail_wall_s", "wall [s]"], ["rail_cpu_s", "CPU [s]"],
           ["cpu_ms_per_variant", "CPU per variant [ms]"], ["target", "target [ms]"]], rows, note, lb)


def bench_assembly(rail, note):
    """The criterion benches of benches/assembly.rs (generated, hand-written
    and runtime assembly; modes and receptances fixed vs dynamic), medians."""
    lb = load()
    subprocess.run(["cargo", "bench", "--bench", "assembly", "--", "--warm-up-time", "1", "--measurement-time", "2"],
                   cwd=ROOT, check=True, capture_output=True)
    crit = TARGET / "criterion"

    def us(group, name):
        return json.loads((crit / group / name / "new" / "estimates.json").read_text())["median"]["point_estimate"] / 1e3

    rows = [{"benchmark": f"{g} / {n}", "median_us": round(us(g, n), 3)} for g, n in [
        ("assembly", "generated"), ("assembly", "generated_all"), ("assembly", "generated_in_place"),
        ("assembly", "zero_fill_floor"), ("assembly", "hand_written"), ("assembly", "runtime"),
        ("modes", "fixed"), ("modes", "dynamic"),
        ("receptance_sweep_1000", "fixed"), ("receptance_sweep_1000", "dynamic")]]
    write("assembly", "cargo bench --bench assembly (criterion medians)",
          [["benchmark", "benchmark"], ["median_us", "median [us]"]], rows, note, lb)


BENCHES = {
    "assembly": bench_assembly,
    "stability": bench_stability,
    "stability_fine": bench_stability_fine,
    "sweep": bench_sweep,
    "simulate": bench_simulate,
    "contact": bench_contact,
    "decomposition": bench_decomposition,
    "study": bench_study,
    "nonlinear": bench_nonlinear,
    "nonlinear_coach": bench_nonlinear_coach,
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rail", default=str(TARGET / "release" / "rail"))
    ap.add_argument("--only", default=",".join(BENCHES))
    ap.add_argument("--skip-slow", action="store_true", help="leave out stability_fine (minutes)")
    ap.add_argument("--note", default="", help="recorded in every results file (e.g. 'machine loaded by builds')")
    args = ap.parse_args()
    if not Path(args.rail).exists():
        sys.exit(f"no binary at {args.rail}: run `cargo build --release` first")
    for name in args.only.split(","):
        if args.skip_slow and name == "stability_fine":
            continue
        print(f"== {name}")
        BENCHES[name](Path(args.rail), args.note)


if __name__ == "__main__":
    main()
