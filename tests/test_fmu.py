"""The robot as an FMI 2.0 co-simulation FMU, run by a real importer (FMPy)."""

import json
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

from omni_analysis.fmu import export_fmu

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


def test_bad_use_is_refused_with_a_message_naming_the_variable(importer):
    """Refused (FMI status discard, 2: pythonfmu has no other way to refuse a step short of
    fatal) with a logged message; a parameter set after initialisation is kept at its value
    with an error logged; the instance goes on once given good values."""
    found, log = importer
    bad = found["bad_use"]
    for call in ("step_before_initialisation", "negative_step", "nan_step", "step_after_nan_input"):
        assert bad[call] == 2, call
    assert bad["mass_kept"] == 33.0 and bad["good_step_after"] == 0
    for message in (
        "doStep before the FMU was initialised",
        "communicationStepSize = -0.01 must be a positive finite time [s]",
        "communicationStepSize = nan must be a positive finite time",
        "parameter m cannot change after initialisation",
        "input u2 = nan is not a finite voltage [V]",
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
