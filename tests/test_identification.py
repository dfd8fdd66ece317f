"""Identification: parameters, contact radii and encoder offsets from logs whose truth is known.

The logs are the simulator's, measured as a lab would (10,000-count encoders, 1 mm / 1 mrad
motion capture, 20 s at 100 Hz); the fit sees only the log and the paper's robot as its first
guess, while the truth differs by up to 20 % and the encoders are zeroed anywhere.
"""

from __future__ import annotations

import math
import tomllib
import warnings

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.model.dynamics import wheel_jacobian
from omni_analysis.studies.experiment import excitation_voltages
from omni_analysis.studies.identification import IdentificationWarning

from .figure_checks import readable

PAPER = oa.RobotParameters.paper()
FIT = ("m", "Iv", "b0", "D_in", "D_out")
FAST = 10.0  # [s] of the fast tests' logs
TOLERANCE = {"m": 0.02, "Iv": 0.02, "D_in": 0.02, "D_out": 0.02, "b0": 0.10}  # the issue's


def lab_case(seed: int, pose: bool = True, duration: float = 20.0):
    """A random true robot (each fitted field within ±20 % of the paper's), its offsets, its
    log: ``duration`` seconds at 100 Hz (the issue's 20 s in the slow tests and the benchmark,
    10 s in the fast ones)."""
    rng = np.random.default_rng(seed)
    while True:
        factors = rng.uniform(0.8, 1.2, len(FIT))
        try:
            changes = {n: getattr(PAPER, n) * f for n, f in zip(FIT, factors, strict=True)}
            truth = PAPER.replace(**changes)
            break
        except ValueError:  # D_in >= D_out: draw again
            continue
    offsets = rng.uniform(0.0, 2 * PAPER.sector_width, PAPER.n_wheels)
    t, u = excitation_voltages(PAPER, duration, u_max=12.0)
    log = oa.simulated_log(
        truth, t, u, encoder_offsets=offsets, seed=seed, pose_noise=(1e-3, 1e-3) if pose else None
    )
    return truth, offsets, log


def offset_error(found, true, period):
    d = np.mod(np.asarray(found) - np.asarray(true) + 0.5 * period, period) - 0.5 * period
    return np.abs(d)


def check_recovered(res, truth, offsets):
    for name, tol in TOLERANCE.items():
        assert res.estimates[name] == pytest.approx(getattr(truth, name), rel=tol), name
    assert offset_error(res.encoder_offsets, offsets, 2 * PAPER.sector_width).max() < 0.01
    return [res.intervals[n][0] <= getattr(truth, n) <= res.intervals[n][1] for n in FIT]


@pytest.fixture(scope="module")
def quick_log():
    """A 2 s log, for the checks that refuse arguments before fitting."""
    return lab_case(5, duration=2.0)[2]


@pytest.fixture(scope="module")
def pose_fit():
    truth, offsets, log = lab_case(3, duration=FAST)
    return truth, offsets, log, oa.identify(log, PAPER, FIT)


def test_identify_recovers_parameters_and_offsets_from_encoders_and_motion_capture(pose_fit):
    truth, offsets, _log, res = pose_fit
    assert res.converged and res.identifiable and not res.warnings
    assert all(check_recovered(res, truth, offsets))
    assert 0.8 < res.variance_factor < 1.25  # the model fits to the noise it was weighted by
    assert set(res.rms) == {"phi1", "phi2", "phi3", "x", "y", "theta"}
    assert res.rms["x"] == pytest.approx(1e-3, rel=0.1)  # the motion capture's noise
    assert res.rms["phi1"] < 2 * math.pi / 10_000  # within an encoder count
    assert res.correlation.shape == (len(res.labels),) * 2
    np.testing.assert_allclose(np.diag(res.correlation), 1.0, atol=1e-9)


@pytest.mark.slow  # also in the 20-seed coverage test below, encoders alone
def test_identify_from_encoders_alone_recovers_with_wider_intervals(pose_fit):
    truth, offsets, log = lab_case(3, pose=False, duration=FAST)
    res = oa.identify(log, PAPER, FIT)
    assert res.converged and res.identifiable
    assert all(check_recovered(res, truth, offsets))
    assert "x" not in res.rms and "pose" not in res.residuals
    with_pose = pose_fit[3]
    assert all(res.standard_errors[n] >= 0.99 * with_pose.standard_errors[n] for n in FIT)


def test_a_log_without_rotation_says_what_it_cannot_separate():
    t = np.arange(0.0, 6.0, 0.01)
    force = np.vstack([np.sin(1.9 * t) + 0.5 * np.sin(5.7 * t + 1), 0.7 * np.sin(3.1 * t), 0 * t])
    J = wheel_jacobian(PAPER, np.full(3, PAPER.L_average))
    u = np.linalg.pinv(J.T) @ force
    u *= 10.0 / np.abs(u).max()  # translation only: the robot hardly turns
    log = oa.simulated_log(PAPER.replace(m=30.0, Iv=1.5), t, u, encoder_offsets=[0.3, 0.5, 0.7])
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        res = oa.identify(log, PAPER, FIT, max_evaluations=1500)
    said = [str(w.message) for w in record if w.category is IdentificationWarning]
    assert said == list(res.warnings) and any("hardly rotates" in w for w in said)
    assert not res.identifiable
    assert {"Iv", "D_in", "D_out"} <= set(res.not_identifiable)
    assert "m" not in res.not_identifiable and "b0" not in res.not_identifiable
    assert any("Iv, D_in, D_out" in w for w in said)


def test_to_toml_writes_a_parameter_file_the_cli_reads(pose_fit, tmp_path):
    res = pose_fit[3]
    text = res.to_toml(tmp_path / "fitted.toml")
    assert oa.RobotParameters.from_file(tmp_path / "fitted.toml") == res.robot
    assert text.startswith("# fitted by omni_analysis.identify")
    assert "95 % interval" in text and tomllib.loads(text)["m"] == res.robot.m


def test_validate_predicts_a_held_out_log_with_the_fitted_parameters(pose_fit):
    truth, _, _, res = pose_fit
    t, u = excitation_voltages(PAPER, 10.0, u_max=12.0, seed=7)
    other = oa.simulated_log(truth, t, u, encoder_offsets=[1.0, 0.2, 0.4], seed=7)
    good = oa.validate(other, res.robot)
    guess = oa.validate(other, PAPER)
    assert good.rms["detailed"]["x"] < 2e-3  # to the motion capture's noise
    assert max(good.rms["detailed"][f"phi{i}"] for i in (1, 2, 3)) < 1e-3
    assert good.rms["detailed"]["x"] < 0.2 * guess.rms["detailed"]["x"]
    assert good.rms["average"]["x"] > good.rms["detailed"]["x"]  # the ripple it averages out
    assert offset_error(good.encoder_offsets, [1.0, 0.2, 0.4], 2 * PAPER.sector_width).max() < 0.01
    for kind in ("errors", "path"):
        assert readable(good.plot(kind)) == []
    bars = good.plot("errors").axes[1].patches  # pose panel: x, y, theta per model and stat
    assert bars[0].get_height() == pytest.approx(good.rms["detailed"]["x"] * 1e3)
    for kind in ("fit", "residuals", "intervals"):
        assert readable(res.plot(kind)) == []


def test_excitation_expects_the_standard_errors_a_fit_then_gets(pose_fit):
    plan = oa.excitation(PAPER, FAST, u_max=12.0)
    assert np.abs(plan.voltages).max() == pytest.approx(12.0)
    assert plan.times.size == 100 * FAST and plan.log.pose is not None
    got = pose_fit[3].standard_errors
    fig = plan.plot()
    assert readable(fig) == [] and len(fig.axes[0].get_lines()) == PAPER.n_wheels
    for name in FIT:  # the same experiment on a robot up to 20 % different: same order
        assert 0.3 < got[name] / plan.expected_standard_errors[name] < 3.0, name


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fit": ("m", "mass")}, r"fit must name distinct RobotParameters fields"),
        ({"fit": ()}, r"fit must name"),
        ({"fit": ("m", "m")}, r"fit must name distinct"),
        ({"encoder_counts": 1}, "encoder_counts must be an integer >= 2"),
        ({"pose_noise": (0.0, 1e-3)}, "pose_noise must be two positive"),
        ({"max_evaluations": 10}, "max_evaluations must be an integer >= 50"),
    ],
)
def test_bad_identify_arguments_are_refused_naming_them(quick_log, kwargs, match):
    log = quick_log
    kwargs = {"fit": FIT, **kwargs}
    with pytest.raises(ValueError, match=match):
        oa.identify(log, PAPER, **kwargs)


def test_a_log_of_another_robot_is_refused(quick_log):
    four = oa.RobotParameters.paper(psi=(0.0, 1.5, 3.0, 4.5))
    with pytest.raises(ValueError, match="has 3 wheels; the robot has 4"):
        oa.identify(quick_log, four, ("m",))
    with pytest.raises(ValueError, match="calibration must be a number of seconds"):
        oa.validate(quick_log, PAPER, calibration=25.0)


def test_excitation_refuses_bad_arguments():
    with pytest.raises(ValueError, match="duration must be a finite positive"):
        excitation_voltages(PAPER, -1.0)
    with pytest.raises(ValueError, match="band must be"):
        excitation_voltages(PAPER, 10.0, band=(2.0, 1.0))
    with pytest.raises(ValueError, match="samples; expected 2 to"):
        excitation_voltages(PAPER, 1e5, dt=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("pose", [True, False], ids=["with motion capture", "encoders alone"])
def test_identify_covers_the_truth_in_at_least_90_percent_of_20_seeds(pose):
    inside = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)  # none expected: must not warn
        for seed in range(20):
            truth, offsets, log = lab_case(100 + seed, pose=pose)
            res = oa.identify(log, PAPER, FIT)
            assert res.converged, seed
            inside.append(check_recovered(res, truth, offsets))
    covered = np.mean(inside, axis=0)
    assert np.all(covered >= 0.9), dict(zip(FIT, covered, strict=False))


def test_an_excitation_plan_is_written_as_the_voltages_to_play(tmp_path):
    plan = oa.excitation(PAPER, 2.0, u_max=6.0, fit=("m",), pose_noise=None)
    path = plan.to_csv(tmp_path / "play.csv")
    lines = path.read_text().splitlines()
    assert lines[0].startswith("#") and lines[1] == "t,u1,u2,u3"
    table = np.loadtxt(path, delimiter=",", comments="#", skiprows=2)
    np.testing.assert_allclose(table[:, 0], plan.times)
    np.testing.assert_allclose(table[:, 1:].T, plan.voltages, rtol=1e-9)
    assert np.abs(plan.voltages).max() == pytest.approx(6.0)
