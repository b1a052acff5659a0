"""`Model.simulate` against `rail simulate`: the same library job
(rail_core::simulate::job::simulate) on the same synthesized track.

For a model file the CLI steps on the runtime matrices, as the package
does, so its `--npz` arrays (float64, written bit for bit) must equal the
package's exactly. For the built-in coaches the CLI steps on the
compiled-in (generated, fixed-size) matrices instead. The two paths may
differ by the round-off of evaluating the same expressions and of products
on fixed vs dynamic matrices; on emu17 they were measured bit-identical
(2026-12-20), and the test allows 1e-12 of each channel's peak, a few
hundred ulps of accumulated round-off over the stepping.
"""

import csv
import re
import shutil

import numpy as np
import pytest

import rail
from conftest import ROOT, run_cli

KMH = 1 / 3.6
OUTS = ["c.y", "c.y@7,0,-1.2", "w1.yaw"]


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    """emu17 as a model file (not the built-in name), so that the CLI takes
    the runtime (dynamic) path that the package takes."""
    p = tmp_path_factory.mktemp("sim") / "coach.toml"
    shutil.copy(ROOT / "models" / "emu17.toml", p)
    return p


def cli_simulate(tmp_path, model, *args):
    npz = tmp_path / "run.npz"
    r = run_cli("simulate", model, "--npz", npz, "--out", tmp_path / "out", *args)
    return dict(np.load(npz)), r.stdout, tmp_path / "out" / "simulation.csv"


def read_csv(path):
    """The CLI's CSV by column name (the unit dropped); a point output's
    name holds commas, so its header cell is quoted (RFC 4180)."""
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {re.sub(r" \[.*\]$", "", h): data[:, k] for k, h in enumerate(header)}


def channel_names(d):
    return [f"{o}:{q}" for o, q in zip(d["channels"]["output"], d["channels"]["quantity"])]


def test_linear_equals_the_cli_exactly(tmp_path, model_file):
    args = ["--speed", "80km/h", "--length", "600m", "--seed", "7"] + [a for o in OUTS for a in ("--output", o)]
    cli, text, csv_path = cli_simulate(tmp_path, model_file, *args)
    py = rail.Model.load(str(model_file)).simulate(80 * KMH, length=600.0, seed=7, outputs=OUTS)
    assert py["path"] == "linear (dynamic)"
    assert channel_names(py) == [f"{o}:{q}" for o in OUTS for q in ("displacement", "velocity", "acceleration")]
    for key in ["t_s", "record_period_m", "record_rms_m", "band_rms_m", "speed_m_s", "step_s"]:
        np.testing.assert_array_equal(py[key], cli[key], err_msg=key)
    for key in ["values", "rms", "peak"]:
        np.testing.assert_array_equal(py["channels"][key], cli["channels__" + key], err_msg=key)
    for key in ["u_m", "du_m_s", "lag_s"]:
        np.testing.assert_array_equal(py["inputs"][key], cli["inputs__" + key], err_msg=key)
    for key in ["n_mv", "a_p95_m_s2", "blocks", "sperling_wz"]:
        np.testing.assert_array_equal(py["comfort"][key], cli["comfort__" + key], err_msg=key)
    # 600 m at 80 km/h is 27 s: five 5-s blocks of comfort for each
    # translational output; none for the yaw angle.
    assert py["comfort"]["output"] == ["c.y", "c.y@7,0,-1.2"] and (py["comfort"]["blocks"] == 5).all()
    # N_MV as the terminal summary prints it (3 decimals).
    shown = [float(x) for x in re.findall(r"N_MV \(y only\) = ([0-9.]+)", text)]
    np.testing.assert_array_equal(np.round(py["comfort"]["n_mv"], 3), shown)
    # The CSV columns are the channels in their shortest round-trip form:
    # read back, they are the same doubles.
    table = read_csv(csv_path)
    np.testing.assert_array_equal(table["t"], py["t_s"])
    for k, name in enumerate(channel_names(py)):
        np.testing.assert_array_equal(table[name.replace(":", "_")], py["channels"]["values"][k], err_msg=name)
    # The RMS is the root mean square of the returned history.
    v = py["channels"]["values"]
    np.testing.assert_allclose(py["channels"]["rms"], np.sqrt((v ** 2).mean(axis=1)), rtol=1e-12)


def test_builtin_coach_within_round_off_of_the_generated_path(tmp_path, emu17):
    cli, _, _ = cli_simulate(tmp_path, "emu17", "--speed", "100km/h", "--length", "400m", "--output", "c.y")
    py = emu17.simulate(100 * KMH, length=400.0, outputs="c.y")
    np.testing.assert_array_equal(py["inputs"]["u_m"], cli["inputs__u_m"])  # the track does not depend on the stepping path
    got, want = py["channels"]["values"], cli["channels__values"]
    scale = np.abs(want).max(axis=1, keepdims=True)
    assert (np.abs(got - want) <= 1e-12 * scale).all()
    np.testing.assert_allclose(py["channels"]["rms"], cli["channels__rms"], rtol=1e-12)


def test_seed_and_amplitudes(emu17):
    a = emu17.simulate(60 * KMH, length=300.0, seed=3, amplitudes="rayleigh")
    b = emu17.simulate(60 * KMH, length=300.0, seed=3, amplitudes="rayleigh")
    c = emu17.simulate(60 * KMH, length=300.0, seed=4, amplitudes="rayleigh")
    np.testing.assert_array_equal(a["channels"]["values"], b["channels"]["values"])
    assert not np.array_equal(a["inputs"]["u_m"], c["inputs"]["u_m"])
    # Deterministic amplitudes: the record's RMS is the spectrum's band RMS
    # over the whole period (synthesis by exact band power).
    d = emu17.simulate(60 * KMH, length=300.0)
    assert d["record_rms_m"] == pytest.approx(d["band_rms_m"], rel=1e-9)


def test_nonlinear_equals_the_cli_exactly(tmp_path, model_file):
    args = ["--speed", "90km/h", "--length", "120m", "--nonlinear", "--mu", "0.3",
            "--flange-clearance", "9mm", "--flange-stiffness", "50kN/mm", "--output", "w1.y"]
    cli, text, _ = cli_simulate(tmp_path, model_file, *args)
    py = rail.Model.load(str(model_file)).simulate(
        90 * KMH, length=120.0, nonlinear=True, mu=0.3, flange_clearance="9mm", flange_stiffness=5e7, outputs="w1.y"
    )
    assert py["path"] == "nonlinear"
    np.testing.assert_array_equal(py["t_s"], cli["t_s"])
    np.testing.assert_array_equal(py["channels"]["values"], cli["channels__values"])
    np.testing.assert_array_equal(py["inputs"]["u_m"], cli["inputs__u_m"])
    steps = int(re.search(r"nonlinear: (\d+) steps", text).group(1))
    assert py["nonlinear"]["steps"] == steps
    # The contact options as numbers in SI or parameter names: the same run.
    m = rail.Model.load(str(model_file))
    n_w = m.parameters["N_w"]["value"]
    again = m.simulate(90 * KMH, length=120.0, nonlinear=True, mu=0.3, flange_clearance="9mm",
                       flange_stiffness="50kN/mm", normal_load=n_w, contact_half_distance="l_0", outputs=["w1.y"])
    np.testing.assert_array_equal(again["channels"]["values"], py["channels"]["values"])
    # 0.009 m is not bit-equal to "9mm" (9 x 0.001): the adaptive steps
    # differ, and the run agrees to the integrator's tolerance, not exactly.
    near = m.simulate(90 * KMH, length=120.0, nonlinear=True, mu=0.3, flange_clearance=0.009,
                      flange_stiffness=5e7, outputs="w1.y")
    scale = np.abs(py["channels"]["values"]).max(axis=1, keepdims=True)
    assert (np.abs(near["channels"]["values"] - py["channels"]["values"]) <= 1e-4 * scale).all()


def test_simulate_errors(emu17):
    with pytest.raises(rail.RailError, match="expected a finite speed > 0"):
        emu17.simulate(-10.0)
    with pytest.raises(rail.RailError, match="expected a track length > 0"):
        emu17.simulate(20.0, length=0.0)
    with pytest.raises(rail.RailError, match="needs --mu"):
        emu17.simulate(20.0, nonlinear=True)
    with pytest.raises(rail.RailError, match="go together"):
        emu17.simulate(20.0, nonlinear=True, mu=0.3, flange_clearance=0.009)
    with pytest.raises(rail.RailError, match="parameter 'N_w' has dimension"):
        emu17.simulate(20.0, nonlinear=True, mu=0.3, contact_half_distance="N_w")
    with pytest.raises(rail.RailError, match="not asymptotically stable"):
        emu17.simulate(200 * KMH, length=100.0)
    with pytest.raises(rail.RailError, match="no-such-psd"):
        emu17.simulate(20.0, psd="no-such-psd")
    with pytest.raises(rail.RailError, match="no such DOF"):
        emu17.simulate(20.0, outputs="c.q")
    with pytest.raises(rail.RailError, match="expected 'periodic' or 'rest'"):
        emu17.simulate(20.0, start="later")
    with pytest.raises(rail.RailError, match="rate/2"):
        emu17.simulate(20.0, rate=80.0)
