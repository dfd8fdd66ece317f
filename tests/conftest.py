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


@pytest.fixture(scope="session")
def paper_report(tmp_path_factory):
    """``omni-analysis report`` on the paper's robot, run once: (folder, stdout, stderr)."""
    from omni_analysis.cli import main

    out = tmp_path_factory.mktemp("paper_report") / "rep"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["report", "--out", str(out)])
    assert code == 0, stderr.getvalue()
    return out, stdout.getvalue(), stderr.getvalue()


@pytest.fixture(scope="session")
def paper_studies():
    """The open-loop studies of the paper's Cases 1 and 2 (wheels at 0), computed once."""
    from omni_analysis.studies.open_loop import open_loop_study

    p = RobotParameters.paper()
    return {1: open_loop_study(p, 1), 2: open_loop_study(p, 2)}
