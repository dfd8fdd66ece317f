"""RobotParameters: the paper's values, derived constants, validation."""

import dataclasses
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omni_analysis import RobotParameters, speed_constant_to_back_emf
from omni_analysis.model.parameters import MAX_WHEELS, SCALAR_FIELDS


def test_paper_values_and_kb_conversion():
    p = RobotParameters.paper()
    assert (p.m, p.Iv, p.R, p.D_in, p.D_out) == (33.0, 1.35, 0.06, 0.2, 0.3)
    assert (p.I0, p.kt, p.n, p.b0, p.Ra) == (9.7e-6, 0.0292, 30.0, 6e-5, 0.61)
    # 328 rpm/V -> rad/s per volt = 328 * 2 pi / 60; kb is its reciprocal.
    assert_allclose(p.kb, 1.0 / (328.0 * 2.0 * math.pi / 60.0), rtol=1e-15)
    assert_allclose(p.kb, 0.02911, rtol=2e-4)
    assert p.psi == pytest.approx((2 * math.pi / 3, 4 * math.pi / 3, 0.0))
    assert p.n_wheels == 3 and p.switches_per_turn == 8
    assert_allclose(p.L_average, 0.25)
    assert_allclose(p.sector_width, math.pi / 4)


def test_derived_constants_match_model_notes():
    p = RobotParameters.paper()
    # docs/model.md §1, computed by hand from the formulas under eq. (9).
    assert_allclose(p.p0, 30**2 * 9.7e-6 / 0.06**2, rtol=1e-14)
    assert_allclose(p.p1, 30**2 / 0.06**2 * (6e-5 + 0.0292 * p.kb / 0.61), rtol=1e-14)
    assert_allclose(p.p2, 30 * 0.0292 / (0.06 * 0.61), rtol=1e-14)
    assert_allclose([p.p0, p.p1, p.p2], [2.425, 363.4, 23.93], rtol=2e-4)


def test_frozen_and_replace():
    p = RobotParameters.paper()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.m = 1.0  # type: ignore[misc]
    q = p.replace(m=40.0)
    assert q.m == 40.0 and p.m == 33.0
    assert RobotParameters.from_dict(p.to_dict()) == p


@pytest.mark.parametrize("name", SCALAR_FIELDS)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, -math.inf])
def test_bad_scalar_rejected(name, bad):
    with pytest.raises(ValueError, match=rf"parameter {name} must be finite and positive"):
        RobotParameters.paper(**{name: bad})


@pytest.mark.parametrize("bad", ["33", None, True, [1.0]])
def test_non_numeric_rejected(bad):
    with pytest.raises(ValueError, match="parameter m must be a real number"):
        RobotParameters.paper(m=bad)


@pytest.mark.parametrize(("d_in", "d_out"), [(0.3, 0.3), (0.31, 0.3)])
def test_din_not_below_dout_rejected(d_in, d_out):
    with pytest.raises(ValueError, match=r"D_in must be smaller than D_out; got D_in=0\.3"):
        RobotParameters.paper(D_in=d_in, D_out=d_out)


@pytest.mark.parametrize(
    ("psi", "match"),
    [
        ((0.0, 1.0), "at least 3 wheel angles"),
        (((0.0, 1.0), (2.0, 3.0)), "1-D sequence"),
        ((0.0, math.nan, 1.0), "finite angles"),
        ((0.0, 0.0, 0.0), "rank < 3"),
        ((0.0, math.pi, 0.0), "rank < 3"),
        ("abc", "sequence of wheel angles"),
    ],
)
def test_bad_geometry_rejected(psi, match):
    with pytest.raises(ValueError, match=match):
        RobotParameters.paper(psi=psi)


def test_design_singular_in_one_mode_is_rejected():
    """psi = 0, 60, 120 deg is fine at the average radius but J_M is
    singular in mode 3 when D_out = 2 D_in: L = (0.2, 0.4, 0.2) = 0.2 cos psi + 0.346 sin psi."""
    psi = tuple(np.radians([0.0, 60.0, 120.0]))
    J = np.column_stack([np.cos(psi), np.sin(psi), [0.2, 0.4, 0.2]])
    assert abs(np.linalg.det(J)) < 1e-15  # independently: singular
    with pytest.raises(ValueError, match=r"in contact mode 3 .* singular, rank < 3"):
        RobotParameters.paper(psi=psi, D_in=0.2, D_out=0.4)
    RobotParameters.paper(psi=psi, D_in=0.2, D_out=0.3)  # nonsingular in every mode


@pytest.mark.parametrize("n_wheels", [MAX_WHEELS + 1, 30, 1000])
def test_too_many_wheels_rejected_quickly(n_wheels, tmp_path):
    """30 or 1000 wheels built 2**N modes forever."""
    psi = np.linspace(0.0, 2 * np.pi, n_wheels, endpoint=False).tolist()
    with pytest.raises(ValueError, match=f"at most {MAX_WHEELS} wheels"):
        RobotParameters.paper(psi=psi)
    f = tmp_path / "robot.json"
    f.write_text(json.dumps({**RobotParameters.paper().to_dict(), "psi": psi}))
    with pytest.raises(ValueError, match=f"at most {MAX_WHEELS} wheels"):
        RobotParameters.from_file(f)


def test_twelve_wheels_accepted():
    p = RobotParameters.paper(psi=np.linspace(0.0, 2 * np.pi, MAX_WHEELS, endpoint=False))
    assert p.n_wheels == MAX_WHEELS


@pytest.mark.parametrize("spt", [0, 3, 7, -8, 2.5, True])
def test_bad_switches_per_turn(spt):
    with pytest.raises(ValueError, match="switches_per_turn must be an even integer"):
        RobotParameters.paper(switches_per_turn=spt)


def test_unknown_and_missing_keys():
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['mass'\]"):
        RobotParameters.paper(mass=3.0)
    d = RobotParameters.paper().to_dict()
    d.pop("Ra")
    with pytest.raises(ValueError, match=r"missing parameter\(s\) \['Ra'\]"):
        RobotParameters.from_dict(d)
    with pytest.raises(ValueError, match="must be a mapping"):
        RobotParameters.from_dict([1, 2])  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [0.0, -5.0, math.nan, math.inf])
def test_speed_constant_rejects_bad(bad):
    with pytest.raises(ValueError, match="speed constant must be a finite positive number"):
        speed_constant_to_back_emf(bad)


def test_four_wheel_geometry_accepted():
    p = RobotParameters.paper(psi=np.deg2rad([45, 135, 225, 315]))
    assert p.n_wheels == 4
    assert p.directions.shape == (4, 2)


def test_from_json(tmp_path):
    f = tmp_path / "robot.json"
    f.write_text('{"m": 40.0, "kb_rpm_per_volt": 300}')
    p = RobotParameters.from_json(f)
    assert p.m == 40.0 and p.Iv == 1.35
    assert_allclose(p.kb, 60 / (2 * math.pi * 300))
    f.write_text('{"m": -1}')
    with pytest.raises(ValueError, match=r"robot\.json.*parameter m must be finite and positive"):
        RobotParameters.from_json(f)
    f.write_text('{"mass": 1}')
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['mass'\]"):
        RobotParameters.from_json(f)
    f.write_text("[1, 2]")
    with pytest.raises(ValueError, match="must hold a JSON object"):
        RobotParameters.from_json(f)
    f.write_text("{not json")
    with pytest.raises(ValueError, match="is not valid JSON"):
        RobotParameters.from_json(f)
    f.write_text('{"kb": 0.03, "kb_rpm_per_volt": 300}')
    with pytest.raises(ValueError, match="both kb and kb_rpm_per_volt"):
        RobotParameters.from_json(f)
    with pytest.raises(ValueError, match="cannot read parameter file"):
        RobotParameters.from_json(tmp_path / "missing.json")


def test_from_toml(tmp_path):
    f = tmp_path / "robot.toml"
    f.write_text("m = 40.0\nkb_rpm_per_volt = 300\npsi = [0.0, 2.0, 4.0]\n")
    p = RobotParameters.from_file(f)
    assert p.m == 40.0 and p.psi == (0.0, 2.0, 4.0)
    assert_allclose(p.kb, 60 / (2 * math.pi * 300))
    f.write_text("m = \n")
    with pytest.raises(ValueError, match="is not valid TOML"):
        RobotParameters.from_file(f)
    f.write_text("D_out = 0.1\n")
    with pytest.raises(ValueError, match=r"robot\.toml.*D_in must be smaller than D_out"):
        RobotParameters.from_file(f)


def test_parameter_file_defects_name_the_file(tmp_path):
    """non-UTF-8 files and duplicate JSON keys."""
    latin = tmp_path / "latin.json"
    latin.write_bytes('{"m": 33.0, "note": "caf\u00e9"}'.encode("latin-1"))
    with pytest.raises(ValueError, match=r"latin\.json.*is not UTF-8 text"):
        RobotParameters.from_file(latin)
    toml = tmp_path / "latin.toml"
    toml.write_bytes("m = 33.0 # caf\u00e9\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"latin\.toml.*is not UTF-8 text"):
        RobotParameters.from_file(toml)
    dup = tmp_path / "dup.json"
    dup.write_text('{"m": 33.0, "m": 40.0}')
    with pytest.raises(ValueError, match=r"dup\.json.*key 'm' appears twice"):
        RobotParameters.from_file(dup)
    big = tmp_path / "big.json"
    big.write_text('{"m": 33.0, "pad": "' + "x" * (2 << 20) + '"}')
    with pytest.raises(ValueError, match=r"big\.json.*larger than 1024 KiB"):
        RobotParameters.from_file(big)


@pytest.mark.parametrize("value", ["true", '"328"', "[328]"])
def test_a_speed_constant_that_is_not_a_number_is_refused(tmp_path, value):
    """``kb_rpm_per_volt = true`` was read as 1 rpm/V (kb 328 times the paper's) and the
    string "328" was accepted, while m = "33" was refused: no string or boolean is a number."""
    path = tmp_path / "robot.toml"
    path.write_text(f"kb_rpm_per_volt = {value}\n")
    with pytest.raises(ValueError, match=r"kb_rpm_per_volt.*must be a number in rpm/V"):
        RobotParameters.from_file(path)
    with pytest.raises(ValueError, match="must be a number in rpm/V"):
        speed_constant_to_back_emf(True)


def test_a_file_may_give_the_wheel_directions_in_degrees(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text("psi_deg = [120, 240, 0]\n")
    assert_allclose(RobotParameters.from_file(path).psi, RobotParameters.paper().psi, rtol=1e-15)
    path.write_text("psi_deg = [90, 210, 330]\npsi = [1.0, 2.0, 3.0]\n")
    with pytest.raises(ValueError, match="both psi and psi_deg"):
        RobotParameters.from_file(path)
    path.write_text('psi_deg = "90, 210, 330"\n')
    with pytest.raises(ValueError, match="psi_deg must be a list of wheel directions in degrees"):
        RobotParameters.from_file(path)


def test_directions_beyond_a_full_turn_warn_of_degrees():
    with pytest.warns(UserWarning, match="90 rad is more than a full turn: degrees"):
        RobotParameters.paper(psi=(0.0, 90.0, 180.0, 270.0))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        RobotParameters.paper()  # the paper's directions stay within a turn: no warning
