"""The simulator's stated global error (``SimulationResult.stated_accuracy``) against the
error it actually makes, measured with a run at ``rtol=1e-13`` as the truth."""

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.simulation import Tolerances
from omni_analysis.simulation.results import ACCURACY_FACTOR, sample

from .helpers import random_design

P_PAPER = oa.RobotParameters.paper()
TRUTH = Tolerances(rtol=1e-13, atol=1e-14)


def _runs():
    rng = np.random.default_rng(11)
    four = random_design(rng, 4)
    return [
        ("case 1", P_PAPER, oa.paper_case(1), {}),
        ("case 2", P_PAPER, oa.paper_case(2), {}),
        ("case 2, impact", P_PAPER, oa.paper_case(2), {"reset": "impact"}),
        ("case 2, filippov", P_PAPER, oa.paper_case(2), {"sliding": "filippov"}),
        ("case 1, average", P_PAPER, oa.paper_case(1), {"model": "average"}),
        ("4 wheels", four, oa.paper_case(2), {}),
    ]


@pytest.mark.parametrize(("name", "robot", "ref", "kwargs"), _runs(), ids=lambda v: str(v))
def test_the_stated_accuracy_covers_the_global_error(name, robot, ref, kwargs):
    t = np.linspace(0.0, 30.0, 3001)
    run = oa.simulate(robot, ref, 30.0, timepts=t, **kwargs)
    truth = oa.simulate(robot, ref, 30.0, timepts=t, tolerances=TRUTH, **kwargs)
    error = np.abs(sample(run, t) - sample(truth, t)).max(axis=1)
    stated = run.stated_accuracy()
    assert np.all(error <= stated), (name, error / stated)
    # the factor is an allowance, not a free pass: the error uses a fair share of it
    assert np.max(error[3:6] / stated[3:6]) > 1.0 / (10 * ACCURACY_FACTOR)


def test_the_stated_accuracy_follows_the_runs_tolerances_and_output():
    ref = oa.paper_case(1)
    default = oa.simulate(P_PAPER, ref, 2.0)
    loose = oa.simulate(P_PAPER, ref, 2.0, tolerances=Tolerances(rtol=1e-7, atol=1e-9))
    assert default.tolerances == Tolerances() and loose.tolerances.rtol == 1e-7
    assert np.all(loose.stated_accuracy() > 50 * default.stated_accuracy())
    assert default.every_step
    assert not oa.simulate(P_PAPER, ref, 2.0, timepts=[0.0, 1.0, 2.0]).every_step
    joined = oa.concatenate(
        [default, oa.simulate(P_PAPER, ref, 4.0, t0=2.0, initial_state=default.states[:, -1])]
    )
    assert joined.every_step and joined.tolerances == Tolerances()
