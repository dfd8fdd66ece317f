"""Computed-torque tracking controllers, with and without the switching."""

import math

import control
import numpy as np
import pytest

from omni_analysis import CircleReference, RobotParameters, paper_case, simulate
from omni_analysis.control.tracking import TrackingGains, computed_torque, tracking_gains

P = RobotParameters.paper()


def _pose_error(res, ref):
    e = ref.pose(res.time) - res.states[:3]
    e[2] = np.remainder(e[2] + np.pi, 2 * np.pi) - np.pi
    return e


def _offset_start(ref, dx=0.05):
    x0 = ref.initial_state(np.zeros(3))
    x0[0] += dx
    return x0


def test_lqr_gains_of_the_error_dynamics():
    g = tracking_gains()
    # independently: control.lqr on the double integrator of the x axis, Bryson's weights
    K, _, _ = control.lqr(
        [[0, 1], [0, 0]], [[0], [1]], np.diag([1 / 0.01**2, 1 / 0.05**2]), [[1.0]]
    )
    np.testing.assert_allclose([g.kp[0], g.kd[0]], np.asarray(K).ravel())
    assert np.all(g.poles.real < 0)
    with pytest.raises(ValueError, match="weights must be finite and positive"):
        tracking_gains(position=0.0)
    with pytest.raises(ValueError, match="kd must be 3 finite positive gains"):
        TrackingGains([1, 1, 1], [1, -1, 1])


def test_switching_compensation_makes_the_error_dynamics_exactly_linear():
    """On the switched robot (events, sliding) the pose error of the switching-aware controller
    is the solution of e'' + kd e' + kp e = 0: here e_x(0) = -5 cm, e_x'(0) = 0."""
    ref = paper_case(2)
    g = tracking_gains()
    T = np.linspace(0.0, 6.0, 601)
    ctrl = computed_torque(P, ref, model="switching", gains=g)
    res = simulate(P, None, 6.0, initial_state=_offset_start(ref), controller=ctrl, timepts=T)
    assert res.events and res.sliding  # it does switch, and slide for 0.54 s from 4.63 s
    e = _pose_error(res, ref)
    (s1, s2) = np.roots([1.0, g.kd[0], g.kp[0]])
    c1, c2 = np.linalg.solve([[1, 1], [s1, s2]], [-0.05, 0.0])
    expected = (c1 * np.exp(s1 * res.time) + c2 * np.exp(s2 * res.time)).real
    np.testing.assert_allclose(e[0], expected, rtol=0, atol=1e-8)
    assert np.abs(e[1:]).max() < 1e-8


@pytest.mark.parametrize("case", [1, 2])
def test_the_switching_aware_controller_tracks_better(case):
    """Both at 100 Hz on the paper's cases (the RMS pose error after 2 s)."""
    ref = paper_case(case)
    x0 = ref.initial_state(np.zeros(3))
    rms = {}
    for model in ("average", "switching"):
        ctrl = computed_torque(P, ref, model=model, dt=0.01)
        res = simulate(P, None, 10.0, initial_state=x0, controller=ctrl, saturation=24.0)
        e = _pose_error(res, ref)[:, res.time > 2.0]
        rms[model] = np.sqrt(np.mean(e**2, axis=1))
    assert np.all(rms["switching"] < 0.2 * rms["average"]), rms


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi])
@pytest.mark.parametrize("model", ["average", "switching"])
def test_both_converge_from_a_5_cm_error_at_any_heading(heading, model):
    ref = CircleReference(1.0, math.pi / 15, math.pi / 10, theta0=heading)
    ctrl = computed_torque(P, ref, model=model, dt=0.01)
    res = simulate(P, None, 4.0, initial_state=_offset_start(ref), controller=ctrl)
    e = _pose_error(res, ref)
    assert abs(e[0, 0]) == pytest.approx(0.05)
    assert np.abs(e[:, res.time > 3.0]).max() < 0.01


def test_encoders_quantise_the_angles_a_sampled_controller_reads():
    ref = paper_case(1)
    ctrl = computed_torque(P, ref, model="switching", dt=0.01, encoder_counts=4096)
    assert ctrl.input_labels[-3:] == ["phi1", "phi2", "phi3"]
    res = simulate(P, None, 5.0, initial_state=ref.initial_state(np.zeros(3)), controller=ctrl)
    e = _pose_error(res, ref)[:, res.time > 1.0]
    assert np.abs(e).max() < 2e-3


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(model="exact"), "model must be one of"),
        (dict(gains=(1, 2)), "gains must be TrackingGains"),
        (dict(dt=0.0), "dt must be a positive sample time"),
        (dict(model="switching", encoder_counts=1000), "needs a sampled"),
        (dict(model="switching", dt=0.01, encoder_counts=1), "encoder_counts must be an integer"),
    ],
)
def test_bad_tracking_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        computed_torque(P, paper_case(1), **kwargs)
    with pytest.raises(ValueError, match="reference must be a Reference"):
        computed_torque(P, "circle")
