"""The command line: reports written atomically, bad parameter files fail cleanly."""

import json
import re
import runpy
import shutil
import sys
from pathlib import Path

import pytest

from omni_analysis.cli import main
from omni_analysis.cli.report import REPORT_SECTIONS
from omni_analysis.model.parameters import RobotParameters
from omni_analysis.reporting import (
    MANIFEST,
    OPTIONAL_SECTIONS,
    report_files,
    validate_summary,
    write_reports,
)
from omni_analysis.reporting.analyses import DesignSize
from omni_analysis.reporting.sections import DESIGN_FIGURES

from .conftest import FIXTURE_DESIGN_SIZE


def test_report_end_to_end(paper_report):
    out, stdout, stderr = paper_report
    text = (out / "model.md").read_text()
    assert "| `p0` | n² I0 / R² | 2.425 | kg |" in text
    assert text.count("\n| ") >= 8 + 11
    data = json.loads((out / "summary.json").read_text())
    assert data["schema"] == "omni_analysis.summary/3"
    assert len(data["model"]["modes"]) == 9
    assert set(data["cases"]) == {"1", "2"}
    for case in data["cases"].values():
        assert len(case["switch_counts"]) == 3 and all(n > 0 for n in case["switch_counts"])
        assert len(case["max_position_error"]) == 3
        assert case["sliding_episodes"] == len(case["sliding"])
    assert len(data["paper_statements"]) == 6
    validate_summary(data)
    for case in data["cases"].values():
        # the analytic worst-case bound is never below the measured perturbation
        assert case["perturbation_bound"] >= case["max_perturbation_norm"]
        assert case["perturbation_bound_ratio_min"] >= 1.0
        sw = case["switching"]
        assert all(
            abs(s - p) <= 0.1 * p + 3
            for s, p in zip(sw["switch_counts"], sw["predicted_switch_counts"], strict=True)
        )
    assert data["stability"]["all_verified"] is True
    assert data["certificates"]["all_verified"] is True
    for check in data["certificates"]["error_bounds"].values():
        assert check["holds"] is True  # the measured error is inside the certified bound
    for name in (
        "certificates.md",
        "README.md",
        "model.md",
        "open_loop.md",
        "switching.md",
        "perturbation.md",
        "stability.md",
        "closed_loop.md",
    ):
        assert (out / name).stat().st_size > 200
    assert not list(out.parent.glob(".omni-report-*")), "no temporary folder left behind"
    assert not list(out.glob(".omni-report-*")), "no staging folder left behind"
    assert sorted(json.loads((out / MANIFEST).read_text())["files"]) == sorted(report_files((1, 2)))
    for png in (out / "figures").glob("*.png"):
        assert png.stat().st_size > 10_000
    # open loop and switching 17, closed loop 3 x 2, design studies 7, certificates 2
    assert len(list((out / "figures").glob("*.png"))) == 17 + 6 + 7 + 2
    for key in ("1", "2"):  # an animation per case, linked from the open-loop report
        gif = out / "figures" / f"case{key}_animation.gif"
        assert gif.read_bytes()[:6] == b"GIF89a" and 100_000 < gif.stat().st_size < 3_000_000
        assert f"(figures/case{key}_animation.gif)" in (out / "open_loop.md").read_text()
    ol = (out / "open_loop.md").read_text()
    for key in ("1", "2"):
        for name in ("pose", "path", "velocity", "voltages", "contact_radius"):
            png = out / "figures" / f"case{key}_{name}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert png.stat().st_size > 20_000
            assert f"figures/case{key}_{name}.png" in ol
    # every table row has the same number of cells as its header
    for md in out.glob("*.md"):
        for block in md.read_text().split("\n\n"):
            rows = [r for r in block.splitlines() if r.startswith("|")]
            if rows:
                assert len({r.count("|") - r.count("\\|") for r in rows}) == 1, (md, block)
    cl = (out / "closed_loop.md").read_text()
    for name in ("case1", "case2", "line"):
        for kind in ("error", "radii"):
            assert f"figures/closed_loop_{name}_{kind}.png" in cl
    closed = data["closed_loop"]
    assert set(closed) == {"case 1", "case 2", "line, rotating", "lmi_feedback", "regions"}
    assert all(f["verified"] for f in closed.pop("lmi_feedback").values())
    regions = closed.pop("regions")
    assert set(regions) == {"case 1", "case 2"}  # circles only
    assert all(r["verified"] and r["check"]["holds"] for r in regions.values())
    for study in closed.values():
        runs = {(r["controller"], r["timing"]): r for r in study["runs"]}
        # open loop, 2 computed-torque and 3 LMI cascades, continuous and sampled
        assert len(runs) == 1 + 2 * 2 + 3 * 2
        for (name, _), r in runs.items():
            if name.startswith("LMI cascade"):
                assert r["estimate"]["covers"] and r["estimate"]["in_box"]
        for timing in ("continuous", "sampled"):
            avg = runs[("average-model controller", timing)]["pose_error_rms"]
            sw = runs[("switching-aware controller", timing)]["pose_error_rms"]
            assert all(s_ < a for s_, a in zip(sw, avg, strict=True))  # the compensation helps
    design = data["design"]
    assert set(design["wheel_angles"]) == {"case 1", "case 2"}
    for st in design["wheel_angles"].values():
        assert st["draws"] == FIXTURE_DESIGN_SIZE[0]
        e = st["position_error"]
        assert e["min"] <= e["median"] <= e["p95"] <= e["max"]
        assert st["robust_radius_p95"]["error"] <= st["robust_radius_p95"]["average_error"]
    size = DesignSize(*FIXTURE_DESIGN_SIZE)  # a small size; the code is the report's
    assert [len(m["median"]["value"]) for m in design["maps"]] == [size.map_size] * 3
    assert all(m["draws"] == size.map_draws for m in design["maps"])
    sens = design["sensitivity"]
    assert size.sobol_samples <= sens["base_samples"] <= size.sobol_max
    assert sens["runs"] == sens["base_samples"] * (len(sens["log_error"]["groups"]) + 2)
    dg = (out / "design.md").read_text()
    for tag in DESIGN_FIGURES:
        assert f"figures/design_{tag}.png" in dg
    assert "wrote" in stdout
    assert "LMI certificates of linear models ..." in stderr  # progress on the terminal
    # strict JSON (no NaN or Infinity)
    json.loads(
        (out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"non-strict {c}")
    )


@pytest.mark.slow
def test_report_is_deterministic(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["report", "--out", str(a), "--cases", "1"]) == 0
    assert main(["report", "--out", str(b), "--cases", "1"]) == 0
    for f in sorted(a.rglob("*")):
        if f.is_file():
            assert f.read_bytes() == (b / f.relative_to(a)).read_bytes(), f


def test_validate_summary_rejects_missing_keys():
    with pytest.raises(ValueError, match=r"summary\.schema is missing"):
        validate_summary({})
    with pytest.raises(ValueError, match="must be an object"):
        validate_summary([])


def test_rerun_with_one_case_replaces_its_own_files_and_drops_stale_ones(paper_report, tmp_path):
    """A second run into an earlier report folder: the toolbox's unchanged files are
    replaced, the case-2 files and the skipped design report it no longer writes are
    removed, a user's file stays; its figures come as SVG (linked) and PNG."""
    out = tmp_path / "rep"
    shutil.copytree(paper_report[0], out)
    (out / "notes.txt").write_text("mine")
    args = ["report", "--out", str(out), "--cases", "1", "--wheel-angles", "0.1", "0.2", "0.3"]
    assert main([*args, "--skip", "design", "--quiet", "--format", "svg,png"]) == 0
    data = json.loads((out / "summary.json").read_text())
    assert set(data["cases"]) == {"1"} and data["paper_statements"] == []
    assert data["cases"]["1"]["switching"]  # a fresh case-1 run
    assert data["skipped"] == ["design"] and "design" not in data
    validate_summary(data)
    assert not list((out / "figures").glob("case2_*")), "stale case-2 figures removed"
    assert not (out / "design.md").exists() and not list((out / "figures").glob("design_*"))
    assert "(`--skip`): design." in (out / "README.md").read_text()
    assert "design.md" not in (out / "README.md").read_text()
    assert (out / "closed_loop.md").exists() and (out / "certificates.md").exists()
    assert (out / "notes.txt").read_text() == "mine"
    manifest = json.loads((out / MANIFEST).read_text())["files"]
    assert sorted(manifest) == sorted(report_files((1,), ("design",), ("svg", "png")))
    assert not list(out.glob(".omni-report-*"))
    svgs = sorted(p.stem for p in (out / "figures").glob("*.svg"))
    assert svgs == sorted(p.stem for p in (out / "figures").glob("*.png")) and len(svgs) == 15
    assert (out / "figures" / "case1_pose.svg").read_text().lstrip().startswith("<?xml")
    ol = (out / "open_loop.md").read_text()
    assert "(figures/case1_pose.svg)" in ol and "(figures/case1_pose.png)" not in ol


def test_cli_voltage_limit_default_is_the_packages():
    from omni_analysis.cli.lmi import U_MAX as CLI_U_MAX
    from omni_analysis.model.parameters import U_MAX

    assert CLI_U_MAX == U_MAX


def test_skip_names_the_optional_sections():
    full = report_files((1, 2))
    assert set(OPTIONAL_SECTIONS) == set(REPORT_SECTIONS)  # the CLI's copy of the names

    every = report_files((1, 2), skip=OPTIONAL_SECTIONS)
    assert set(every) < set(full)
    assert not any(n.startswith(("figures/design", "figures/closed_loop")) for n in every)
    for name in ("stability.md", "certificates.md", "closed_loop.md", "design.md"):
        assert name in full and name not in every
    assert "certificates.md" not in report_files((1,), skip=["certificates"])
    for bad in (["bogus"], ["design", "design"], "design"):
        with pytest.raises(ValueError, match="skip must"):
            report_files((1,), skip=bad)


def test_figure_formats_are_named(tmp_path, capsys):
    assert report_files((1,), formats=("png", "svg")).count("figures/case1_pose.svg") == 1
    assert "figures/case1_animation.gif" in report_files((1,), formats=("svg",))
    for bad in (["pdf"], ["png", "png"], []):
        with pytest.raises(ValueError, match="formats must be distinct names among png, svg"):
            report_files((1,), formats=bad)
    out = tmp_path / "rep"
    with pytest.raises(SystemExit) as exc:
        main(["report", "--out", str(out), "--format", "png,pdf"])
    assert exc.value.code == 2
    assert "expected distinct formats among png,svg; got 'png,pdf'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    from omni_analysis.cli.report import FIGURE_FORMATS as CLI_FORMATS
    from omni_analysis.reporting.sections import FIGURE_FORMATS

    assert CLI_FORMATS == FIGURE_FORMATS  # the CLI's copy of the names


def test_bad_skip_fails_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "rep"
    with pytest.raises(SystemExit) as exc:
        main(["report", "--out", str(out), "--skip", "design,bogus"])
    assert exc.value.code == 2
    assert "expected distinct names among stability,certificates" in capsys.readouterr().err
    with pytest.raises(ValueError, match="skip must name distinct sections"):
        write_reports(RobotParameters.paper(), out, skip=["plots"])
    assert list(tmp_path.iterdir()) == []


def test_validate_summary_knows_what_was_skipped(paper_report):
    data = json.loads((paper_report[0] / "summary.json").read_text())
    assert data["skipped"] == []
    without = {k: v for k, v in data.items() if k != "design"}
    with pytest.raises(ValueError, match=r"summary\.design is missing"):
        validate_summary(without)
    validate_summary({**without, "skipped": ["design"]})
    with pytest.raises(ValueError, match=r"summary\.stability is present but listed"):
        validate_summary({**without, "skipped": ["design", "stability"]})
    with pytest.raises(ValueError, match="skipped must list keys among"):
        validate_summary({**without, "skipped": ["model"]})


def test_bad_wheel_angles_fail_cleanly(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", "--out", str(out), "--wheel-angles", "0.1", "0.2"]) == 2
    assert "--wheel-angles needs 3 angles; got 2" in capsys.readouterr().err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_bad_params_file_fails_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("D_in = 0.4\n")
    out = tmp_path / "rep"
    assert main(["report", "--out", str(out), "--params", str(bad)]) == 2
    assert "D_in must be smaller than D_out" in capsys.readouterr().err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


def test_unknown_option_exits_with_usage():
    with pytest.raises(SystemExit) as exc:
        main(["report", "--bogus"])
    assert exc.value.code == 2


def test_an_interrupted_sweep_says_whether_anything_was_saved(tmp_path):
    """On SIGTERM during a huge grid's expansion it said 'finished tasks saved' with none."""
    import argparse

    from omni_analysis.cli import _partial

    args = argparse.Namespace(command="sweep", out=str(tmp_path / "r.csv"))
    assert _partial(args).startswith("no task had finished: nothing was written")
    (tmp_path / "r.csv").write_text("task_id\n")
    assert _partial(args).startswith("finished tasks saved")


def test_no_report_figure_has_a_legend_over_its_data(paper_report):
    from .conftest import REPORT_FIGURE_CHECKS

    assert len(REPORT_FIGURE_CHECKS) == 17 + 6 + 7 + 2  # every figure of the report
    assert [(what, found) for what, found in REPORT_FIGURE_CHECKS if found] == []


def test_report_captions_say_what_to_see(paper_report):
    text = (paper_report[0] / "open_loop.md").read_text()
    for title in ("Fig. 6: pose against time", "animation: the robot seen from above"):
        assert text.count(f"*{title}.*") == 2  # once per case, under its figure
    images = 0
    for md in paper_report[0].glob("*.md"):  # every figure: its caption right under it
        lines = [line for line in md.read_text().splitlines() if line.strip()]
        for k, line in enumerate(lines):
            if line.startswith("!["):
                images += 1
                assert lines[k + 1].startswith("*") and len(lines[k + 1]) > 40, (md.name, line)
    assert images == 17 + 6 + 7 + 2 + 2  # the figures and the two animations


def test_the_certified_tracking_example_prints_the_reports_cascade_estimate(
    paper_report, monkeypatch, capsys
):
    """The example's cascade run is the report's: it prints the number the report's
    summary.json holds (both computed on this machine: the LMI solver's last digits differ
    between processors, so the committed reports are not the reference)."""
    examples = Path(__file__).resolve().parent.parent / "examples"
    monkeypatch.setattr(sys, "argv", ["certified_tracking.py"])
    runpy.run_path(str(examples / "certified_tracking.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "verified True" in out and "(holds: True)" in out and "(covers: True)" in out
    summary = json.loads((paper_report[0] / "summary.json").read_text())
    run = next(
        r
        for r in summary["closed_loop"]["case 2"]["runs"]
        if r["controller"] == "LMI cascade (decay), average feedforward"
        and r["timing"] == "sampled"
    )
    printed = re.search(r"estimated ([0-9.]+) mm from the run", out)
    assert printed is not None
    assert printed.group(1) == f"{1e3 * run['estimate']['position_estimate']:.2f}"
