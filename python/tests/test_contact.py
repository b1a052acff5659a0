"""`rail.contact` against `rail contact --json`: the same library call
(rail_core::inputs::profile::report::contact_report). Both render the one
result of rail_core::jobs::contact (SI: m, rad), so the comparison is exact.
"""

import re

import numpy as np
import pytest

import rail
from conftest import ROOT, assert_views_agree, cli_json, run_cli


def check_against(j, py):
    """The package's dict is the CLI's JSON (SI) key by key."""
    assert_views_agree(j, py)


def test_default_pair_equals_the_cli(tmp_path):
    j = cli_json("contact", "s1002", "uic60", "--out", tmp_path)
    py = rail.contact("s1002", "uic60")
    check_against(j, py)
    assert len(py["y_m"]) >= 2001 and len(py["conicity"]["en15302"]) == 6
    # S1002 on UIC60 1:40 at 1435 mm has contact-point jumps (the
    # Manchester benchmark pair; tests/integration/contact.rs checks the
    # same on the CLI) and an equivalent conicity near 0.18 at 3 mm.
    assert len(py["jumps"]["y_m"]) > 0
    assert 0.1 < py["parameters"]["lambda_e"] < 0.3


def test_options_equal_the_cli(tmp_path):
    j = cli_json("contact", "s1002", "uic60", "--gauge", "1432mm", "--inclination", "1:30", "--amplitude", "4mm",
                 "--shift", "10mm", "--points", "801", "--radius", "450mm", "--out", tmp_path)
    py = rail.contact("s1002", "uic60", gauge="1432mm", inclination="1:30", amplitude="4mm", shift="10mm",
                      points=801, radius="450mm")
    check_against(j, py)
    # Numbers are SI (m, slope): the same geometry to round-off of m -> mm.
    q = rail.contact("s1002", "uic60", gauge=1.432, inclination=1 / 30, amplitude=0.004, shift=0.010,
                     points=801, radius=0.45)
    np.testing.assert_allclose(q["delta_r_m"], py["delta_r_m"], rtol=0, atol=1e-12)
    assert q["parameters"]["lambda_e"] == pytest.approx(py["parameters"]["lambda_e"], rel=1e-9)
    # The conicity table at amplitudes of one's choosing.
    t = rail.contact("s1002", "uic60", amplitudes=[0.002, "5mm"])
    np.testing.assert_array_equal(t["conicity"]["amplitude_m"], [0.002, 0.005])
    assert t["conicity"]["en15302"][0] == pytest.approx(py["conicity"]["en15302"][1], abs=0.2)
    assert "s1002" in rail.profile_names() and "uic60" in rail.profile_names()



def test_sides_roll_and_no_oscillation_equal_the_cli(tmp_path):
    # EN 15302 case E9 (wheel B left, A right, roll held at zero) and the
    # hollow wheel I of E4 at 1 mm (no kinematic oscillation: None with the
    # reason, 3 mm computed), as tests/integration/contact.rs runs them.
    d = ROOT / "models" / "profiles" / "en15302"
    cli = ["--mirror-z", "--inclination", "0", "--gauge", "1435.16mm", "--roll", "zero", "--shift", "7.1mm",
           "--points", "143", "--amplitudes", "1mm,3mm", "--out", tmp_path]
    kw = dict(mirror_z=True, inclination="0", gauge="1435.16mm", roll="zero", shift="7.1mm", points=143,
              amplitudes=["1mm", "3mm"])
    j = cli_json("contact", d / "RUIC519A.dat", d / "SUIC519A.dat", "--left-wheel", d / "RUIC519B.dat", *cli)
    py = rail.contact(str(d / "RUIC519A.dat"), str(d / "SUIC519A.dat"), left_wheel=str(d / "RUIC519B.dat"), **kw)
    check_against(j, py)
    assert py["roll"] == "zero" and "RUIC519B" in py["left"]["wheel"] and "RUIC519A" in py["right"]["wheel"]
    j = cli_json("contact", d / "RUIC519I.dat", d / "SUIC519A.dat", "--amplitude", "1mm", *cli)
    py = rail.contact(str(d / "RUIC519I.dat"), str(d / "SUIC519A.dat"), amplitude="1mm", **kw)
    check_against(j, py)
    # A missing value is NaN in the dict (rail_core::export::tree), a bool 1.0/0.0.
    assert np.isnan(py["parameters"]) and "1 mm" in py["parameters_error"]
    assert list(py["conicity"]["no_oscillation"]) == [1.0, 0.0]
    assert np.isnan(py["conicity"]["en15302"][0]) and 0.44 < py["conicity"]["en15302"][1] < 0.54


def test_profile_errors_carry_file_line_column(tmp_path):
    # An unsorted two-column profile: the CLI's file:line:column.
    bad = tmp_path / "bad.txt"
    bad.write_text("-20 1\n-10 0.5\n0 0\n-5 0.2\n10 -0.5\n20 -1\n")
    cli = run_cli("contact", bad, "uic60", "--out", tmp_path, check=False)
    place = re.search(r"(\S+bad\.txt):(\d+):(\d+): error: (.*)", cli.stderr)
    assert cli.returncode != 0 and place, cli.stderr
    with pytest.raises(rail.ProfileError) as e:
        rail.contact(str(bad), "uic60")
    err = e.value
    assert (err.file, err.line, err.column) == (place.group(1), int(place.group(2)), int(place.group(3)))
    assert err.message and place.group(4).startswith(err.message[:40])
    # A missing file: no place in a file, and the built-in names listed.
    with pytest.raises(rail.ProfileError, match="neither a file nor a built-in") as e:
        rail.contact(str(tmp_path / "none.prw"), "uic60")
    assert e.value.line is None and "s1002" in e.value.message
    with pytest.raises(rail.ProfileError, match="is a rail profile"):
        rail.contact("uic60", "s1002")


def test_contact_bad_values():
    with pytest.raises(rail.RailError, match="is not a slope"):
        rail.contact(inclination="steep")
    with pytest.raises(rail.RailError, match="gauge"):
        rail.contact(gauge="wide")
    with pytest.raises(rail.RailError, match="amplitude must be positive"):
        rail.contact(amplitude=-0.003)
    with pytest.raises(rail.RailError, match="no contact possible"):
        rail.contact(back_to_back="1000mm")
    with pytest.raises(rail.RailError, match="number of shifts"):
        rail.contact(points=3)
