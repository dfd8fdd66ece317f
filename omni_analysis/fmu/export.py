"""``export_fmu``: the robot as an FMI 2.0 co-simulation FMU (built with pythonfmu)."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._files import write_atomic
from ..model.parameters import RobotParameters
from ..simulation.options import Tolerances

__all__ = ["MODEL_IDENTIFIER", "export_fmu"]

#: The FMU's model identifier (its binary's and the generated class's name).
MODEL_IDENTIFIER = "OmniRobot"

_SCRIPT = '''"""omni_analysis FMU of a switch-wheeled robot (by omni_analysis.fmu.export_fmu)."""

import json

from omni_analysis.fmu.slave import RobotSlave


class {name}(RobotSlave):
    ROBOT = json.loads({robot!r})
    OPTIONS = json.loads({options!r})
'''


def export_fmu(
    robot: RobotParameters,
    path: str | os.PathLike[str],
    *,
    initial_state: Sequence[float] | np.ndarray | None = None,
    reset: str = "continuous",
    sliding: str = "equivalent",
    saturation: float | None = None,
    tolerances: Tolerances = Tolerances(),  # noqa: B008 - a frozen value, safe to share
    guard: bool = True,
) -> Path:
    """Write an FMI 2.0 co-simulation FMU of the detailed switched robot.

    The FMU's ``doStep`` advances :class:`omni_analysis.Stepper` over each communication step
    with its inputs ``u1..uN`` [V] held, every switch and slide located inside the step.
    Outputs: ``x, y, theta, vx, vy, omega, phi1..phiN``, ``L1..LN``, ``mode``,
    ``sliding1..slidingN``, ``switches1..switchesN`` and ``slides`` (counts so far).
    Parameters (fixed, settable before initialisation): every :class:`RobotParameters` field
    (``psi1..psiN``), the initial state ``x_0 .. phiN_0``, ``saturation`` [V] (0: none),
    ``reset_impact``, ``sliding_filippov``, ``rtol``, ``atol``, ``max_step``. The importer
    needs a Python with ``omni_analysis`` installed (as every pythonfmu FMU needs one with
    its model's packages).

    With ``guard`` (the default) the FMU's binary for this platform is a small C layer,
    compiled here, that refuses bad use with ``fmi2Error`` and a logged message naming the
    variable before the call reaches Python: a call out of the FMI state machine's order, a
    step size or communication point that is not a positive finite time where the last step
    ended, a value not finite or out of its range, a fixed parameter set after
    initialisation, a robot the model refuses at ``fmi2ExitInitializationMode``.

    Parameters
    ----------
    robot : RobotParameters
        The robot (the parameters' start values).
    path : path-like
        The FMU file (``.fmu``); its folder must exist. Written whole or not at all.
    initial_state : array_like, shape (6 + N,), optional
        ``x, y, theta, vx, vy, omega, phi1..phiN`` at the start; default rest at the origin.
    reset, sliding : str
        As for :func:`omni_analysis.simulate`.
    saturation : float, optional
        Voltage limit per motor [V].
    tolerances : Tolerances
        The integrator's tolerances.
    guard : bool
        Build the checking binary (needs a C compiler: ``$CC``, ``cc``, ``gcc`` or
        ``clang``; 64-bit Linux or macOS). False ships pythonfmu's binary alone, which
        answers bad use with ``fmi2Discard`` (a refused step) or ``fmi2Fatal``.

    Returns
    -------
    Path
        The FMU written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from omni_analysis.fmu import export_fmu  # doctest: +SKIP
    >>> with tempfile.TemporaryDirectory() as tmp:  # doctest: +SKIP
    ...     fmu = export_fmu(RobotParameters.paper(), pathlib.Path(tmp) / "robot.fmu")
    """
    try:
        from pythonfmu import FmuBuilder
    except ImportError as exc:  # pragma: no cover - an optional dependency
        raise ImportError("export_fmu needs pythonfmu: pip install 'omni_analysis[fmu]'") from exc
    from .guard import install_guard

    if not isinstance(guard, bool):
        raise ValueError(f"guard must be True or False; got {guard!r}")
    options = _options(robot, initial_state, reset, sliding, saturation, tolerances)
    target = Path(path)
    if target.suffix.lower() != ".fmu":
        raise ValueError(f"path must end in .fmu; got {str(path)!r}")
    if not target.parent.is_dir():
        raise ValueError(f"path: the folder {str(target.parent)!r} does not exist")
    with tempfile.TemporaryDirectory(prefix="omni-fmu-") as tmp:
        script = Path(tmp) / f"{MODEL_IDENTIFIER}.py"
        script.write_text(
            _SCRIPT.format(
                name=MODEL_IDENTIFIER,
                robot=json.dumps(robot.to_dict()),
                options=json.dumps(options),
            ),
            encoding="utf-8",
        )
        built = Path(FmuBuilder.build_FMU(script, dest=Path(tmp) / "out"))
        data = built.read_bytes()
        if guard:
            work = Path(tmp) / "guard"
            work.mkdir()
            data = install_guard(data, work, MODEL_IDENTIFIER)
    write_atomic(target, lambda tmp_path: tmp_path.write_bytes(data))
    return target


def _options(
    robot: RobotParameters,
    initial_state: Any,
    reset: str,
    sliding: str,
    saturation: float | None,
    tolerances: Tolerances,
) -> dict[str, Any]:
    """The FMU's options as JSON values, each checked."""
    from ..simulation.stepper import Stepper

    if not isinstance(robot, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")
    if saturation is not None and not (isinstance(saturation, (int, float)) and saturation > 0):
        raise ValueError(f"saturation must be a positive voltage [V] or None; got {saturation!r}")
    x0 = None if initial_state is None else np.asarray(initial_state, dtype=float).tolist()
    Stepper(  # every option checked as the FMU will use it
        robot,
        initial_state=x0,
        reset=reset,
        sliding=sliding,
        saturation=saturation,
        tolerances=tolerances,
    )
    return {
        "initial_state": x0,
        "reset": reset,
        "sliding": sliding,
        "saturation": saturation,
        "tolerances": {
            "rtol": tolerances.rtol,
            "atol": tolerances.atol,
            "max_step": tolerances.max_step,
        },
    }
