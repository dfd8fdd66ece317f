"""What an FMI importer (FMPy) does with the robot's FMU; run as a script in its own process.

``python tests/fmu_importer.py ROBOT.fmu`` prints one JSON line (prefixed ``RESULT``) with
what each scenario found, after FMPy's own log lines; the process must exit normally (the
importer survives every bad call). Every FMU instance is kept until the end: unloading the
library and loading it again in one process is not what an importer does.
"""

import json
import os
import sys

import fmpy
import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

import omni_analysis as oa
from omni_analysis.simulation.results import sample

P, REF = oa.RobotParameters.paper(), oa.paper_case(1)
X0 = REF.initial_state((0.0, 0.0, 0.0))
STATES = ["x", "y", "theta", "vx", "vy", "omega", "phi1", "phi2", "phi3"]
USED = []


def instance(name):
    """The one instance, reset (after its first use) to the state it had when instantiated."""
    if USED:
        FMU.reset()
    USED.append(name)
    return FMU


def open_loop(dt, t_final):
    """Case 1's voltages as FMPy's input table, against simulate with them held."""
    times = np.round(np.arange(0.0, t_final + dt / 2, dt), 12)
    u = oa.inverse_dynamics_input(P, REF)
    volts = np.array([u(t) for t in times]).T
    table = np.array(
        list(zip(times, *volts, strict=True)),
        dtype=[("time", float), ("u1", float), ("u2", float), ("u3", float)],
    )
    out = fmpy.simulate_fmu(
        unzipped,
        model_description=md,
        fmu_instance=instance(f"open{dt}"),
        start_values={f"{s}_0": X0[k] for k, s in enumerate(STATES)},
        stop_time=t_final,
        step_size=dt,
        output_interval=dt,
        input=table,
        output=[*STATES, "switches1", "switches2", "switches3", "slides"],
    )
    tf = out["time"]  # FMPy's communication points; its inputs there, held by the FMU
    held = np.array([np.interp(tf, times, v) for v in volts])
    res = oa.simulate(
        P, oa.held_input(tf[:-1], held[:, :-1]), float(tf[-1]), initial_state=X0, timepts=tf
    )
    got = np.array([out[s] for s in STATES])
    return {
        "max_state_difference": float(np.abs(got - sample(res, tf)).max()),
        "switches": [int(out[f"switches{i}"][-1]) for i in (1, 2, 3)],
        "expected_switches": list(res.switch_counts),
        "slides": int(out["slides"][-1]),
        "expected_slides": len(res.sliding),
        "steps": int(tf.size - 1),
    }


def closed_loop(dt=0.01, t_final=3.0, gain=20.0):
    """FMPy's master feeding back a proportional voltage through the FMU's inputs."""
    feed = oa.inverse_dynamics_input(P, REF)

    def law(t, x):
        return feed(t) + gain * (REF.body_velocity(t)[2] - x[5])

    fmu = instance("closed")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([refs[f"{s}_0"] for s in STATES], list(X0))
    fmu.setReal([refs["saturation"]], [4.0])
    fmu.exitInitializationMode()
    state_refs = [refs[s] for s in STATES]
    inputs = [refs[f"u{i}"] for i in (1, 2, 3)]
    res = oa.simulate(
        P, None, t_final, initial_state=X0, controller=law, controller_dt=dt, saturation=4.0
    )
    times = np.append(res.controller_samples.time, t_final)
    got = []
    x = np.array(fmu.getReal(state_refs))
    for k in range(times.size - 1):
        fmu.setReal(inputs, list(law(times[k], x)))
        fmu.doStep(
            currentCommunicationPoint=times[k], communicationStepSize=times[k + 1] - times[k]
        )
        x = np.array(fmu.getReal(state_refs))
        got.append(x)
    switches = fmu.getInteger([refs[f"switches{i}"] for i in (1, 2, 3)])
    return {
        "max_state_difference": float(np.abs(np.array(got).T - sample(res, times[1:])).max()),
        "switches": list(switches),
        "expected_switches": list(res.switch_counts),
    }


def status_of(call):
    try:
        call()
    except FMICallException as exc:
        return int(exc.status)
    return 0


def fresh(fmu, start=0.0, initialise=True, **values):
    """The instance reset (FMI's way out of its error state), set up and initialised."""
    fmu.reset()
    fmu.setupExperiment(startTime=start)
    fmu.enterInitializationMode()
    for name, value in values.items():
        fmu.setReal([refs[name]], [value])
    if initialise:
        fmu.exitInitializationMode()
    return fmu


def bad_use():
    """Each bad call on an instance otherwise in good order; its FMI status, and what follows."""
    fmu = instance("bad")
    found = {}
    fmu.setupExperiment(startTime=0.0)
    found["step_before_initialisation"] = status_of(lambda: fmu.doStep(0.0, 0.01))
    found["call_in_error_state"] = status_of(fmu.enterInitializationMode)
    found["negative_step"] = status_of(lambda: fresh(fmu).doStep(0.0, -0.01))
    found["nan_step"] = status_of(lambda: fresh(fmu).doStep(0.0, float("nan")))
    found["zero_step"] = status_of(lambda: fresh(fmu).doStep(0.0, 0.0))
    fresh(fmu, start=2.0).doStep(2.0, 0.01)
    found["step_not_where_the_last_ended"] = status_of(lambda: fmu.doStep(2.5, 0.01))
    found["parameter_after_initialisation"] = status_of(
        lambda: fresh(fmu).setReal([refs["m"]], [40.0])
    )
    found["mass_kept"] = fmu.getReal([refs["m"]])[0]  # readable in the error state
    found["parameter_out_of_range"] = status_of(
        lambda: fresh(fmu, initialise=False).setReal([refs["Ra"]], [-1.0])
    )
    found["invalid_robot"] = status_of(
        lambda: fresh(fmu, initialise=False, D_in=1.0).exitInitializationMode()
    )
    found["nan_input"] = status_of(lambda: fresh(fmu).setReal([refs["u2"]], [float("nan")]))
    found["partly_bad_set"] = status_of(
        lambda: fresh(fmu).setReal([refs["u1"], refs["u2"]], [2.0, float("nan")])
    )
    found["u1_after_partly_bad_set"] = fmu.getReal([refs["u1"]])[0]  # the good value not set
    found["output_set"] = status_of(lambda: fresh(fmu).setReal([refs["x"]], [1.0]))
    found["unknown_reference"] = status_of(lambda: fresh(fmu).setReal([9999], [1.0]))
    fresh(fmu, start=1.0).setReal([refs["u2"]], [1.0])
    found["good_step_after_reset"] = status_of(lambda: fmu.doStep(1.0, 0.01))
    found["omega_after_good_step"] = fmu.getReal([refs["omega"]])[0]
    found["time_reached"] = status_of(lambda: fmu.doStep(1.01, 0.01))
    return found


if __name__ == "__main__":
    path = sys.argv[1]
    md = read_model_description(path)
    unzipped = fmpy.extract(path)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    # the FMU runs in this process's own Python: load the simulator core here first, so that
    # its imports happen in the importer's thread state and not inside an FMI call
    oa.Stepper(P).advance(0.01, [0.0, 0.0, 0.0])
    FMU = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="robot",
    )
    FMU.instantiate(loggingOn=True)
    result = {
        "validation": validate_fmu(path),
        "open_loop_10ms": open_loop(0.01, 30.0),
        "open_loop_1ms": open_loop(0.001, 3.0),
        "closed_loop": closed_loop(),
        "bad_use": bad_use(),
    }
    FMU.terminate()
    FMU.freeInstance()
    print("RESULT " + json.dumps(result), flush=True)
    # A pythonfmu FMU freed inside a Python importer leaves objects of its embedded calls
    # that this interpreter's own shutdown then collects in the wrong thread state (a crash
    # at exit, after everything above ran and was reported). Leave without that shutdown.
    os._exit(0)
