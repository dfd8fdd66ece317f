"""Stability analyses of the robot, and the ``omni-analysis lmi`` CI check."""

import json

import numpy as np
import pytest

from omni_analysis import RobotParameters, contact_modes
from omni_analysis.certify.linear import (
    envelope_map,
    heading_abscissa,
    lqr_heading0_check,
    nonrotating_check,
)
from omni_analysis.certify.stability import CHECKS
from omni_analysis.cli import main
from omni_analysis.lmi import verify_certificate
from omni_analysis.model.linearization import (
    default_envelope,
    linearize_mode,
    nonrotating_lti,
    trim_input,
)

P = RobotParameters.paper()


def test_nonrotating_modes_share_a_quadratic_lyapunov_function():
    res = nonrotating_check(P)
    mats = [nonrotating_lti(P, m).A for m in contact_modes(P)]
    slowest = min(-np.linalg.eigvals(A).real.max() for A in mats)
    assert res.verified and 0 < res.decay_rate <= slowest
    assert res.upper_bound <= slowest + 1e-12
    ok, _, lmis = verify_certificate(mats, res.certificate.P, res.decay_rate)
    assert ok and max(lmis) < 0
    # the slowest mode's time constant is about 71 ms (reports/model.md)
    np.testing.assert_allclose(1 / slowest, 0.0710, rtol=2e-3)


def test_tracking_controller_certified_across_modes():
    tc = lqr_heading0_check(P)
    assert tc.K.shape == (3, 6)
    assert all(a < 0 for a in tc.closed_loop_abscissa)
    assert tc.certificate.verified and tc.decay.verified
    assert tc.decay.decay_rate <= -max(tc.closed_loop_abscissa) + 1e-9
    with pytest.raises(ValueError, match=r"Q has the wrong shape; expected \(6, 6\)"):
        lqr_heading0_check(P, Q=np.eye(3))


def test_envelope_map_small_grid():
    v_max, w_max = default_envelope(P, 24.0)
    # at the edge the worst trim voltage is the limit
    dirs = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    worst = max(
        np.abs(trim_input(P, "average", (v_max * np.cos(d), v_max * np.sin(d), 0))).max()
        for d in dirs
    )
    np.testing.assert_allclose(worst, 24.0, rtol=1e-9)
    env = envelope_map(P, speeds=[0.0, v_max], omegas=[0.0, w_max], n_directions=2)
    assert env.decay_rate.shape == (2, 2) and env.admissible.shape == (2, 2)
    assert env.admissible[0, 0] and env.admissible[0, 1] and env.admissible[1, 0]
    assert not env.admissible[1, 1]  # both limits at once exceed the voltage
    assert np.all(env.decay_rate > 0) and env.all_certified
    # the rate at rest equals the non-rotating one (same matrices)
    np.testing.assert_allclose(
        env.decay_rate[0, 0], nonrotating_check(P, tol=1e-3).decay_rate, rtol=2e-3
    )
    assert [b[0] for b in env.boundary()] == [0.0, v_max]
    with pytest.raises(ValueError, match="u_max must be finite and positive"):
        envelope_map(P, u_max=-1.0)


def test_rotating_linearisation_is_hurwitz_in_envelope():
    for m in contact_modes(P):
        A = linearize_mode(P, m, velocity=(0.8, -0.4, 3.0)).A
        assert np.all(np.linalg.eigvals(A).real < 0)


def test_lmi_command_passes_and_writes_json(tmp_path, capsys, certify_once):
    out = tmp_path / "lmi.json"
    assert main(["lmi", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    for key in CHECKS:
        assert {"feasible", "verified", "decay_rate", "passed", "proves"} <= set(data[key])
        assert data[key]["verified"] is True and data[key]["passed"] is True
        assert "not" in data[key]["proves"]  # each says what it does not prove
    assert data["all_verified"] is True and data["all_passed"] is True
    out = capsys.readouterr().out
    assert "all certificates verified" in out and "not for the robot's state-dependent" in out
    box = data["velocity_box_contraction"]
    assert data["schema"] == "omni_analysis.lmi/3" and box["vertex_jacobians"] == 64
    assert box["decay_rate"] > 0 and box["v_bar"] > 0 and box["w_bar"] > 0


def test_lmi_command_fails_when_a_rate_is_not_certified(tmp_path, capsys, certify_once):
    out = tmp_path / "lmi.json"
    assert main(["lmi", "--json", str(out), "--min-decay-rate", "13.5"]) == 1
    captured = capsys.readouterr()
    assert "FAILED" in captured.err and "LQR" in captured.err
    assert "certified 4.986 < required 13.5" in captured.err
    data = json.loads(out.read_text())
    # the certificates stay verified; the requirement is reported separately
    assert data["all_verified"] is True and data["all_passed"] is False
    lqr = data["lqr_heading0_linearisation"]
    assert lqr["verified"] is True and lqr["passed"] is False
    assert data["nonrotating_velocity_modes"]["passed"] is True  # 14.08 >= 13.5


def test_lqr_certificate_is_about_heading_0_only():
    """the same gain is unstable about headings pi/2 and pi."""
    tc = lqr_heading0_check(P)
    a0, a_half, a_pi = heading_abscissa(P, tc.K, [0.0, np.pi / 2, np.pi])
    assert a0 < 0 and a_half > 0 and a_pi > 0
    np.testing.assert_allclose(a0, max(tc.closed_loop_abscissa), rtol=1e-9)
    # independently: heading h rotates the position rows of A
    m = contact_modes(P)[0]
    sys0 = nonrotating_lti(P, m, form="full")
    A = np.array(sys0.A)
    c, s_ = np.cos(np.pi), np.sin(np.pi)
    A[:2, 3:5] = [[c, -s_], [s_, c]]
    closed = A - np.array(sys0.B) @ tc.K
    assert np.linalg.eigvals(closed).real.max() <= a_pi + 1e-12


def test_lmi_json_is_strict_and_says_what_is_proven(tmp_path, certify_once):
    out = tmp_path / "lmi.json"
    main(["lmi", "--json", str(out)])
    text = out.read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert "of the robot's state-dependent switching or sliding" in text


def test_lmi_command_bad_parameters(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"R": 0}')
    assert main(["lmi", "--params", str(bad)]) == 2
    assert "parameter R must be finite and positive" in capsys.readouterr().err


def test_stability_checks_is_a_frozen_result_judged_apart_from_its_validity(paper_certificates):
    import dataclasses

    from omni_analysis.certify import CHECKS, apply_requirement

    checks = paper_certificates
    with pytest.raises(dataclasses.FrozenInstanceError):
        checks.min_decay_rate = 5.0
    assert checks.all_verified and checks.all_passed  # no requirement: verified is passed
    strict = apply_requirement(checks, 13.5)
    assert strict.all_verified  # a valid certificate stays verified
    for key in CHECKS:
        rate = checks.decay_rate(key)
        assert strict.verified(key) == checks.verified(key)
        assert strict.passed(key) == (rate is not None and rate >= 13.5)
    assert not strict.all_passed  # the LQR linearisation certifies about 5 1/s only
    text = repr(strict)
    assert "min_decay_rate=13.5" in text and len(text) < 300
    with pytest.raises(ValueError, match="check must be one of"):
        checks.passed("bogus")
    with pytest.raises(ValueError, match="min_decay_rate must be finite"):
        apply_requirement(checks, float("nan"))
