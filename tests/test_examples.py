"""The examples run as written."""

import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_open_loop_example(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["open_loop_study.py", str(tmp_path)])
    runpy.run_path(str(EXAMPLES / "open_loop_study.py"), run_name="__main__")
    assert len(list(tmp_path.glob("*.png"))) == 10
    assert "case 1: switches per wheel" in capsys.readouterr().out


def test_ci_stability_example_runs(tmp_path):
    import os
    import shutil
    import subprocess

    exe = shutil.which("omni-analysis") or str(Path(sys.executable).with_name("omni-analysis"))
    env = dict(os.environ, PATH=f"{Path(exe).parent}:{os.environ.get('PATH', '')}")
    out = subprocess.run(
        ["bash", str(EXAMPLES / "ci_stability_check.sh")],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "stability.json").exists()


def test_closed_loop_example(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["closed_loop.py", str(tmp_path)])
    runpy.run_path(str(EXAMPLES / "closed_loop.py"), run_name="__main__")
    assert (tmp_path / "case2_tracking_error.png").stat().st_size > 10_000
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("average") and lines[1].startswith("switching")


def test_wheel_angle_sweep_example_runs_and_resumes(tmp_path, monkeypatch, capsys):
    out = tmp_path / "sweep.csv"
    monkeypatch.setattr(sys, "argv", ["wheel_angle_sweep.py", str(out)])
    runpy.run_path(str(EXAMPLES / "wheel_angle_sweep.py"), run_name="__main__")
    first = capsys.readouterr().out
    assert "120 tasks: 120 ok, 0 failed, 0 reused" in first
    assert first.count("largest position error median") == 3
    runpy.run_path(str(EXAMPLES / "wheel_angle_sweep.py"), run_name="__main__")
    assert "120 reused" in capsys.readouterr().out


def test_robot_file_is_the_papers_robot_with_every_field_and_unit():
    """examples/robot.toml spells out the paper's robot, each field commented with its unit."""
    import tomllib

    from omni_analysis import RobotParameters
    from omni_analysis.model.parameters import SCALAR_FIELDS

    path = EXAMPLES / "robot.toml"
    assert RobotParameters.from_file(path) == RobotParameters.paper()
    given = set(tomllib.loads(path.read_text()))
    assert set(SCALAR_FIELDS) - {"kb"} <= given and "kb_rpm_per_volt" in given
    for line in path.read_text().splitlines():
        if "=" in line and not line.startswith("#"):
            assert "[" in line.split("#", 1)[1], f"no unit in: {line}"


def test_four_wheel_robot_file_runs_the_lmi_check(tmp_path):
    from omni_analysis import RobotParameters
    from omni_analysis.cli import main

    robot = RobotParameters.from_file(EXAMPLES / "robot4.toml")
    assert robot.n_wheels == 4 and robot.m == 40.0
    out = tmp_path / "stability.json"
    assert main(["lmi", "--params", str(EXAMPLES / "robot4.toml"), "--json", str(out)]) == 0
    assert out.exists()


def test_study_file_runs_as_a_sweep(tmp_path, capsys):
    import pandas as pd

    from omni_analysis.cli import main

    out = tmp_path / "results.csv"
    assert main(["sweep", str(EXAMPLES / "study.toml"), "--out", str(out)]) == 0
    rows = pd.read_csv(out)
    assert len(rows) == 48 and (rows["status"] == "ok").all()
    assert sorted(rows["param_D_in"].unique()) == [0.18, 0.2, 0.22]
    capsys.readouterr()


def test_help_shows_the_example_files(capsys):
    import pytest

    from omni_analysis.cli import main

    for command, example in (
        ("report", "examples/robot.toml"),
        ("lmi", "examples/robot4.toml"),
        ("sweep", "examples/study.toml"),
    ):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert example in capsys.readouterr().out


@pytest.mark.slow
def test_identify_robot_example(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["identify_robot.py", str(tmp_path)])
    runpy.run_path(str(EXAMPLES / "identify_robot.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert out.startswith("m ") and "offsets" in out and "predicts run2" in out
    assert (tmp_path / "fitted.toml").exists()
