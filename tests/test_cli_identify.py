"""``omni-analysis identify``: its files, its report and its exit-code contract."""

from __future__ import annotations

import errno
import shutil
from importlib.resources import files

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.cli import EXIT_FAILED, EXIT_IO, EXIT_OK, EXIT_USAGE, main
from omni_analysis.cli.identify import HEADER

EXAMPLE = files("omni_analysis") / "data" / "example_log.csv"


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("identify")
    shutil.copy(EXAMPLE, out / "run.csv")
    code = main(
        ["identify", str(out / "run.csv"), "--out", str(out / "fitted.toml"), "--report",
         str(out / "report"), "--quiet"]
    )  # fmt: skip
    return code, out


@pytest.fixture(scope="module")
def short_log(tmp_path_factory):
    """4 s of a robot that differs from the paper's only in its mass: quick to fit."""
    from omni_analysis.studies.experiment import excitation_voltages

    robot = oa.RobotParameters.paper()
    t, u = excitation_voltages(robot, 4.0, u_max=12.0)
    log = oa.simulated_log(robot.replace(m=36.0), t, u, encoder_offsets=[0.3, 0.9, 0.1])
    return log.to_csv(tmp_path_factory.mktemp("short") / "short.csv")


def test_identify_writes_a_parameter_file_and_a_report_that_the_other_commands_read(
    fitted, tmp_path
):
    code, out = fitted
    assert code == EXIT_OK
    robot = oa.RobotParameters.from_file(out / "fitted.toml")
    # the example log's robot (examples/identify_robot.py): m 36, Iv 1.55, D 0.21/0.28
    assert robot.m == pytest.approx(36.0, rel=1e-3) and robot.D_out == pytest.approx(0.28, rel=1e-3)
    names = sorted(p.name for p in (out / "report").iterdir())
    assert names == [
        ".omni-analysis-manifest.json",
        "identification.md",
        "identification_fit.png",
        "identification_intervals.png",
        "identification_residuals.png",
    ]
    text = (out / "report" / "identification.md").read_text()
    assert "**Converged**" in text and "| `D_out` |" in text and "Encoder offsets" in text
    # the identified robot's LMI check and (open-loop) reports run from the written file
    assert main(["lmi", "--params", str(out / "fitted.toml"), "--quiet"]) == EXIT_OK
    skip = "stability,certificates,closed_loop,design"
    code = main(
        ["report", "--params", str(out / "fitted.toml"), "--out", str(tmp_path), "--skip", skip,
         "--cases", "1", "-q", "--jobs", "1"]
    )  # fmt: skip
    assert code == EXIT_OK and (tmp_path / "open_loop.md").exists()


@pytest.fixture(scope="module")
def short_fit(short_log):
    """``identify`` of the short log, fitting ``m``: computed once."""
    return oa.identify(short_log, oa.RobotParameters.paper(), ("m",))


@pytest.fixture
def fitted_once(short_fit):
    """Make the command reuse ``short_fit`` (its file handling and exit codes still run)."""
    import omni_analysis.studies.identification as identification

    def use(monkeypatch):
        monkeypatch.setattr(identification, "identify", lambda *args, **kwargs: short_fit)

    return use


def test_a_second_run_replaces_its_own_file_but_not_a_users(
    short_log, tmp_path, monkeypatch, fitted_once
):
    fitted_once(monkeypatch)
    user, ours = tmp_path / "mine.toml", tmp_path / "fitted.toml"
    user.write_text("m = 1.0\n")
    ours.write_text(HEADER + " to an earlier log\nm = 1.0\n")  # as an earlier run left it
    code = main(["identify", str(short_log), "--out", str(user), "--quiet", "--fit", "m"])
    assert code == EXIT_USAGE and user.read_text() == "m = 1.0\n"
    assert main(["identify", str(short_log), "--out", str(ours), "-q", "--fit", "m"]) == 0
    assert oa.RobotParameters.from_file(ours).m == pytest.approx(36.0, rel=1e-3)


@pytest.mark.parametrize(
    ("lines", "match"),
    [
        (["t,u1,u2,u3,phi1,phi2", "0,1,2,3,0,0"], "missing column"),
        (["t,u1,u2,u3,phi1,phi2,phi3", "0,1,2,3,0,0,0", "0,1,2,3,0,0,0"], "does not increase"),
    ],
)
def test_a_bad_log_exits_2_before_fitting_and_writes_nothing(tmp_path, lines, match, capsys):
    log = tmp_path / "log.csv"
    log.write_text("\n".join(lines) + "\n")
    assert main(["identify", str(log), "--out", str(tmp_path / "f.toml")]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert str(log) in err and match in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]


def test_an_unknown_field_to_fit_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["identify", "log.csv", "--out", str(tmp_path / "f.toml"), "--fit", "m,mass"])
    assert exit_.value.code == EXIT_USAGE and "expected distinct fields" in capsys.readouterr().err


def test_a_missing_log_exits_2(tmp_path):
    assert main(["identify", str(tmp_path / "none.csv"), "--out", str(tmp_path / "f")]) == 2


def test_fields_the_log_cannot_separate_exit_1_without_a_parameter_file(
    short_log, tmp_path, capsys
):
    target = tmp_path / "kt_ra.toml"
    # with kb fixed, kt and Ra enter the model only as kt/Ra (docs/model.md §1)
    code = main(["identify", str(short_log), "--out", str(target), "--fit", "kt,Ra", "-q"])
    assert code == EXIT_FAILED and not target.exists()
    err = capsys.readouterr().err
    assert "does not determine kt, Ra" in err or "not separately identifiable" in err, err


def test_a_report_folder_holding_another_output_is_refused(short_log, tmp_path):
    (tmp_path / "rep").mkdir()
    (tmp_path / "rep" / ".omni-analysis-manifest.json").write_text(
        '{"written_by": "omni-analysis report", "files": {"summary.json": "0"}}'
    )
    code = main(
        ["identify", str(short_log), "--out", str(tmp_path / "f.toml"), "--report",
         str(tmp_path / "rep"), "-q"]
    )  # fmt: skip
    assert code == EXIT_USAGE and not (tmp_path / "f.toml").exists()


def test_an_unwritable_output_exits_3_and_leaves_nothing(
    short_log, tmp_path, monkeypatch, fitted_once
):
    import tempfile

    fitted_once(monkeypatch)

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", read_only)
    code = main(["identify", str(short_log), "--out", str(tmp_path / "f.toml"), "-q", "--fit", "m"])
    assert code == EXIT_IO
    assert list(tmp_path.iterdir()) == []


def test_the_shipped_example_log_is_what_its_script_makes(tmp_path):
    import runpy
    import sys

    made = tmp_path / "example.csv"
    argv = sys.argv
    try:
        sys.argv = ["identify_robot.py", "--example", str(made)]
        runpy.run_path("examples/identify_robot.py", run_name="__main__")
    finally:
        sys.argv = argv
    robot = oa.RobotParameters.paper()
    shipped, again = oa.read_log(EXAMPLE, robot), oa.read_log(made, robot)
    np.testing.assert_allclose(again.voltages, shipped.voltages, rtol=1e-9)
    # readings within one count: the last digit of a simulation may differ between machines
    q = 2 * np.pi / 10_000
    np.testing.assert_allclose(again.encoder_angles, shipped.encoder_angles, atol=1.01 * q)
    np.testing.assert_allclose(again.pose, shipped.pose, atol=1e-8)


@pytest.mark.slow
def test_the_fitted_file_runs_the_reports(fitted, tmp_path):
    _, out = fitted
    code = main(["report", "--params", str(out / "fitted.toml"), "--out", str(tmp_path), "-q"])
    assert code == EXIT_OK and (tmp_path / "summary.json").exists()
