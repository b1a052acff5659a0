"""`--npz` and `--mat` files read back by numpy and scipy.io.loadmat hold
the same arrays (the one mapping of a result, rail_core::export::tree),
and they equal what `--json` prints (test_cli_agreement.py checks the
package's dicts against both)."""

import numpy as np
import pytest

from conftest import cli_json, run_cli

sio = pytest.importorskip("scipy.io")


def test_matrices_files(emu17, tmp_path):
    npz, mat = tmp_path / "m.npz", tmp_path / "m.mat"
    j = cli_json("matrices", "emu17", "--speed", "100km/h", "--npz", npz, "--mat", mat)
    z = np.load(npz, allow_pickle=False)
    m = sio.loadmat(mat)
    for name in ["M", "K", "C", "B", "K_suspension", "C_suspension"]:
        np.testing.assert_array_equal(z[name], j[name], err_msg=name)
        np.testing.assert_array_equal(m[name], j[name], err_msg=name)
    assert z["dofs"].tolist() == j["dofs"] and str(z["model"]) == "emu17"
    assert [c[0] for c in m["dofs"][:, 0]] == j["dofs"] and m["model"][0] == "emu17"
    assert m["speed_m_s"].shape == (1, 1) and m["speed_m_s"][0, 0] == 100 / 3.6


def test_stability_files(tmp_path):
    npz, mat = tmp_path / "s.npz", tmp_path / "s.mat"
    j = cli_json("stability", "emu17", "--speeds", "60:160:20km/h", "--out", tmp_path, "--npz", npz, "--mat", mat)
    z, m = np.load(npz), sio.loadmat(mat)
    assert z["critical_speed_m_s"] == j["critical_speed_m_s"] == m["critical_speed_m_s"][0, 0]
    np.testing.assert_array_equal(z["speeds_m_s"], j["speeds_m_s"])
    np.testing.assert_array_equal(m["speeds_m_s"][:, 0], j["speeds_m_s"])
    np.testing.assert_array_equal(z["tracks__eigenvalue"], m["tracks__eigenvalue"])
    assert z["tracks__eigenvalue"].shape == (len(j["speeds_m_s"]), 34)
    h = j["hunting_mode"]
    np.testing.assert_array_equal(z["hunting_mode__shape"], [complex(*c) for c in h["shape"]])


@pytest.mark.parametrize("cmd", [
    ["modes", "emu17"],
    ["damped", "emu17", "--speed", "80km/h"],
    ["sensitivity", "emu17"],
    ["response", "emu17", "--speed", "80km/h"],
    ["sweep", "emu17", "--speeds", "40:80:40km/h"],
    ["statespace", "emu17", "--speed", "80km/h", "--outputs", "acc(c.y)"],
])
def test_npz_and_mat_agree(cmd, tmp_path):
    npz, mat = tmp_path / "a.npz", tmp_path / "a.mat"
    run_cli(*cmd, "--npz", npz, "--mat", mat)
    z, m = np.load(npz), sio.loadmat(mat)
    assert set(z.files) == {k for k in m if not k.startswith("__")}
    for k in z.files:
        a = z[k]
        if a.dtype.kind == "U":
            continue
        want = a.reshape(-1, 1) if a.ndim == 1 else (a.reshape(1, 1) if a.ndim == 0 else a)
        if want.size == 0:
            assert m[k].size == 0, k
            continue
        np.testing.assert_array_equal(m[k], want, err_msg=k)


def test_simulate_files(tmp_path):
    sim, mat = tmp_path / "sim.npz", tmp_path / "sim.mat"
    run_cli("simulate", "emu17", "--speed", "80km/h", "--length", "300m", "--out", tmp_path, "--npz", sim, "--mat", mat)
    s, m = np.load(sim), sio.loadmat(mat)
    assert s["channels__values"].shape == (len(s["channels__output"]), len(s["t_s"]))
    assert s["inputs__u_m"].shape == (4, len(s["t_s"]))
    np.testing.assert_array_equal(m["channels__values"], s["channels__values"])
    # The channel statistics are those of the written history (mean square over the record).
    np.testing.assert_allclose(s["channels__rms"], np.sqrt(np.mean(s["channels__values"] ** 2, axis=1)), rtol=1e-6)


def test_short_run_has_no_comfort_and_still_writes_files(tmp_path, emu17):
    """Under one 5-s block there is no N_MV: the comfort arrays are empty,
    and the .npz and .mat files still hold them (scipy reads the .mat)."""
    npz, mat = tmp_path / "s.npz", tmp_path / "s.mat"
    run_cli("simulate", "emu17", "--speed", "80km/h", "--length", "80m", "--out", tmp_path, "--npz", npz, "--mat", mat)
    z, m = np.load(npz), sio.loadmat(mat)
    assert z["comfort"].shape == (0,)
    assert m["comfort"].size == 0 and m["record_rms_m"][0, 0] == z["record_rms_m"]
    py = emu17.simulate(80 / 3.6, length=80.0)
    assert len(py["comfort"]) == 0
