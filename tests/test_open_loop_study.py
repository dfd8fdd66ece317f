"""The open-loop study (paper Section IV) and its figures."""

import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from omni_analysis import LineReference, RobotParameters, paper_case
from omni_analysis.reporting.paper_statements import check_paper_statements
from omni_analysis.simulation.results import sample
from omni_analysis.studies.open_loop import open_loop_study

from .figure_checks import legend_overlaps

P = RobotParameters.paper()


@pytest.fixture(scope="module")
def studies(paper_studies):
    return paper_studies[1], paper_studies[2]


def test_metrics_are_what_they_say(studies):
    for st in studies:
        Xd, Xa = sample(st.detailed, st.timepts), sample(st.average, st.timepts)
        np.testing.assert_allclose(st.pose_error_max, np.abs(Xd[:3] - Xa[:3]).max(axis=1))
        np.testing.assert_allclose(
            st.velocity_ripple_rms, np.sqrt(np.mean((Xd[3:6] - Xa[3:6]) ** 2, axis=1))
        )
        np.testing.assert_allclose(sum(st.mode_occupancy.values()), 1.0, rtol=1e-12)
        np.testing.assert_allclose(st.switching_frequency, np.array(st.switch_counts) / 30.0)
        assert st.t_final == 30.0 and st.timepts.size == 3001
        # the average model follows the reference: its input is exact inverse dynamics
        assert st.average_tracking_error < 1e-8
        assert st.average.events == ()
        s = st.summary()
        assert s["sliding_episodes"] == len(st.detailed.sliding)
        assert len(s["max_position_error"]) == 3


def test_paper_mode_at_three_seconds(studies):
    # Fig. 10 of the paper: at t = 3 s in Case 1 every wheel is on D_in (mode 1)
    case1 = studies[0]
    assert case1.mode_at(3.0) == 1
    k = np.searchsorted(case1.detailed.time, 3.0)
    assert np.all(case1.detailed.contact_radius[:, k] == P.D_in)


def test_statement_checks_follow_the_numbers(studies):
    c1, c2 = studies
    checks = check_paper_statements(P, c1, c2)
    assert len(checks) == 6
    assert all(c.verdict in ("holds", "does not hold", "qualified") for c in checks)
    better = all(c1.pose_error_max < c2.pose_error_max) and all(
        c1.pose_error_rms < c2.pose_error_rms
    )
    assert checks[0].verdict == ("holds" if better else "does not hold")
    sliding = len(c1.detailed.sliding) + len(c2.detailed.sliding)
    assert checks[3].verdict == ("holds" if sliding == 0 else "does not hold")
    # a general claim, proven by a witness, not by the two cases
    assert checks[4].verdict == "holds" and "witness" in checks[4].measured


def test_translation_along_a_wheel_normal_visits_half_the_modes():
    """The witness of "not all modes always appear", checked independently: wheel 3
    (psi = 0) does not turn when the robot translates along y, so its contact never changes."""
    st = open_loop_study(P, LineReference((1.0, 0.0, 0.0), (0.0, 0.2, 0.0)), t_final=10.0)
    visited = {k for k in st.mode_occupancy if k > 0}
    assert len(visited) == 4
    assert np.ptp(st.detailed.states[8]) < 1e-9  # phi3 stays put
    assert len({m % 2 for m in visited}) == 1  # b3 (mode = 1 + 4 b1 + 2 b2 + b3) is fixed


def test_steady_translation_does_not_rotate():
    st = open_loop_study(P, LineReference((0, 0, 0), (0.15, -0.1, 0.0)), t_final=5.0)
    assert np.abs(st.detailed.states[2]).max() < 1e-9
    # integration error only (rtol 1e-9 on a 0.9 m path; the compiled core takes steps of
    # over a second on this exactly trimmed motion): a switching effect would be > 1e-3 m
    assert st.pose_error_max.max() < 5e-9
    assert sum(st.switch_counts) > 0


@pytest.mark.parametrize("kind", ["pose", "path", "velocity", "inputs", "contact_radius"])
def test_figures_are_labelled(kind, studies, tmp_path):
    fig = studies[1].plot(kind)
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert axes
    for ax in axes:
        assert ax.get_ylabel()
        assert "[" in ax.get_ylabel() or "mm" in ax.get_ylabel()
    assert "[" in axes[-1].get_xlabel()
    assert fig.legends or any(ax.get_legend() is not None for ax in axes)
    assert legend_overlaps(fig) == []
    assert fig.get_suptitle() or axes[0].get_title()
    f = tmp_path / "f.png"
    fig.savefig(f)
    assert f.stat().st_size > 10_000


def test_figures_take_axes(studies):
    outer = Figure()
    axes = outer.subplots(3, 1)
    assert studies[0].plot("pose", ax=axes) is outer
    with pytest.raises(ValueError, match="ax: this figure needs 3 matplotlib Axes; got 1"):
        studies[0].plot("velocity", ax=[axes[0]])
    with pytest.raises(ValueError, match=r"kind: a OpenLoopStudy draws \['contact_radius'"):
        studies[0].plot("bode")


def test_bad_study_arguments():
    with pytest.raises(ValueError, match="paper case must be 1 or 2"):
        open_loop_study(P, 3)
    with pytest.raises(ValueError, match="reference must be a Reference"):
        open_loop_study(P, "circle")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"dt must be in \(0, t_final\]"):
        open_loop_study(P, paper_case(1), dt=-0.1)


def test_round_off_numbers_are_printed_as_a_bound(studies):
    """6.8e-12 rad here was 1.5e-11 on another BLAS; the reports
    must not depend on it."""
    from omni_analysis.reporting._format import format_small

    assert format_small(6.8e-12) == "< 1e-9" and format_small(-1.5e-11) == "< 1e-9"
    assert format_small(1.45e-3, "{:.2e}") == "1.45e-03"
    checks = check_paper_statements(P, *studies)
    text = " ".join(c.measured for c in checks)
    assert "< 1e-9" in text
    assert not re.search(r"\de-1\d", text), text  # no round-off-level number printed


def test_the_papers_statements_are_not_judged_on_another_robot():
    """A report of a user's robot marked the paper's statements 'does not hold'."""
    from omni_analysis.reporting.paper_statements import NOT_APPLICABLE

    heavy = P.replace(m=40.0)
    studies = [open_loop_study(heavy, c, t_final=5.0) for c in (1, 2)]
    checks = check_paper_statements(heavy, *studies)
    assert checks and all(c.verdict == NOT_APPLICABLE for c in checks)
    assert all(c.measured for c in checks)  # still measured on this robot


def test_a_shared_average_run_gives_each_draw_its_own_average_run():
    """The average model does not depend on the wheel angles: one run shifted to a draw's
    angles equals the draw's own run to the integrator's tolerance."""
    from omni_analysis.studies.open_loop import average_run

    p = RobotParameters.paper()
    shared = average_run(p, paper_case(2), 6.0)
    rng = np.random.default_rng(4)
    for _ in range(3):
        phi = rng.uniform(-3.0, 3.0, 3)
        a = open_loop_study(p, 2, t_final=6.0, wheel_angles=phi, average=shared)
        b = open_loop_study(p, 2, t_final=6.0, wheel_angles=phi)
        np.testing.assert_allclose(a.average.states, b.average.states, rtol=0, atol=1e-8)
        np.testing.assert_allclose(a.pose_error_max, b.pose_error_max, rtol=0, atol=1e-8)
        np.testing.assert_array_equal(a.detailed.states, b.detailed.states)


def test_an_average_run_of_another_robot_or_grid_is_refused():
    from omni_analysis.studies.open_loop import average_run

    p = RobotParameters.paper()
    other = average_run(p.replace(m=20.0), paper_case(1), 3.0)
    with pytest.raises(ValueError, match="average must be average_run"):
        open_loop_study(p, 1, t_final=3.0, average=other)
    coarse = average_run(p, paper_case(1), 3.0, dt=0.1)
    with pytest.raises(ValueError, match="on the study's grid"):
        open_loop_study(p, 1, t_final=3.0, average=coarse)
