"""Hostile inputs: malformed files, edge arguments and bad command lines.

Each entry is an input that a careless or hostile user could give (a traceback, a silent
wrong answer, a hang or a wrong exit code would be the failure); each must be a clear error
naming what to fix, or the right answer. Faults that need processes
and signals live beside the code they test: the report folder (``test_safe_output.py``:
forged manifests, linked subfolders, killed runs' staging folders), the LMI solver
(``test_lmi_conic.py``: a termination during a solve),
sweeps (``test_sweep.py``: two sweeps into one file, torn rows, a killed worker, an
unreachable scheduler, Ctrl-C on Dask), the simulator (``test_simulation_limits.py``: the
impact reset's instants, the runaway guard, undeclared PWM) and the compiled core's cache
(``test_compiled_core.py``).
"""

from __future__ import annotations

import math
import re

import control
import numpy as np
import pytest

from omni_analysis import RobotParameters, simulate
from omni_analysis.certify.contraction import contraction_certificate, largest_certified_box
from omni_analysis.certify.stability import stability_checks
from omni_analysis.cli import main
from omni_analysis.control.synthesis import synthesize_velocity_feedback
from omni_analysis.lmi import common_lyapunov, max_common_decay_rate, verify_certificate
from omni_analysis.reporting import write_reports
from omni_analysis.simulation import SimulationError
from omni_analysis.sweep import expand_study, load_study, normalise_tasks, run_sweep

P = RobotParameters.paper()


def _wheels(n: int) -> str:
    return "psi = [" + ", ".join(repr(2 * math.pi * k / n + 0.1) for k in range(n)) + "]\n"


# --- parameter files --------------------------------------------------------------------

PARAMETER_FILES = [
    ("kb-bool", "r.toml", b"kb_rpm_per_volt = true\n", "kb_rpm_per_volt"),
    ("kb-string", "r.toml", b'kb_rpm_per_volt = "328"\n', "kb_rpm_per_volt"),
    ("mass-string", "r.toml", b'm = "33"\n', "parameter m must be a real number"),
    ("deep-json", "r.json", b"[" * 50_000 + b"]" * 50_000, "nests lists or tables deeper"),
    ("deep-toml", "r.toml", b"a = " + b"[" * 50_000 + b"]" * 50_000, "nests lists or tables"),
    ("int-beyond-float", "r.json", b'{"m": 1' + b"0" * 400 + b"}", "integer of about 401 digits"),
    ("int-beyond-4300-digits", "r.json", b'{"m": 1' + b"0" * 5000 + b"}", "is not valid JSON"),
    ("not-utf8", "r.toml", b"m = 33.0 # caf\xe9\n", "is not UTF-8 text"),
    ("psi-deg-string", "r.toml", b'psi_deg = "90, 210"\n', "psi_deg must be a list"),
    ("psi-and-psi-deg", "r.toml", b"psi = [1, 2, 4]\npsi_deg = [1, 2, 4]\n", "both psi and"),
    ("unknown-field", "r.toml", b"mass = 33\n", r"unknown parameter\(s\) \['mass'\]"),
    ("duplicate-key", "r.json", b'{"m": 33, "m": 34}', "key 'm' appears twice"),
    ("thirteen-wheels", "r.toml", _wheels(13).encode(), "at most 12 wheels"),
    ("negative-radius", "r.toml", b"D_in = -0.2\n", "D_in must be finite and positive"),
]


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [(f, c, m) for _, f, c, m in PARAMETER_FILES],
    ids=[i for i, *_ in PARAMETER_FILES],
)
def test_bad_parameter_files_are_errors_naming_the_file(tmp_path, name, content, match):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(ValueError, match=match) as err:
        RobotParameters.from_file(path)
    assert name in str(err.value)


# --- study files ------------------------------------------------------------------------

STUDY_FILES = [
    (
        "count-float",
        "[defaults]\ncase = 1\n[random]\ncount = 2.7\n",
        "random.count must be a whole",
    ),
    ("count-string", '[defaults]\ncase = 1\n[random]\ncount = "abc"\n', "random.count must be"),
    ("seed-negative", "seed = -1\n[defaults]\ncase = 1\n", "seed must be a whole number"),
    ("seed-float", "seed = 1.5\n[defaults]\ncase = 1\n", "seed must be a whole number"),
    ("grid-list", "grid = [1, 2]\n[defaults]\ncase = 1\n", "grid must be a table"),
    ("params-number", "[defaults]\ncase = 1\nparams = 5\n", "params must be a table"),
    ("tasks-number", "tasks = 5\n", r"tasks must be a list of tables"),
    ("params-unknown", '[defaults]\ncase = 1\n[grid]\n"params.foo" = [1, 2]\n', "unknown robot"),
    ("not-utf8", "[defaults]\ncase = 1\n# caf\xe9\n", "is not UTF-8 text"),
    ("deep", "a = " + "[" * 50_000 + "]" * 50_000 + "\n", "nests lists or tables too deep"),
    ("t-final-beyond-float", "[defaults]\ncase = 1\nt_final = 1" + "0" * 400 + "\n", "t_final"),
    ("t-final-4300-digits", "[defaults]\ncase = 1\nt_final = 1" + "0" * 5000 + "\n", "not valid"),
    (
        "angles-beyond-float",
        "[[tasks]]\ncase = 1\nwheel_angles = [0, 0, 1" + "0" * 400 + "]\n",
        "wheel_angles must be 3 finite angles",
    ),
    (
        "billion-tasks",
        '[defaults]\ncase = 1\n[grid]\n"params.m" = ['
        + ", ".join(str(k + 1) for k in range(1000))
        + ']\n"params.Iv" = ['
        + ", ".join(str(k + 1) for k in range(1000))
        + ']\n"params.n" = ['
        + ", ".join(str(k + 1) for k in range(1000))
        + "]\n",
        "expands to 1000000000 tasks",
    ),
    ("unknown-key", "[defaults]\ncase = 1\nspeed = 2\n", r"unknown key\(s\) \['speed'\]"),
    ("case-and-reference", '[defaults]\ncase = 1\nreference = {kind = "line"}\n', "exactly one"),
]


@pytest.mark.parametrize(
    ("text", "match"), [(t, m) for _, t, m in STUDY_FILES], ids=[i for i, *_ in STUDY_FILES]
)
def test_bad_study_files_are_errors_naming_what_to_fix(tmp_path, text, match):
    path = tmp_path / "study.toml"
    path.write_bytes(text.encode("latin-1") if "\xe9" in text else text.encode())
    with pytest.raises(ValueError, match=match):
        normalise_tasks(load_study(path, P), P)


def test_a_study_of_tasks_only_adds_no_empty_grid_point():
    tasks = expand_study({"tasks": [{"case": 1, "t_final": 0.2}]}, P)
    assert len(tasks) == 1 and run_sweep(tasks, progress=False)["status"].tolist() == ["ok"]


# --- certificate searches and checks ----------------------------------------------------

A_STABLE = [np.diag([-1.0, -2.0])]

CERTIFICATE_ARGUMENTS = [
    (
        "verify-tol-1e-300",
        lambda: verify_certificate([np.diag([0.0, -1.0])], np.eye(2), 0.0, tol=1e-300),
        "tol must be at least",
    ),
    (
        "verify-negative-rate",
        lambda: verify_certificate([np.diag([1.0, -1.0])], np.eye(2), -2.0),
        "decay_rate must be >= 0",
    ),
    ("verify-nan-rate", lambda: verify_certificate(A_STABLE, np.eye(2), math.nan), "finite"),
    ("verify-inf-rate", lambda: verify_certificate(A_STABLE, np.eye(2), math.inf), "finite"),
    ("verify-string-rate", lambda: verify_certificate(A_STABLE, np.eye(2), "1"), "finite rate"),
    ("lyapunov-negative-rate", lambda: common_lyapunov(A_STABLE, decay_rate=-1.0), ">= 0"),
    ("lyapunov-zero-margin", lambda: common_lyapunov(A_STABLE, margin=0.0), "margin"),
    ("decay-tol-zero", lambda: max_common_decay_rate(A_STABLE, tol=0.0), "tol must be"),
    ("decay-iterations-bool", lambda: max_common_decay_rate(A_STABLE, max_iter=True), "max_iter"),
    (
        "synthesis-max-rate-nan",
        lambda: synthesize_velocity_feedback(P, max_rate=math.nan),
        "max_rate must be finite",
    ),
    ("synthesis-tol-zero", lambda: synthesize_velocity_feedback(P, tol=0), "tol must be"),
    ("box-max-factor-negative", lambda: largest_certified_box(P, max_factor=-5), "max_factor"),
    (
        "box-max-factor-inf",
        lambda: largest_certified_box(P, max_factor=math.inf),
        "max_factor must be finite",
    ),
    ("box-tol-negative", lambda: largest_certified_box(P, tol=-1), "tol must be"),
    ("box-min-rate-nan", lambda: largest_certified_box(P, min_rate=math.nan), "min_rate"),
    ("box-a-tuple", lambda: largest_certified_box(P, box=(1.0, 1.0, 24.0)), "VelocityBox"),
    ("contraction-a-tuple", lambda: contraction_certificate(P, (1.0, 1.0, 24.0)), "VelocityBox"),
    (
        "lmi-eleven-wheels",
        lambda: stability_checks(
            RobotParameters.paper(psi=[2 * math.pi * k / 11 + 0.1 for k in range(11)])
        ),
        "at most 10 wheels",
    ),
]


@pytest.mark.parametrize(
    ("call", "match"),
    [(c, m) for _, c, m in CERTIFICATE_ARGUMENTS],
    ids=[i for i, *_ in CERTIFICATE_ARGUMENTS],
)
def test_certificate_arguments_are_checked_before_solving(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_a_problem_beyond_double_precision_is_unverifiable_not_infeasible():
    cert = common_lyapunov([np.diag([-1e-8, -1e8])])
    assert cert.status == "unverifiable" and not cert.verified


# --- simulation -------------------------------------------------------------------------


def _outputs(values):
    return control.nlsys(None, lambda t, x, u, p: values, inputs=["vx"], outputs=3, name="c")


SIMULATION_ARGUMENTS = [
    (
        "controller-dt-nan",
        dict(
            controller=control.nlsys(
                None, lambda t, x, u, p: np.zeros(3), inputs=["vx"], outputs=3, dt=math.nan
            )
        ),
        "dt",
    ),
    (
        "controller-booleans",
        dict(controller=_outputs(np.array([True, False, True]))),
        "not real numbers",
    ),
    ("callable-booleans", dict(controller=lambda t, x: np.array([True, False, True])), "bool"),
    ("params-not-a-dict", dict(params=[("m", 40.0)]), "params must be a dict"),
    ("params-unknown-field", dict(params={"mass": 40.0}), "unknown robot parameter"),
    ("tolerances-not-options", dict(tolerances={"rtol": 1e-6}), "tolerances must be a Tolerances"),
]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [(k, m) for _, k, m in SIMULATION_ARGUMENTS],
    ids=[i for i, *_ in SIMULATION_ARGUMENTS],
)
def test_bad_simulation_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(P, np.zeros(3), 0.1, **kwargs)


def test_a_sample_time_of_a_nanosecond_is_refused_before_allocating():
    fast = control.nlsys(None, lambda t, x, u, p: np.zeros(3), inputs=["vx"], outputs=3, dt=1e-9)
    with pytest.raises(SimulationError, match="more than the work budget"):
        simulate(P, np.zeros(3), 30.0, controller=fast)


def test_a_controller_cannot_change_the_state_it_is_given():
    def zeroing(t, x):
        x[:] = 0.0  # a slip in a user's controller
        return np.zeros(3)

    with pytest.raises(ValueError, match="read-only"):
        simulate(P, np.zeros(3), 0.1, controller=zeroing, initial_state=[0, 0, 0, 1, 0, 0, 0, 0, 0])


def test_directions_in_degrees_warn():
    with pytest.warns(UserWarning, match="more than a full turn"):
        RobotParameters.paper(psi=(0.0, 90.0, 180.0, 270.0))


def test_reports_of_too_many_wheels_are_refused_before_computing(tmp_path):
    seven = RobotParameters.paper(psi=[2 * math.pi * k / 7 + 0.1 for k in range(7)])
    with pytest.raises(ValueError, match="at most 6 wheels"):
        write_reports(seven, tmp_path / "out")
    assert not (tmp_path / "out").exists()


# --- the command line -------------------------------------------------------------------

COMMAND_LINES = [
    (["report", "--wheel-angles", "nan", "0", "0"], 2, "--wheel-angles: expected a finite"),
    (["report", "--wheel-angles", "1e12", "0", "0"], 2, "--wheel-angles: expected a finite"),
    (["lmi", "--min-decay-rate", "nan"], 2, "--min-decay-rate: expected a finite"),
    (["lmi", "--min-decay-rate", "inf"], 2, "--min-decay-rate: expected a finite"),
    (["lmi", "--u-max", "0"], 2, "--u-max: expected a finite number above 0"),
    (["lmi", "--u-max", "-5"], 2, "--u-max: expected a finite number above 0"),
    (["lmi", "--u-max", "1e9"], 2, "--u-max: expected a finite number above 0"),
    (
        ["sweep", "s.toml", "--out", "r.csv", "--workers", "2", "--scheduler", "tcp://h:1"],
        2,
        "not allowed with argument",
    ),
    (["report", "--cases", "3"], 2, "--cases"),
    (["report", "--skip", "bogus"], 2, "bogus"),
    (["lmi", "--solver", "MOSEK"], 2, "--solver"),
]


@pytest.mark.parametrize(
    ("argv", "code", "match"), COMMAND_LINES, ids=[" ".join(a) for a, *_ in COMMAND_LINES]
)
def test_bad_command_lines_exit_with_usage_naming_the_option(argv, code, match, capsys):
    try:
        got = main(argv)
    except SystemExit as stop:  # argparse's own refusals
        got = stop.code
    assert got == code
    assert re.search(match, capsys.readouterr().err)


@pytest.mark.parametrize(("command", "wheels"), [("report", 7), ("lmi", 11)])
def test_commands_refuse_robots_beyond_their_wheel_limit_up_front(
    tmp_path, command, wheels, capsys
):
    robot = tmp_path / "robot.toml"
    robot.write_text(_wheels(wheels))
    argv = [command, "--params", str(robot)] + (
        ["--out", str(tmp_path / "r")] if command == "report" else []
    )
    assert main(argv) == 2
    assert f"this robot has {wheels}" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_every_lmi_option_has_help(capsys):
    with pytest.raises(SystemExit):
        main(["lmi", "--help"])
    assert "the conic solver" in capsys.readouterr().out
