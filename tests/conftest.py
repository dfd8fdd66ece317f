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


#: ``legend_overlaps`` of every figure the session's paper report drew: (its title, what overlaps)
REPORT_FIGURE_CHECKS: list[tuple[str, list[str]]] = []


#: the design section's size in :func:`paper_report`: 16 wheel-angle draws per case, 3 x 3 maps
#: of 6 draws, Sobol' indices at N = 16 (the report's default takes about 50 s of CPU more)
FIXTURE_DESIGN_SIZE = (16, 3, 6, 16, 16)


@pytest.fixture(scope="session")
def paper_report(tmp_path_factory):
    """``omni-analysis report`` on the paper's robot, run once: (folder, stdout, stderr).

    The design studies run at :data:`FIXTURE_DESIGN_SIZE` (their code, the report's; their
    numbers at the report's size are checked in the committed reports and by the slow tests).
    Each figure is checked for legends over its data as it is saved, in whichever process
    draws it (the report's workers are forked after the check is in place, and write what
    they find to a file): :data:`REPORT_FIGURE_CHECKS`."""
    import json

    import omni_analysis.reporting.analyses as analyses
    import omni_analysis.reporting.jobs as jobs
    from omni_analysis.cli import main

    from .figure_checks import legend_overlaps

    base = tmp_path_factory.mktemp("paper_report")
    found = base / "figure_checks.jsonl"
    save = jobs.figure_bytes

    def checked(fig, fmt="png"):
        title = fig.get_suptitle() or " / ".join(a.get_title() for a in fig.axes)
        with found.open("a", encoding="utf-8") as f:  # one short line: appends stay whole
            f.write(json.dumps([title, legend_overlaps(fig)]) + "\n")
        return save(fig, fmt)

    out = base / "rep"
    stdout, stderr = io.StringIO(), io.StringIO()
    with (
        pytest.MonkeyPatch.context() as patch,
        contextlib.redirect_stdout(stdout),
        contextlib.redirect_stderr(stderr),
    ):
        patch.setattr(jobs, "figure_bytes", checked)
        patch.setitem(analyses.DESIGN_SIZES, "report", analyses.DesignSize(*FIXTURE_DESIGN_SIZE))
        code = main(["report", "--out", str(out)])
    assert code == 0, stderr.getvalue()
    lines = found.read_text(encoding="utf-8").splitlines()
    REPORT_FIGURE_CHECKS[:] = [tuple(json.loads(line)) for line in lines]
    return out, stdout.getvalue(), stderr.getvalue()


@pytest.fixture(scope="session")
def paper_studies():
    """The open-loop studies of the paper's Cases 1 and 2 (wheels at 0), computed once."""
    from omni_analysis.studies.open_loop import open_loop_study

    p = RobotParameters.paper()
    return {1: open_loop_study(p, 1), 2: open_loop_study(p, 2)}
