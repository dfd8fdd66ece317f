"""Switching-frequency analysis against the analytic prediction."""

import numpy as np
import pytest

from omni_analysis import RobotParameters, paper_case
from omni_analysis.studies.open_loop import open_loop_study
from omni_analysis.studies.switching import (
    predicted_switch_counts,
    predicted_switching_rate,
    switches_per_turn_study,
    switching_study,
)

from .figure_checks import legend_overlaps

P = RobotParameters.paper()


def test_prediction_formula():
    # pure rotation at omega: every shaft turns at L_a omega / R, 8 switches per turn
    rate = predicted_switching_rate(P, (0.0, 0.0, 1.2))
    np.testing.assert_allclose(rate, 4 * (0.25 * 1.2 / 0.06) / np.pi)
    with pytest.raises(ValueError, match="3 rows"):
        predicted_switching_rate(P, (1.0, 2.0))


@pytest.mark.parametrize("case", [1, 2])
def test_simulated_counts_match_the_prediction(case, paper_studies):
    st = paper_studies[case]
    sa = switching_study(st)
    pred = predicted_switch_counts(P, paper_case(case), 30.0)
    # independent: the shaft angle the simulated average model turns through, 8 switches a turn
    travelled = np.abs(np.diff(st.average.states[6:], axis=1)).sum(axis=1)
    np.testing.assert_allclose(pred, 8 * travelled / (2 * np.pi), rtol=2e-3)
    np.testing.assert_allclose(sa.predicted_counts, pred)
    assert np.all(np.abs(np.array(sa.switch_counts) - pred) <= 0.06 * pred + 2)
    assert sum(b - a for a, b, _ in sa.mode_sequence) == pytest.approx(30.0)
    assert sa.dwell_times.sum() == pytest.approx(30.0)
    assert set(sa.modes_visited) >= set(range(1, 9))
    stats = sa.dwell_statistics()
    assert stats["min"] <= stats["median"] <= stats["max"]
    for fig in (sa.plot("modes", t_max=5.0), sa.plot("dwell")):
        ax = fig.get_axes()[0]
        assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel()
        assert legend_overlaps(fig) == []


def test_switches_per_turn_scales_the_rate():
    st = switches_per_turn_study(P, 1, switches=(4, 8, 16))
    totals = st.switch_counts.sum(axis=1)
    np.testing.assert_allclose(totals[1] / totals[0], 2.0, rtol=0.05)
    np.testing.assert_allclose(totals[2] / totals[1], 2.0, rtol=0.05)
    np.testing.assert_allclose(st.predicted_counts[1], 2 * st.predicted_counts[0])
    fig = st.plot()
    assert len(fig.legends) == 1 and legend_overlaps(fig) == []


def test_rate_map_scaling():
    from omni_analysis.studies.switching import switching_rate_map

    r = switching_rate_map(P, [0.0, 0.5, 1.0], [0.0, 1.0, 8.0])
    assert r[0, 0] == 0.0
    np.testing.assert_allclose(r[0, 2], 2 * r[0, 1])  # translation: proportional to speed
    np.testing.assert_allclose(r[2, 0], 8 * r[1, 0])  # rotation: proportional to omega
    # L_a * 8 rad/s = 2 m/s exceeds both speeds: translation adds nothing on average
    np.testing.assert_allclose(r[2, 1:], r[2, 0], rtol=1e-9)
    assert r[1, 2] < r[0, 2] + r[1, 0]


def test_switching_report_sentences_follow_the_data():
    """with a 2 m wheel Case 1 visits only some modes, and the
    report said "here they all do"; with four wheels the labels follow 2^N."""
    from omni_analysis.lmi.dwell import minimum_dwell_time
    from omni_analysis.reporting import open_loop_report, switching_report
    from omni_analysis.studies.switching import switching_study

    p = RobotParameters.paper(R=2.0)
    study = open_loop_study(p, 1, t_final=10.0)
    analysis = switching_study(study)
    seen = {m for m in analysis.modes_visited if m > 0}
    assert len(seen) < 8
    dwell = minimum_dwell_time([-np.eye(2)])
    text = switching_report({"1": analysis}, None, dwell, {"1": {}})
    missing = sorted(set(range(1, 9)) - seen)
    assert f"{len(seen)} of 8 in case 1 (never {', '.join(map(str, missing))})" in text
    assert "they all do" not in text and "every mode appears here" not in text

    p4 = RobotParameters.paper(psi=(0.0, np.pi / 2, np.pi, 3 * np.pi / 2))
    study4 = open_loop_study(p4, 1, t_final=3.0)
    text4 = open_loop_report({"1": study4}, (), {"1": {}})
    assert "time in modes 1–16 [%]" in text4 and "1–8" not in text4
    text4s = switching_report({"1": switching_study(study4)}, None, dwell, {"1": {}})
    assert "of 16" in text4s and "of 8" not in text4s
