"""The examples run as written."""

import runpy
import sys
from pathlib import Path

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


def test_certified_tracking_example(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["certified_tracking.py"])
    runpy.run_path(str(EXAMPLES / "certified_tracking.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "verified True" in out and out.count("(holds: True)") == 2
