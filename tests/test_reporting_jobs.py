"""The report's pieces on worker processes: the same bytes for any number of jobs, results
and errors carried back, no worker left behind, bad job counts refused."""

from __future__ import annotations

import filecmp
import multiprocessing
import os
from pathlib import Path

import pytest

from omni_analysis import RobotParameters
from omni_analysis.cli import EXIT_USAGE, main
from omni_analysis.reporting import write_reports
from omni_analysis.reporting.jobs import Jobs, check_jobs

MANIFEST = ".omni-analysis-manifest.json"


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def test_a_report_on_two_processes_writes_the_bytes_of_one(tmp_path):
    p = RobotParameters.paper()
    kw = {"cases": (1,), "skip": ["design", "certificates", "closed_loop"]}
    write_reports(p, tmp_path / "one", jobs=1, **kw)
    write_reports(p, tmp_path / "two", jobs=2, **kw)
    one, two = _files(tmp_path / "one"), _files(tmp_path / "two")
    assert one == two and "stability.md" in one and any(f.endswith(".png") for f in one)
    for rel in one:
        if rel != MANIFEST:
            assert filecmp.cmp(tmp_path / "one" / rel, tmp_path / "two" / rel, shallow=False), rel


def test_the_design_section_gives_the_same_numbers_on_two_processes_as_on_one():
    # its maps and Sobol' indices spread their runs over the report's workers
    import json

    from omni_analysis.reporting.analyses import DesignSize, analyse
    from omni_analysis.reporting.design_md import design_summary

    p, size = RobotParameters.paper(), DesignSize(4, 2, 3, 8, 8)
    found = []
    for jobs in (1, 2):
        with Jobs(jobs) as pool:
            r = analyse(p, (1,), None, lambda m: None, size, frozenset({"design"}), pool)
            r = r.complete()
        summary = design_summary(p, r.wheel_angle_studies, r.design_maps, r.sensitivity)
        found.append(json.dumps(summary, sort_keys=True))
    assert found[0] == found[1]


def test_pieces_run_in_worker_processes_and_bring_their_results_back():
    with Jobs(2) as jobs:
        pids = {jobs.submit(os.getpid).result() for _ in range(6)}
        assert os.getpid() not in pids
        assert jobs.submit(divmod, 17, 5).result() == (3, 2)
    with Jobs(1) as jobs:
        assert jobs.submit(os.getpid).result() == os.getpid()
    assert not multiprocessing.active_children()


def _fails(message: str) -> None:
    raise ArithmeticError(message)


def _dies() -> None:
    os._exit(3)


def test_a_failing_piece_raises_its_error_and_stops_the_workers():
    with pytest.raises(ArithmeticError, match="no solution"):
        with Jobs(2) as jobs:
            jobs.submit(_fails, "no solution").result()
    assert not multiprocessing.active_children()


def test_a_worker_that_dies_fails_its_piece_instead_of_hanging():
    from concurrent.futures.process import BrokenProcessPool

    with pytest.raises(BrokenProcessPool):
        with Jobs(2) as jobs:
            jobs.submit(_dies).result()
    assert not multiprocessing.active_children()


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "2"])
def test_bad_job_counts_are_refused_naming_jobs(bad):
    with pytest.raises(ValueError, match="jobs must be a positive number of processes"):
        check_jobs(bad)
    with pytest.raises(ValueError, match="jobs must be"):
        write_reports(RobotParameters.paper(), "unused", jobs=bad)


@pytest.mark.parametrize("bad", ["0", "-1", "two", "1.5", "513"])
def test_the_command_line_refuses_bad_jobs_before_anything_runs(bad, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["report", "--out", str(tmp_path / "r"), "--jobs", bad])
    assert exit_.value.code == EXIT_USAGE
    assert "--jobs" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_none_means_every_available_core():
    assert check_jobs(None) == len(os.sched_getaffinity(0))
