"""The command line: reports written atomically, bad parameter files fail cleanly."""

import json

import pytest

from omni_analysis.cli import main


def test_report_end_to_end(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", "--out", str(out)]) == 0
    text = (out / "model.md").read_text()
    assert "| `p0` | n² I0 / R² | 2.425 | kg |" in text
    assert text.count("\n| ") >= 8 + 11
    data = json.loads((out / "summary.json").read_text())
    assert data["schema"] == "omni_analysis.summary/1"
    assert len(data["model"]["modes"]) == 9
    assert set(data["cases"]) == {"1", "2"}
    for case in data["cases"].values():
        assert len(case["switch_counts"]) == 3 and all(n > 0 for n in case["switch_counts"])
        assert len(case["max_position_error"]) == 3
        assert case["sliding_episodes"] == len(case["sliding"])
    assert len(data["paper_statements"]) == 6
    ol = (out / "open_loop.md").read_text()
    for key in ("1", "2"):
        for name in ("pose", "path", "velocity", "voltages", "contact_radius"):
            png = out / "figures" / f"case{key}_{name}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert png.stat().st_size > 20_000
            assert f"figures/case{key}_{name}.png" in ol
    # every table row has the same number of cells as its header
    for block in ol.split("\n\n"):
        rows = [r for r in block.splitlines() if r.startswith("|")]
        if rows:
            assert len({r.count("|") for r in rows}) == 1, block
    assert "wrote" in capsys.readouterr().out


def test_report_one_case_with_wheel_angles(tmp_path):
    out = tmp_path / "rep"
    assert (
        main(["report", "--out", str(out), "--cases", "1", "--wheel-angles", "0.1", "0.2", "0.3"])
        == 0
    )
    data = json.loads((out / "summary.json").read_text())
    assert set(data["cases"]) == {"1"} and data["paper_statements"] == []


def test_bad_wheel_angles_fail_cleanly(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", "--out", str(out), "--wheel-angles", "0.1", "0.2"]) == 2
    assert "wheel_angles must be 3 finite angles" in capsys.readouterr().err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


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
