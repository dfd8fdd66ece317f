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
