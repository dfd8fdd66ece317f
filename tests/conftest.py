"""Expensive runs shared by the tests (one report, one set of LMI certificates per session)."""

import contextlib
import io

import pytest

from omni_analysis import RobotParameters


@pytest.fixture(scope="session")
def paper_certificates():
    """``omni_analysis.certify.stability.certify`` of the paper's robot, computed once."""
    from omni_analysis.certify.stability import certify

    return certify(RobotParameters.paper())


@pytest.fixture
def certify_once(monkeypatch, paper_certificates):
    """Make ``omni-analysis lmi`` reuse the session's certificates (its requirement logic,
    printing, JSON and exit codes still run); returns a list recording the calls."""
    import omni_analysis.certify.stability as stability

    calls = []

    def cached(params, **kwargs):
        calls.append((params, kwargs))
        return paper_certificates  # frozen: shared safely

    monkeypatch.setattr(stability, "certify", cached)
    return calls


#: ``legend_overlaps`` of every figure the session's paper report drew, by its drawing call
REPORT_FIGURE_CHECKS: list[tuple[str, list[str]]] = []


@pytest.fixture(scope="session")
def paper_report(tmp_path_factory):
    """``omni-analysis report`` on the paper's robot, run once: (folder, stdout, stderr).

    Its figures are drawn in this process (``--jobs 1``) and each is checked for legends over
    its data on the way (:data:`REPORT_FIGURE_CHECKS`); the files are the same for any
    ``--jobs`` (tests/test_reporting_jobs.py)."""
    import omni_analysis.reporting.build as build
    from omni_analysis.cli import main

    from .figure_checks import legend_overlaps

    drawn = build.render_figure

    def checked(formats, draw, *args, **kwargs):
        def draw_and_check(*a, **k):
            fig = draw(*a, **k)
            what = f"{getattr(draw, '__name__', draw)}({type(a[0]).__name__}, {a[1:]!r})"
            REPORT_FIGURE_CHECKS.append((what, legend_overlaps(fig)))
            return fig

        return drawn(formats, draw_and_check, *args, **kwargs)

    out = tmp_path_factory.mktemp("paper_report") / "rep"
    stdout, stderr = io.StringIO(), io.StringIO()
    with (
        pytest.MonkeyPatch.context() as patch,
        contextlib.redirect_stdout(stdout),
        contextlib.redirect_stderr(stderr),
    ):
        patch.setattr(build, "render_figure", checked)
        code = main(["report", "--out", str(out), "--jobs", "1"])
    assert code == 0, stderr.getvalue()
    return out, stdout.getvalue(), stderr.getvalue()


@pytest.fixture(scope="session")
def paper_studies():
    """The open-loop studies of the paper's Cases 1 and 2 (wheels at 0), computed once."""
    from omni_analysis.studies.open_loop import open_loop_study

    p = RobotParameters.paper()
    return {1: open_loop_study(p, 1), 2: open_loop_study(p, 2)}
