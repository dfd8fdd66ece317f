"""The robot as an FMI 2.0 co-simulation FMU, run by a real importer (FMPy)."""

import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

import omni_analysis as oa
from omni_analysis.cli import main

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy")

from omni_analysis.fmu import export_fmu, guard
from omni_analysis.fmu.guard import variable_table
from omni_analysis.fmu.slave import RobotSlave

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def robot_fmu(tmp_path_factory):
    return export_fmu(oa.RobotParameters.paper(), tmp_path_factory.mktemp("fmu") / "robot.fmu")


@pytest.fixture(scope="module")
def importer(robot_fmu):
    """FMPy running the FMU in a process of its own (tests/fmu_importer.py)."""
    done = subprocess.run(
        [sys.executable, str(HERE / "fmu_importer.py"), str(robot_fmu)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]  # the importer survived every call
    (line,) = [x for x in done.stdout.splitlines() if x.startswith("RESULT ")]
    return json.loads(line.removeprefix("RESULT ")), done.stdout


def test_the_model_description_passes_fmpys_validation_and_says_what_it_is(robot_fmu, importer):
    assert importer[0]["validation"] == []
    with zipfile.ZipFile(robot_fmu) as zf:
        root = ElementTree.fromstring(zf.read("modelDescription.xml"))
    assert f"omni_analysis {oa.__version__}" in root.get("description")
    assert "docs/model.md" in root.get("description")
    variables = {v.get("name"): v for v in root.iter("ScalarVariable")}
    units = {name: v[0].get("unit") for name, v in variables.items() if v[0].tag == "Real"}
    assert units["u1"] == "V" and units["omega"] == "rad/s" and units["L3"] == "m"
    assert units["m"] == "kg" and units["kb"] == "V.s/rad" and units["saturation"] == "V"
    declared = {u.get("name") for u in root.iter("Unit")}
    assert set(units.values()) <= declared
    causality = {name: v.get("causality") for name, v in variables.items()}
    assert [n for n, c in causality.items() if c == "input"] == ["u1", "u2", "u3"]
    outputs = {n for n, c in causality.items() if c == "output"}
    assert {"x", "phi3", "L1", "mode", "sliding2", "switches3", "slides"} <= outputs
    parameters = {n for n, c in causality.items() if c == "parameter"}
    assert {"m", "D_in", "psi1", "switches_per_turn", "x_0", "phi1_0"} <= parameters
    assert {"reset_impact", "sliding_filippov", "rtol", "atol", "max_step"} <= parameters


@pytest.mark.parametrize("case", ["open_loop_10ms", "open_loop_1ms"])
def test_fmpy_runs_the_paper_case_as_simulate_with_the_voltages_held(importer, case):
    found = importer[0][case]
    assert found["max_state_difference"] < 1e-8 and found["steps"] == 3000
    assert found["switches"] == found["expected_switches"]
    assert found["slides"] == found["expected_slides"]
    if case == "open_loop_10ms":
        assert found["slides"] > 0 and sum(found["switches"]) > 200


def test_a_master_feeding_back_through_the_inputs_is_simulate_with_the_sampled_law(importer):
    found = importer[0]["closed_loop"]
    assert found["max_state_difference"] < 1e-8
    assert found["switches"] == found["expected_switches"]


def test_bad_use_is_an_fmi_error_with_a_message_naming_the_variable(importer):
    """fmi2Error (3) from the FMU's checking binary, before Python is reached; the instance
    is then in FMI's error state until fmi2Reset, and runs again after it."""
    found, log = importer
    bad = found["bad_use"]
    refused = [
        "step_before_initialisation",
        "call_in_error_state",
        "negative_step",
        "nan_step",
        "zero_step",
        "step_not_where_the_last_ended",
        "parameter_after_initialisation",
        "parameter_out_of_range",
        "invalid_robot",
        "nan_input",
        "partly_bad_set",
        "output_set",
        "unknown_reference",
    ]
    assert {call: bad[call] for call in refused} == dict.fromkeys(refused, 3)
    assert bad["mass_kept"] == 33.0
    assert bad["u1_after_partly_bad_set"] == 0.0  # a refused call sets none of its values
    assert bad["good_step_after_reset"] == 0 and bad["time_reached"] == 0
    assert bad["omega_after_good_step"] != 0.0  # u2 = 1 V moved the robot
    for message in (
        "doStep before the FMU was initialised",
        "fmi2EnterInitializationMode refused: the instance is in FMI's error state",
        "communicationStepSize = -0.01 must be a positive finite time [s]",
        "communicationStepSize = nan must be a positive finite time [s]",
        "communicationStepSize = 0 must be a positive finite time [s]",
        "currentCommunicationPoint = 2.5 s must be where the last step ended (2.01 s)",
        "parameter m cannot change after initialisation (it is fixed)",
        "parameter Ra = -1 must be positive [Ohm]",
        "parameter D_in must be smaller than D_out",
        "fmi2ExitInitializationMode: the robot's parameters are not valid",
        "input u2 = nan is not a finite voltage [V]",
        "fmi2SetReal: x is an output of the FMU; it cannot be set",
        "fmi2SetReal: no Real variable has value reference 9999",
    ):
        assert message in log, message


def test_the_command_writes_an_fmu_and_never_replaces_a_users_file(tmp_path, capsys):
    out = tmp_path / "robot.fmu"
    assert main(["fmu", "--out", str(out), "--saturation", "24", "-q"]) == 0
    with zipfile.ZipFile(out) as zf:
        assert "modelDescription.xml" in zf.namelist()
    assert main(["fmu", "--out", str(out), "-q"]) == 0  # its own file: replaced
    mine = tmp_path / "mine.fmu"
    mine.write_bytes(b"my own")
    assert main(["fmu", "--out", str(mine)]) == 2
    assert "is not an FMU omni-analysis wrote; pass --force" in capsys.readouterr().err
    assert mine.read_bytes() == b"my own"
    assert main(["fmu", "--out", str(tmp_path / "robot.zip")]) == 2
    assert "path must end in .fmu" in capsys.readouterr().err
    assert main(["fmu", "--out", str(tmp_path / "x.fmu"), "--initial-state", "1", "2"]) == 2
    assert "initial_state has the wrong shape" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.fmu", "robot.fmu"]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"saturation": -1.0}, "saturation must be a positive voltage"),
        ({"reset": "elastic"}, "reset must be 'continuous' or 'impact'"),
        ({"initial_state": [0.0] * 8}, "initial_state has the wrong shape"),
    ],
)
def test_bad_options_are_refused_before_building(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        export_fmu(oa.RobotParameters.paper(), tmp_path / "r.fmu", **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_the_checking_binary_knows_every_variable_with_its_rule(robot_fmu):
    with zipfile.ZipFile(robot_fmu) as zf:
        names = zf.namelist()
        description = zf.read("modelDescription.xml")
    assert {"binaries/linux64/OmniRobot.so", "binaries/linux64/OmniRobot_pythonfmu.so"} <= set(
        names
    )
    table = variable_table(description).splitlines()
    rows = {line.split('"')[1]: line for line in table if line.startswith("    {")}
    root = ElementTree.fromstring(description)
    assert set(rows) == {v.get("name") for v in root.iter("ScalarVariable")}
    assert "FIXED, POSITIVE" in rows["m"] and "FIXED, NONNEGATIVE" in rows["saturation"]
    assert "INTEGER, FIXED, EVEN_AT_LEAST_2" in rows["switches_per_turn"]
    assert "INPUT, FINITE" in rows["u1"] and '"V"' in rows["u1"]
    assert "REAL, OUTPUT" in rows["x"] and "BOOLEAN, LOCAL" in rows["parameters_valid"]
    assert "REAL, FIXED, FINITE" in rows["psi1"]  # an angle: any finite value


def test_without_the_guard_the_fmu_holds_pythonfmus_binary_alone(tmp_path):
    fmu = export_fmu(oa.RobotParameters.paper(), tmp_path / "r.fmu", guard=False)
    with zipfile.ZipFile(fmu) as zf:
        binaries = [n for n in zf.namelist() if n.startswith("binaries/linux64/")]
    assert binaries == ["binaries/linux64/OmniRobot.so"]


@pytest.mark.parametrize(
    ("cc", "message"),
    [
        (None, "needs a C compiler (set CC, or install gcc or clang); or pass guard=False"),
        ("/bin/false", "the C compiler '/bin/false' failed to build the FMU's binary"),
        ("/no/such/cc", "the C compiler '/no/such/cc' could not build the FMU's binary"),
    ],
)
def test_no_working_compiler_is_a_clear_error_and_nothing_is_written(
    tmp_path, monkeypatch, capsys, cc, message
):
    monkeypatch.setenv("CC", cc or "")
    if cc is None:
        monkeypatch.setattr(guard.shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match=re.escape(message)):
        export_fmu(oa.RobotParameters.paper(), tmp_path / "r.fmu")
    assert main(["fmu", "--out", str(tmp_path / "r.fmu")]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert main(["fmu", "--out", str(tmp_path / "r.fmu"), "--no-guard", "-q"]) == 0


def test_the_model_refuses_bad_use_itself_where_no_checking_binary_runs():
    """Without the guard (pythonfmu's binary alone) the slave refuses: do_step returns False
    (fmi2Discard) with the message logged, and parameters_valid says why initialisation
    failed."""
    refused = RobotSlave(instance_name="robot")
    assert refused.do_step(0.0, 0.01) is False
    refused.saturation = -1.0
    refused.exit_initialization_mode()
    assert refused.parameters_valid is False and refused.do_step(0.0, 0.01) is False
    slave = RobotSlave(instance_name="robot")
    slave.setup_experiment(2.0, None, None)
    slave.exit_initialization_mode()
    assert slave.parameters_valid is True
    assert slave.do_step(2.0, 0.01) is True and slave.do_step(3.0, 0.01) is False
    assert slave.do_step(2.01, -0.01) is False
    assert slave._stepper.time == 2.01  # the refused steps moved nothing
    messages = " | ".join(str(m) for m in [*refused.log_queue, *slave.log_queue])
    for text in (
        "doStep before the FMU was initialised",
        "parameter saturation = -1.0 must be zero or positive",
        "currentCommunicationPoint = 3.0 s must be where the last step ended (2.01 s)",
        "communicationStepSize = -0.01 must be a positive finite time [s]",
    ):
        assert text in messages, text
