"""Sweeps: task tables, executors, resumable result files, failures, the CLI."""

from __future__ import annotations

import concurrent.futures
import json
import logging
import math
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from omni_analysis import RobotParameters
from omni_analysis.cli import EXIT_FAILED, EXIT_OK, EXIT_USAGE, main
from omni_analysis.studies.design_radius import lever_arm_drift
from omni_analysis.studies.open_loop import open_loop_study
from omni_analysis.sweep import expand_study, normalise_tasks, read_results, run_sweep

from .helpers import dask_local_client

P = RobotParameters.paper()
STUDY = {"seed": 4, "defaults": {"case": 2, "t_final": 4.0}, "random": {"count": 6}}
MEASURES = ["n_events", "n_switches", "sliding_time", "pose_error_max_x", "position_error_max"]


@pytest.fixture(scope="module")
def serial():
    return run_sweep(expand_study(STUDY, P), progress=False)


def test_a_study_expands_to_seeded_draws_on_one_period_of_the_contact_law():
    study = {**STUDY, "grid": {"params.D_in": [0.18, 0.2], "reset": ["continuous", "impact"]}}
    tasks = expand_study(study, P)
    assert len(tasks) == 2 * 2 * 6
    assert {t["params"]["D_in"] for t in tasks} == {0.18, 0.2}
    angles = np.array([t["wheel_angles"] for t in tasks])
    assert angles.min() >= 0.0 and angles.max() < 2 * P.sector_width
    assert angles.std() > 0.1  # really drawn
    again = expand_study(study, P)
    assert [t["wheel_angles"] for t in again] == [t["wheel_angles"] for t in tasks]
    other = expand_study({**study, "seed": 5}, P)
    assert [t["wheel_angles"] for t in other] != [t["wheel_angles"] for t in tasks]
    assert len({t["task_id"] for t in tasks}) == len(tasks)


@pytest.mark.parametrize(
    ("task", "match"),
    [
        ({"case": 1, "colour": "red"}, "unknown key"),
        ({"t_final": 3.0}, "exactly one of 'case'"),
        ({"case": 1, "reference": {"kind": "line"}}, "exactly one of 'case'"),
        ({"case": 3}, "paper case must be 1 or 2"),
        ({"case": 1, "t_final": -1.0}, "t_final must be finite and positive"),
        ({"case": 1, "t_final": 1e6}, "at most 3600 s"),
        ({"case": 1, "wheel_angles": [0.0, 1.0]}, "3 finite angles"),
        ({"case": 1, "params": {"mass": 3.0}}, "mass"),
        ({"case": 1, "controller": "pid"}, "controller must be"),
        ({"case": 1, "dt": 0.0}, "dt must be finite and positive"),
        ({"reference": {"kind": "spiral"}}, "reference kind"),
    ],
)
def test_bad_tasks_are_refused_before_anything_runs(task, match):
    with pytest.raises(ValueError, match=match):
        run_sweep([task], progress=False)


def test_duplicate_ids_empty_tables_and_bad_options_are_refused():
    with pytest.raises(ValueError, match="appears twice"):
        normalise_tasks([{"case": 1, "task_id": "a"}, {"case": 2, "task_id": "a"}], P)
    with pytest.raises(ValueError, match="no tasks"):
        run_sweep([], progress=False)
    with pytest.raises(ValueError, match="workers must be"):
        run_sweep([{"case": 1, "t_final": 1.0}], workers=0, progress=False)
    with pytest.raises(ValueError, match=r"random\.count must be a whole number from 0 to 1000000"):
        expand_study({"defaults": {"case": 1}, "random": {"count": 10**7}}, P)
    with pytest.raises(ValueError, match=r"\.csv or \.parquet"):
        run_sweep([{"case": 1, "t_final": 1.0}], out="results.xlsx", progress=False)


def test_each_row_is_the_open_loop_study_of_its_task(serial):
    assert list(serial["status"]) == ["ok"] * 6
    assert serial.attrs["sweep"]["ok"] == 6 and serial.attrs["sweep"]["ran"] == 6
    row = serial.iloc[2]
    phi = [row[f"wheel_angle_{i}"] for i in (1, 2, 3)]
    st = open_loop_study(P, 2, t_final=4.0, wheel_angles=phi)  # computed independently
    assert row["n_switches"] == sum(st.switch_counts)
    assert row["pose_error_max_x"] == pytest.approx(st.pose_error_max[0], rel=1e-12)
    assert row["sliding_time"] == pytest.approx(sum(s.duration for s in st.detailed.sliding))
    assert row["switches_1"] + row["switches_2"] + row["switches_3"] == row["n_switches"]
    drift = lever_arm_drift(st.detailed)
    assert [row[f"lever_arm_drift_{i}"] for i in (1, 2, 3)] == pytest.approx(drift, rel=1e-9)
    assert row["lever_arm_drift_max"] == pytest.approx(drift.max(), rel=1e-9) and drift.max() > 0


def test_a_failing_task_is_recorded_and_the_sweep_goes_on():
    tasks = [
        {"case": 1, "t_final": 30.0, "task_id": "over budget", "max_events": 5},
        {"case": 1, "t_final": 2.0, "task_id": "fine"},
    ]
    df = run_sweep(tasks, progress=False)
    assert list(df["status"]) == ["failed", "ok"]
    assert df.loc[0, "error"].startswith("SimulationError: event budget max_events=5")
    assert math.isnan(df.loc[0, "n_events"]) and df.attrs["sweep"]["failed"] == 1
    with pytest.raises(ValueError, match="max_events must be a positive integer"):
        run_sweep([dict(tasks[0], max_events=0)], progress=False)


def test_a_closed_loop_task_measures_tracking_against_the_reference():
    task = {"case": 1, "t_final": 3.0, "controller": "switching", "dt": 0.01, "offset": 0.05}
    row = run_sweep([task], progress=False).iloc[0]
    assert row["status"] == "ok" and row["controller"] == "switching"
    assert 0.04 < row["pose_error_max_x"] < 0.06  # starts 5 cm off, then converges
    assert abs(row["final_pose_error_x"]) < 1e-3
    assert row["offset"] == 0.05 and row["position_error_max"] == pytest.approx(0.05)
    # after the transient the error is the controller's, far below the offset it started at
    assert 0 < row["position_error_max_second_half"] < 0.1 * row["position_error_max"]


def test_a_rows_reference_and_list_parameters_are_json_text():
    circle = {"kind": "circle", "radius": 1.0, "alpha": 0.5, "beta": 0.2}
    task = {"reference": circle, "t_final": 0.5, "params": {"psi": [0.0, 2.0, 4.0]}}
    row = run_sweep([task], progress=False).iloc[0]
    assert row["status"] == "ok", row["error"]
    assert json.loads(row["reference"]) == circle and json.loads(row["param_psi"]) == [0, 2, 4]
    assert row["offset"] is None  # open loop: no offset applies


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_rerun_into_the_same_file_reuses_finished_tasks(tmp_path, serial, suffix):
    out = tmp_path / f"results{suffix}"
    tasks = expand_study(STUDY, P)
    first = run_sweep(tasks[:4], out=out, progress=False)
    assert first.attrs["sweep"]["ran"] == 4
    second = run_sweep(tasks, out=out, progress=False)
    assert second.attrs["sweep"]["reused"] == 4 and second.attrs["sweep"]["ran"] == 2
    np.testing.assert_allclose(second[MEASURES], serial[MEASURES], rtol=1e-12)
    assert list(read_results(out)["task_id"]) == list(serial["task_id"])
    changed = [dict(tasks[0], t_final=3.0), *tasks[1:]]
    with pytest.raises(ValueError, match="another definition"):
        run_sweep(changed, out=out, progress=False)
    before = out.read_bytes()
    with pytest.raises(ValueError, match="not in this sweep"):
        run_sweep(tasks[:3], out=out, progress=False)  # would drop three finished tasks
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]  # no debris


def test_a_file_that_is_not_a_sweep_is_left_alone(tmp_path):
    out = tmp_path / "notes.csv"
    out.write_text("mine,not yours\n1,2\n")
    with pytest.raises(ValueError, match="not a sweep results file"):
        run_sweep([{"case": 1, "t_final": 1.0}], out=out, progress=False)
    assert out.read_text() == "mine,not yours\n1,2\n"


def test_failed_tasks_are_kept_unless_retried(tmp_path):
    out = tmp_path / "r.csv"
    bad = [{"case": 1, "t_final": 30.0, "task_id": "over", "max_events": 5}]
    run_sweep(bad, out=out, progress=False)
    assert run_sweep(bad, out=out, progress=False).attrs["sweep"]["ran"] == 0
    assert run_sweep(bad, out=out, progress=False, retry_failed=True).attrs["sweep"]["ran"] == 1


def test_a_process_pool_and_any_executor_give_the_serial_rows(serial):
    tasks = expand_study(STUDY, P)
    pooled = run_sweep(tasks, workers=2, progress=False)
    np.testing.assert_array_equal(pooled[MEASURES].to_numpy(), serial[MEASURES].to_numpy())
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        threaded = run_sweep(tasks, executor=ex, progress=False)
    np.testing.assert_array_equal(threaded[MEASURES].to_numpy(), serial[MEASURES].to_numpy())


def test_a_dask_local_cluster_gives_the_serial_rows(serial):
    with dask_local_client() as client:
        df = run_sweep(expand_study(STUDY, P), executor=client.get_executor(), progress=False)
    np.testing.assert_array_equal(df[MEASURES].to_numpy(), serial[MEASURES].to_numpy())


def test_the_cli_runs_a_study_resumes_and_reports_failures(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text("seed = 2\n[defaults]\ncase = 1\nt_final = 2.0\n[random]\ncount = 3\n")
    out = tmp_path / "r.parquet"
    assert main(["sweep", str(study), "--out", str(out)]) == EXIT_OK
    assert "3 tasks: 3 ok, 0 failed, 0 reused" in capsys.readouterr().out
    assert main(["sweep", str(study), "--out", str(out)]) == EXIT_OK
    assert "3 reused" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text("[defaults]\ncase = 1\nmax_events = 5\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "b.csv")]) == EXIT_FAILED
    assert "1 task(s) failed" in capsys.readouterr().err
    typo = tmp_path / "typo.toml"
    typo.write_text("[defaults]\ncase = 1\ncolour = 'red'\n")
    assert main(["sweep", str(typo), "--out", str(tmp_path / "t.csv")]) == EXIT_USAGE
    assert not (tmp_path / "t.csv").exists()
    assert main(["sweep", str(study), "--out", str(tmp_path / "nowhere" / "r.csv")]) == EXIT_USAGE


def test_an_interrupted_sweep_keeps_its_finished_tasks_for_a_resume(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text("seed = 9\n[defaults]\ncase = 2\n[random]\ncount = 2000\n")
    out = tmp_path / "r.csv"
    exe = Path(sys.executable).with_name("omni-analysis")
    cmd = [str(exe), "sweep", str(study), "--out", str(out), "--checkpoint", "0.3", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not out.exists():  # the first checkpoint
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep never wrote a checkpoint"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "finished tasks saved in" in err and "Traceback" not in err
    saved = read_results(out)
    assert 0 < len(saved) < 2000 and set(saved["status"]) == {"ok"}
    tasks = normalise_tasks(expand_study(tomllib.loads(study.read_text()), P), P)
    hashes = {t["task_id"]: t["task_hash"] for t in tasks}
    assert all(hashes[t] == h for t, h in zip(saved["task_id"], saved["task_hash"], strict=True))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "study.toml"]  # no debris


@pytest.mark.parametrize(
    ("study", "match"),
    [
        ({"random": {"count": 2.7}}, "random.count must be a whole number"),
        ({"random": {"count": "abc"}}, "random.count must be a whole number"),
        ({"random": {"count": True}}, "random.count must be a whole number"),
        ({"seed": -1}, "seed must be a whole number"),
        ({"seed": 1.5}, "seed must be a whole number"),
        ({"grid": [["params.D_in", 0.2]]}, "grid must be a table"),
        ({"defaults": {"case": 1}, "grid": {"params.foo": [1.0]}}, "grid point g0000: params"),
        ({"defaults": {"case": 1, "params": 5}}, "params must be a table"),
        ({"tasks": 5}, "tasks must be a list of tables"),
        (
            {"grid": {"a": list(range(1000)), "b": list(range(1000)), "c": list(range(1000))}},
            "expands to 1000000000 tasks",
        ),
    ],
)
def test_bad_studies_are_refused_naming_the_key(study, match):
    """A float count was truncated (2.7 -> 2 tasks); a 10^9-point grid expanded for minutes
    before it was refused; params.foo and params = 5 raised a TypeError."""
    with pytest.raises(ValueError, match=match):
        expand_study(study, P)


def test_a_study_of_explicit_tasks_alone_gets_no_empty_grid_point():
    tasks = expand_study({"tasks": [{"case": 1, "task_id": "mine"}]}, P)
    assert [t["task_id"] for t in tasks] == ["mine"]


def test_a_row_cut_off_mid_way_is_run_again_on_resume(tmp_path):
    """A results CSV cut mid-row kept the cut row as finished (status=ok, n_sliding 14 -> 1,
    cells empty): '40 reused, 0 run'. A row is finished only with its end mark."""
    out = tmp_path / "r.csv"
    tasks = expand_study({"defaults": {"case": 1, "t_final": 2.0}, "random": {"count": 4}}, P)
    first = run_sweep(tasks, out=out, progress=False)
    text = out.read_text()
    cut = text.rstrip("\n").rsplit("\n", 1)
    out.write_text(cut[0] + "\n" + cut[1][: len(cut[1]) // 2])  # the last row, half of it
    again = run_sweep(tasks, out=out, progress=False)
    assert again.attrs["sweep"]["reused"] == 3 and again.attrs["sweep"]["ran"] == 1
    # reused rows went through the CSV (its float parser may differ in the last bit)
    np.testing.assert_allclose(
        again[MEASURES].to_numpy(float), first[MEASURES].to_numpy(float), rtol=1e-15
    )
    np.testing.assert_array_equal(again[MEASURES].iloc[-1], first[MEASURES].iloc[-1])  # rerun
    assert "row_end" not in again.columns


def test_a_second_sweep_into_the_same_file_is_refused_before_it_runs(tmp_path):
    """Two sweeps into one results file each rewrote it with their own rows: 40 of 80 rows
    were lost and both exited 0. The file's lock makes the second one stop at once."""
    import fcntl

    out = tmp_path / "r.csv"
    tasks = expand_study({"defaults": {"case": 1, "t_final": 1.0}, "random": {"count": 2}}, P)
    with open(tmp_path / ".r.csv.lock", "w") as held:  # another sweep holds the lock
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(ValueError, match="another sweep is writing"):
            run_sweep(tasks, out=out, progress=False)
        assert not out.exists()  # refused before running or writing anything
    rows = run_sweep(tasks, out=out, progress=False)  # the lock released: it runs
    assert len(rows) == 2 and out.exists()


def test_a_worker_that_dies_fails_its_task_and_the_sweep_goes_on(monkeypatch):
    """A pool worker killed by SIGKILL (the out-of-memory killer, say) broke the pool and
    aborted the sweep with BrokenProcessPool; now the task it ran is failed and the rest ran."""
    import multiprocessing
    import os

    import omni_analysis.sweep.runner as runner

    if multiprocessing.get_start_method() != "fork":
        pytest.skip("the killing task is patched in; workers see it only when forked")
    real = runner.run_task

    def run_or_die(task, base):
        if task["task_id"] == "killer":
            os.kill(os.getpid(), signal.SIGKILL)
        return real(task, base)

    monkeypatch.setattr(runner, "run_task", run_or_die)
    tasks = [{"task_id": f"t{k}", "case": 1, "t_final": 0.5} for k in range(5)]
    tasks.insert(2, {"task_id": "killer", "case": 1, "t_final": 0.5})
    df = run_sweep(tasks, workers=2, progress=False)
    status = dict(zip(df["task_id"], df["status"], strict=True))
    assert status.pop("killer") == "failed" and set(status.values()) == {"ok"}
    assert df.set_index("task_id").loc["killer", "error"].startswith("WorkerDied")


def test_an_unreachable_scheduler_is_a_usage_error_naming_it(tmp_path, monkeypatch, capsys):
    """It raised OSError after 30 s, and only after the core was loaded."""
    pytest.importorskip("distributed")
    import omni_analysis.cli.sweep as sweep_command

    monkeypatch.setattr(sweep_command, "SCHEDULER_TIMEOUT_S", 1.0)
    monkeypatch.setattr(sweep_command, "warm_up", lambda *a: pytest.fail("the core loaded first"))
    study = tmp_path / "s.toml"
    study.write_text("[defaults]\ncase = 1\n")
    argv = ["sweep", str(study), "--out", str(tmp_path / "r.csv"), "--scheduler"]
    assert main([*argv, "tcp://127.0.0.1:1"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "--scheduler tcp://127.0.0.1:1: no Dask scheduler answered within 1 s" in err
    assert "Traceback" not in err and not (tmp_path / "r.csv").exists()


def test_ctrl_c_on_a_dask_sweep_prints_one_line(tmp_path, monkeypatch, capsys):
    """Interrupted Dask sweeps printed 50-80 lines of tornado tracebacks in 2 of 4 tries: the
    client's connections, torn down, log errors with tracebacks as the client closes. The
    interrupted sweep now closes it with Dask's logs silenced: one line, exit 130."""

    import omni_analysis.cli.sweep as sweep_command

    class NoisyClient:  # closes as a real client does when its connections are torn down
        def get_executor(self):
            return None

        def close(self):
            try:
                raise OSError("Stream is closed")
            except OSError:
                logging.getLogger("distributed.client").exception("connection to scheduler")
                logging.getLogger("tornado.application").exception("Exception in callback")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_command, "_dask_client", lambda address, error: NoisyClient())
    monkeypatch.setattr(sweep_command, "warm_up", lambda *a: None)
    monkeypatch.setattr("omni_analysis.sweep.runner.run_sweep", interrupted)
    pytest.importorskip("distributed")  # its configuration sets its loggers' levels
    to_stderr = logging.StreamHandler(sys.stderr)  # as Python's last-resort handler prints
    for name in ("distributed", "tornado", "asyncio"):  # restored after the test
        logger = logging.getLogger(name)
        monkeypatch.setattr(logger, "level", logger.level)
        monkeypatch.setattr(logger, "handlers", [to_stderr])
    for name in ("distributed.client", "tornado.application"):  # as Dask's configuration does
        monkeypatch.setattr(logging.getLogger(name), "level", logging.INFO)
    study = tmp_path / "s.toml"
    study.write_text("[defaults]\ncase = 1\n")
    argv = ["sweep", str(study), "--out", str(tmp_path / "r.csv"), "--scheduler", "tcp://h:1"]
    try:
        assert main(argv) == 130
    finally:
        logging.disable(logging.NOTSET)  # the CLI silenced logging for the rest of its process
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err


def test_a_sweep_runs_the_users_controller_from_a_factory():
    """A task names its controller as 'module:function' (a study file) or the function (the
    API); the user's controller is added to the reference's feedforward, from the offset."""
    from tests import sweep_controllers

    base = {"case": 1, "t_final": 6.0, "offset": 0.05}
    tasks = [
        dict(base, task_id="none", controller="tests.sweep_controllers:no_feedback"),
        dict(base, task_id="p", controller=sweep_controllers.position_feedback),
    ]
    df = run_sweep(tasks, workers=2, progress=False).set_index("task_id")
    assert list(df["status"]) == ["ok", "ok"], df["error"].tolist()
    assert df.loc["p", "controller"] == "tests.sweep_controllers:position_feedback"
    # feedforward alone keeps the 5 cm offset; the position feedback corrects it
    assert df.loc["none", "position_error_max_second_half"] > 0.04
    assert (
        df.loc["p", "position_error_max_second_half"]
        < 0.5 * df.loc["none", "position_error_max_second_half"]
    )


def test_a_failing_user_controller_fails_its_task_only_naming_it():
    base = {"case": 1, "t_final": 0.5}
    tasks = [
        dict(base, task_id="nan", controller="tests.sweep_controllers:nan_output"),
        dict(base, task_id="factory", controller="tests.sweep_controllers:broken_factory"),
        dict(base, task_id="ok"),
    ]
    df = run_sweep(tasks, progress=False).set_index("task_id")
    assert list(df["status"]) == ["failed", "failed", "ok"]
    assert (
        "controller 'tests.sweep_controllers:nan_output': the run failed" in df.loc["nan", "error"]
    )
    assert "its factory failed: RuntimeError: no gains" in df.loc["factory", "error"]


@pytest.mark.parametrize(
    ("controller", "match"),
    [
        ("no_such_module_xyz:make", "cannot import module 'no_such_module_xyz'"),
        ("tests.sweep_controllers:missing", "has no 'missing'"),
        ("pid", "controller must be None, 'average', 'switching' or a factory"),
        (lambda robot, ref: None, "must be a module-level function"),
    ],
)
def test_a_controller_factory_that_cannot_be_found_is_refused_before_running(controller, match):
    with pytest.raises(ValueError, match=match):
        normalise_tasks([{"case": 1, "controller": controller}], P)


def test_a_study_file_names_a_controller_beside_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "path", list(sys.path))  # the CLI adds the study's folder
    (tmp_path / "my_gains.py").write_text(
        "import numpy as np\n\n\ndef hold(robot, reference):\n"
        "    return lambda t, x: np.zeros(robot.n_wheels)\n"
    )
    study = tmp_path / "study.toml"
    study.write_text('[defaults]\ncase = 1\nt_final = 0.5\ncontroller = "my_gains:hold"\n')
    out = tmp_path / "rows.csv"
    assert main(["sweep", str(study), "--out", str(out), "--quiet"]) == EXIT_OK
    assert read_results(out)["controller"].tolist() == ["my_gains:hold"]


def test_dt_with_a_users_controller_is_refused_naming_whose_it_is():
    task = {"case": 1, "controller": "tests.sweep_controllers:no_feedback", "dt": 0.01}
    with pytest.raises(ValueError, match="carries its own"):
        normalise_tasks([task], P)
