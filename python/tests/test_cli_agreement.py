"""One result, three views: for every command the package shares with the
CLI, `rail ... --json`, the `--npz` arrays and the package's dict hold the
same keys and the same values (conftest.assert_views_agree).

Both front ends call the same rail-core job on the same inputs and render
its one result type through one mapping (rail_core::export::tree); serde_json
prints every f64 in its shortest round-trip form, so the numbers agree
bit for bit (NaN == NaN: a value missing in JSON, `null`, is NaN in the
arrays). Keys that hold wall times differ between two runs and are left out.
"""

import numpy as np
import pytest

import rail
from conftest import assert_views_agree, cli_json, flat_dict, run_cli

KMH = 1 / 3.6
SPEEDS = "20:300:20km/h"
SPEED_GRID = np.arange(20, 301, 20) * KMH
TIMES = ("seconds", "notes", "nonlinear__seconds")


def both(tmp_path, *args):
    npz = tmp_path / "r.npz"
    return cli_json(*args, "--npz", npz), npz


def drop(d, keys=TIMES):
    return {k: v for k, v in d.items() if k not in keys}


def test_matrices(emu17, tmp_path):
    j, npz = both(tmp_path, "matrices", "emu17", "--speed", "100km/h")
    assert_views_agree(j, emu17.matrices(100 * KMH), npz)
    np.testing.assert_array_equal(np.array(j["K_contact"]) + np.array(j["K_suspension"]), np.array(j["K"]))


def test_parameters_and_overrides(emu17):
    j = cli_json("matrices", "emu17", "--speed", "100km/h", "--set", "k_px=1.5e6", "--set", "lambda_e=0.2")
    m = emu17.with_params(k_px=1.5e6, lambda_e=0.2)
    np.testing.assert_array_equal(m.matrices(100 * KMH)["K"], np.array(j["K"]))
    assert m.parameters["k_px"]["value"] == 1.5e6 and m.parameters["k_px"]["overridden"]
    assert emu17.parameters["k_px"]["unit"] == "N/m" and emu17.parameters["k_px"]["source"]
    # The original model is unchanged (models are immutable).
    assert emu17.parameters["k_px"]["value"] != 1.5e6


def test_natural_modes(emu17, tmp_path):
    j, npz = both(tmp_path, "modes", "emu17")
    py = emu17.modes()
    assert_views_agree(j, py, npz)
    assert py["modes"]["shape"].shape == (17, 17)


def test_damped(emu17, tmp_path):
    j, npz = both(tmp_path, "damped", "emu17", "--speed", "120km/h")
    py = emu17.damped(120 * KMH)
    assert_views_agree(j, py, npz)
    assert py["unstable"] == 1.0 and py["modes"]["shape"].dtype == complex


def test_stability(emu17, tmp_path):
    j, npz = both(tmp_path, "stability", "emu17", "--speeds", SPEEDS, "--out", tmp_path, "--shapes-at", "100km/h")
    py = emu17.stability(SPEED_GRID, shapes_at=[100 * KMH])
    assert_views_agree(j, py, npz)
    assert emu17.critical_speed(SPEED_GRID) == j["critical_speed_m_s"]
    n = len(emu17.dofs)
    assert py["tracks"]["eigenvalue"].shape == (len(SPEED_GRID), 2 * n)
    assert py["shapes_at"]["modes"]["shape"].shape[-1] == n
    # emu17 hunts above about 106 km/h and is still unstable at 300 km/h:
    # one interval from the critical speed, open at the top of the grid.
    iv = py["intervals"]
    assert iv["from_m_s"].tolist() == [j["critical_speed_m_s"]] and np.isnan(iv["to_m_s"]).all()


def test_response(emu17, tmp_path):
    j, npz = both(tmp_path, "response", "emu17", "--speed", "80km/h", "--output", "c.y@7,0,-1.2")
    py = emu17.response("fra5-alignment", 80 * KMH, output="c.y@7,0,-1.2")
    assert_views_agree(j, py, npz)
    assert j["weighting"] == "Wd" and j["ride_axis"] == "lateral"


def test_sweep(emu17, tmp_path):
    j, npz = both(tmp_path, "sweep", "emu17", "--speeds", "40:120:40km/h")
    py = emu17.sweep("fra5-alignment", np.array([40, 80, 120]) * KMH)
    assert_views_agree(j, py, npz)
    assert j["stable"] == [True, True, False], "120 km/h is above emu17's critical speed (about 106 km/h)"
    assert np.isnan(py["rms_acceleration"][2]) and "not asymptotically stable" in py["message"][2]


def test_sensitivity(emu17, tmp_path):
    j, npz = both(tmp_path, "sensitivity", "emu17")
    assert_views_agree(j, emu17.sensitivity("modes"), npz)
    j, npz = both(tmp_path, "sensitivity", "emu17", "--of", "critical-speed", "--speeds", SPEEDS)
    assert_views_agree(j, emu17.sensitivity("critical_speed", speeds=SPEED_GRID), npz)


def test_statespace(emu17, tmp_path):
    outs = "c.y;acc(c.y@7,0,-1.2);vel(w1.yaw)"
    j, npz = both(tmp_path, "statespace", "emu17", "--speed", "100km/h", "--outputs", outs)
    py = emu17.statespace(100 * KMH, outs.split(";"))
    assert_views_agree(j, py, npz)
    assert py["outputs"] == outs.split(";")


def test_study(emu17, tmp_path):
    j, npz = both(
        tmp_path, "study", "emu17", "--vary", "k_px=2e5:2e6:3", "--vary", "lambda_e=0.05:0.4:2",
        "--speeds", SPEEDS, "--plot", tmp_path / "s.svg",
    )
    py = emu17.study({"k_px": "2e5:2e6:3", "lambda_e": "0.05:0.4:2"}, speeds=SPEED_GRID)
    assert_views_agree(drop(j), drop(py))
    z = np.load(npz)
    for k in ["k_px", "lambda_e", "critical_speed_m_s", "hunting_frequency_hz"]:
        np.testing.assert_array_equal(z[k], py[k], err_msg=k)
    assert len(py["note"]) == 6
    assert (tmp_path / "s.svg").stat().st_size > 1000


def test_fit(emu17, tmp_path):
    """docs/fit.md's worked example: six parameters from ten synthetic
    frequencies (docs/examples/emu17_modal.toml) through both front ends."""
    from conftest import ROOT

    data = str(ROOT / "docs" / "examples" / "emu17_modal.toml")
    vary = ["J_cz", "J_cx", "k_sy", "J_bz", "k_px", "k_py"]
    j, npz = both(tmp_path, "fit", "emu17", "--data", data, "--vary", ",".join(vary),
                  "--write", tmp_path / "m.toml", "--plots", tmp_path)
    py = emu17.fit(data, vary)
    assert_views_agree(drop(j), drop(py))
    assert py["converged"] and py["measured_values"] == 10
    z = np.load(npz)
    np.testing.assert_array_equal(z["parameters__fitted_value_si"], py["parameters"]["fitted_value_si"])


def test_frf(emu17, tmp_path):
    j, npz = both(tmp_path, "frf", "emu17", "--speed", "80km/h", "--input", "w1.u", "--plot", tmp_path / "f.svg")
    z = np.load(npz)
    h = emu17.frf(80 * KMH, j["output"], z["f_hz"], input="w1.u")
    np.testing.assert_array_equal(h, z["H"])
    np.testing.assert_array_equal(z["H"], np.array(j["H"])[:, 0] + 1j * np.array(j["H"])[:, 1])
    np.testing.assert_array_equal(emu17.frf(80 * KMH, j["output"], z["f_hz"][:5])[:, 0], h[:5])


def test_frf_against_numpy(emu17):
    """The receptance from the package against numpy's own complex solve of
    (K - w^2 M + i w C) H = B + i w B_rate on the package's matrices:
    independent linear algebra (LAPACK vs nalgebra); 1e-9 relative covers
    the round-off of an LU on matrices with condition numbers up to 1e6."""
    v, f = 90 * KMH, np.array([0.5, 1.3, 6.0])
    mats = emu17.matrices(v)
    row = emu17.dofs.index("c.y")
    h = emu17.frf(v, "c.y", f)
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        z = np.array(mats["K"]) - w * w * np.array(mats["M"]) + 1j * w * np.array(mats["C"])
        want = np.linalg.solve(z, np.array(mats["B"]) + 1j * w * np.array(mats["B_rate"]))[row]
        np.testing.assert_allclose(h[k], want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_track(tmp_path):
    j, npz = both(tmp_path, "track", "fra5-alignment", "--band", "0.024:0.333", "--plot", tmp_path / "t.svg")
    t = rail.track("fra5-alignment")
    assert_views_agree(j, t.table(0.024, 0.333), npz)
    assert t.band_rms(0.024, 0.333) == j["band_rms_m"]
    assert t.psd([j["wavenumber_cycles_per_m"][0]])[0] == j["psd_m2_per_cycle_per_m"][0]
    with pytest.raises(rail.RailError):
        rail.track("no-such-spectrum")


def test_simulate(tmp_path):
    """A model file (the runtime path the package takes), 150 m at 80 km/h."""
    import shutil

    from conftest import ROOT

    f = tmp_path / "coach.toml"
    shutil.copy(ROOT / "models" / "emu17.toml", f)
    j, npz = both(tmp_path, "simulate", f, "--speed", "80km/h", "--length", "150m", "--out", tmp_path / "o")
    py = rail.Model.load(str(f)).simulate(80 * KMH, length=150.0)
    assert_views_agree(j, py, npz)


def test_simulate_on_profiles(tmp_path):
    """A model on profiles, nonlinear: the whole-track run on a straight
    track (as `rail simulate --nonlinear` runs it), here on FASTSIM instead
    of the file's Polach, 20 m at 100 km/h of the FRA class 6 alignment."""
    from conftest import ROOT

    f = str(ROOT / "models" / "wheelset_s1002.toml")
    j, npz = both(tmp_path, "simulate", f, "--nonlinear", "--speed", f"{100 * KMH!r}m/s", "--length", "20m", "--psd",
                  "fra6-alignment", "--output", "w.y", "--creep", "fastsim", "--out", tmp_path / "o")
    model = rail.Model.load(f)
    py = model.simulate(100 * KMH, psd="fra6-alignment", length=20.0, outputs="w.y", nonlinear=True, creep="fastsim")
    assert_views_agree(j, py, npz)
    assert "FASTSIM (Kalker 1982)" in py["contact"][0]
    assert py["track"].startswith("straight, 20 m, alignment fra6-alignment")
    with pytest.raises(Exception, match="it needs nonlinear=True"):
        model.simulate(100 * KMH, length=20.0, creep="fastsim")
    with pytest.raises(Exception, match="f_min"):
        model.simulate(100 * KMH, length=20.0, nonlinear=True, f_min=0.0)


def test_hunting(tmp_path):
    args = ["hunting", "models/wheelset_restrained.toml", "--from", "400km/h", "--to", "300km/h", "--ramp-rate",
            "20km/h", "--mu", "0.3", "--flange-clearance", "0.008", "--flange-stiffness", "1e7", "--out", tmp_path]
    from conftest import ROOT

    j, npz = both(tmp_path, *[str(a).replace("models/", str(ROOT / "models") + "/") for a in args])
    m = rail.Model.load(str(ROOT / "models" / "wheelset_restrained.toml"))
    py = m.hunting(400 * KMH, 300 * KMH, ramp_rate=20 * KMH, mu=0.3, flange_clearance=0.008, flange_stiffness=1e7)
    assert_views_agree(drop(j), drop(py))


def test_hunting_continuation(tmp_path):
    # Speeds in m/s as the shortest round-trip decimal: the CLI parses them
    # to the same f64 the package gets.
    lo, hi, step = 120 * KMH, 240 * KMH, 40 * KMH
    from conftest import ROOT

    f = str(ROOT / "models" / "wheelset_s1002.toml")
    j, npz = both(tmp_path, "hunting", f, "--from", f"{hi!r}m/s", "--to", f"{lo!r}m/s", "--step", f"{step!r}m/s",
                  "--duration", "6", "--refine", "0m/s", "--out", tmp_path)
    py = rail.Model.load(f).hunting_continuation(lo, hi, step, duration=6.0, refine=0.0)
    assert_views_agree(drop(j), drop(py))
    assert py["character"] == "subcritical"
    assert py["nonlinear_critical_m_s"] < py["onset_m_s"]


def continuation_both(tmp_path, model, speeds_kmh, duration, window, options, **keywords):
    """The continuation of `model` on the grid `(lo, hi, step)` [km/h] from
    the CLI with `options` and from the package with `keywords`: both views
    agree; the package's result."""
    from conftest import ROOT

    lo, hi, step = (v * KMH for v in speeds_kmh)
    f = str(ROOT / "models" / model)
    j, npz = both(tmp_path, "hunting", f, "--from", f"{hi!r}m/s", "--to", f"{lo!r}m/s", "--step", f"{step!r}m/s",
                  "--duration", str(duration), "--window", str(window), "--refine", "0m/s", *options, "--out", tmp_path)
    py = rail.Model.load(f).hunting_continuation(lo, hi, step, duration=duration, window=window, refine=0.0,
                                                  **keywords)
    assert_views_agree(drop(j), drop(py))
    return py


def test_hunting_continuation_on_a_flexible_track(tmp_path):
    # The laterally flexible track of docs/simulation.md ("Lateral track
    # flexibility"): the same runs from the CLI's options and the keywords.
    py = continuation_both(tmp_path, "wheelset_s1002.toml", (200, 240, 40), 4.0, 1.0,
                           ["--rail-mass", "58.2kg", "--rail-stiffness", "32.2e6", "--rail-damping", "80.5e3"],
                           rail_mass=58.2, rail_stiffness=32.2e6, rail_damping=80.5e3)
    assert py["track_support"].startswith("laterally flexible track, per rail head m_r = 58.2 kg")
    from conftest import ROOT

    model = rail.Model.load(str(ROOT / "models" / "wheelset_s1002.toml"))
    with pytest.raises(Exception, match="together"):
        model.hunting_continuation(200 * KMH, 240 * KMH, 40 * KMH, rail_mass=58.2)


def test_hunting_continuation_with_another_creep_law(tmp_path):
    # `--creep fastsim` and `creep="fastsim"`: the restrained wheelset (its
    # file names Polach) runs on FASTSIM, the same runs from both.
    py = continuation_both(tmp_path, "wheelset_s1002.toml", (200, 240, 40), 4.0, 1.0, ["--creep", "fastsim"],
                           creep="fastsim")
    assert "FASTSIM (Kalker 1982)" in py["contact"][0] and "Polach" not in py["contact"][0]
    from conftest import ROOT

    model = rail.Model.load(str(ROOT / "models" / "wheelset_s1002.toml"))
    with pytest.raises(Exception, match="expected one of fastsim, polach, shen, linear"):
        model.hunting_continuation(200 * KMH, 240 * KMH, 40 * KMH, creep="kalker")


def test_hunting_continuation_on_a_vertically_flexible_track(tmp_path):
    # The vertically flexible track with the rail's mass (docs/simulation.md,
    # "Vertical track flexibility") under the 31-dof coach's wheelsets, which
    # stand on their Hertz contacts: the CLI's options and the keywords give
    # the same runs (short ones: 1 s per speed).
    py = continuation_both(tmp_path, "emu17_lv_s1002.toml", (150, 200, 50), 1.0, 0.25,
                           ["--rail-vertical-stiffness", "64.2e6", "--rail-vertical-damping", "202e3",
                            "--rail-vertical-mass", "83.6kg"],
                           rail_vertical_stiffness=64.2e6, rail_vertical_damping=202e3, rail_vertical_mass=83.6)
    assert "vertically flexible track, per wheel m_v = 83.6 kg" in py["track_support"]
    from conftest import ROOT

    model = rail.Model.load(str(ROOT / "models" / "emu17_lv_s1002.toml"))
    with pytest.raises(Exception, match="give both or neither"):
        model.hunting_continuation(150 * KMH, 200 * KMH, 50 * KMH, rail_vertical_stiffness=64.2e6)


def test_conicity_map(tmp_path):
    lo, hi, step = 160 * KMH, 240 * KMH, 40 * KMH
    from conftest import ROOT

    f = str(ROOT / "models" / "wheelset_worn.toml")
    d = ROOT / "models" / "profiles" / "en15302"
    wheels = [str(d / "RUIC519A.dat"), str(d / "RUIC519I.dat")]
    j, npz = both(tmp_path, "hunting", f, "--from", f"{hi!r}m/s", "--to", f"{lo!r}m/s", "--step", f"{step!r}m/s",
                  "--duration", "4", "--refine", "0m/s", "--wheels", ",".join(wheels), "--out", tmp_path)
    py = rail.Model.load(f).conicity_map(wheels, lo, hi, step, duration=4.0, refine=0.0)

    def deep(d):
        # Wall times sit in every row's continuation too.
        if isinstance(d, dict):
            return {k: deep(v) for k, v in d.items() if k not in TIMES}
        return [deep(v) for v in d] if isinstance(d, list) else d

    assert_views_agree(deep(j), deep(py))
    # The rows as columns (one list per field, rail_core::export::tree).
    assert list(py["rows"]["wheel"]) == ["RUIC519A.dat", "RUIC519I.dat"]
    assert abs(np.asarray(py["rows"]["conicity"]["en15302"])[1][0] - 0.504) < 1e-3


def test_contact(tmp_path):
    j, npz = both(tmp_path, "contact", "s1002", "uic60", "--out", tmp_path)
    py = rail.contact("s1002", "uic60")
    assert_views_agree(j, py, npz)
    assert len(py["y_m"]) >= 2001 and len(py["conicity"]["en15302"]) == 6
    assert 0.1 < py["parameters"]["lambda_e"] < 0.3
