"""The command line: reports written atomically, bad parameter files fail cleanly."""

import json

import pytest

from omni_analysis.cli import main


def test_report_writes_model_and_summary(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", "--out", str(out)]) == 0
    text = (out / "model.md").read_text()
    assert "| `p0` | n² I0 / R² | 2.425 | kg |" in text
    assert text.count("\n| ") >= 8 + 11
    data = json.loads((out / "summary.json").read_text())
    assert data["schema"] == "omni_analysis.summary/1"
    assert len(data["model"]["modes"]) == 9
    assert "wrote" in capsys.readouterr().out


def test_bad_params_file_fails_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"D_in": 0.4}')
    out = tmp_path / "rep"
    assert main(["report", "--out", str(out), "--params", str(bad)]) == 2
    assert "D_in must be smaller than D_out" in capsys.readouterr().err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.json"]


def test_unknown_option_exits_with_usage():
    with pytest.raises(SystemExit) as exc:
        main(["report", "--bogus"])
    assert exc.value.code == 2
