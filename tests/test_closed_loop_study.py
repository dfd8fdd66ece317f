"""The closed-loop study on short horizons."""

import numpy as np
import pytest

from omni_analysis import LineReference, RobotParameters
from omni_analysis.studies.closed_loop import CONTROLLERS, closed_loop_study, offset_convergence

from .figure_checks import legend_overlaps

P = RobotParameters.paper()


@pytest.fixture(scope="module")
def short_study():
    return closed_loop_study(P, 2, t_final=3.0)


def test_study_runs_and_measures(short_study):
    st = short_study
    assert len(st.runs) == 5 and st.t_final == 3.0
    open_loop = st.run(CONTROLLERS[0], "open loop")
    # independently: the open-loop pose error on the 10 ms grid
    res = open_loop.result
    grid = np.linspace(0.0, 3.0, 301)
    k = np.searchsorted(res.time, grid)
    e = res.states[:3, k] - st.reference.pose(grid)
    np.testing.assert_allclose(open_loop.pose_error_rms, np.sqrt(np.mean(e**2, axis=1)))
    assert open_loop.voltage_ripple_rms < 1e-9  # it applies the feedforward itself
    for timing in ("continuous", "sampled"):
        assert np.all(st.compensation_gain(timing) > 1.0)
        sw = st.run(CONTROLLERS[2], timing)
        assert sw.result.time_saturated == sw.time_saturated
    assert st.run(CONTROLLERS[2], "continuous").pose_error_max.max() < 1e-8
    with pytest.raises(ValueError, match="no run"):
        st.run("pid", "continuous")


def test_offset_convergence_and_figures(short_study):
    rows = offset_convergence(P, LineReference((1.0, 0.0, 0.0), (0.1, 0.0, 0.3)), times=(0, 2))
    for name in CONTROLLERS[1:]:
        (_, e0, _), (_, e1, _) = rows[name]
        assert e0 == pytest.approx(0.05) and e1 < 0.002
    for kind in ("error", "radii"):
        fig = short_study.plot(kind)
        for ax in fig.get_axes():
            assert "[" in ax.get_ylabel() or "mm" in ax.get_ylabel()
        assert fig.get_axes()[-1].get_xlabel() == "time t [s]"
        assert legend_overlaps(fig) == []
    lanes = short_study.plot("radii").get_axes()[0]
    ticks = [t.get_text() for t in lanes.get_yticklabels()]
    assert ticks == ["wheel 1", "wheel 2", "wheel 3"]  # one lane per wheel, never overlapping


def test_bad_offset():
    with pytest.raises(ValueError, match="offset must be"):
        closed_loop_study(P, 1, t_final=1.0, offset=2.0)
