"""The FMU's model: an FMI 2.0 co-simulation slave (pythonfmu) around :class:`Stepper`.

A generated script subclasses :class:`RobotSlave` with the robot's values as the parameters'
start values (:func:`omni_analysis.fmu.export_fmu` writes it); the importer's Python imports
this module, so it needs ``omni_analysis`` installed. Each ``doStep`` advances the exact
switched robot over the communication step with the inputs held (events and slides located
inside the step); a bad call is refused with a logged message naming the variable.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial, Fmi2Status
from pythonfmu.variables import Boolean

from .._version import __version__
from ..model.contact import contact_radius, mode_index
from ..model.parameters import SCALAR_FIELDS, RobotParameters
from ..simulation.options import Tolerances
from ..simulation.stepper import Stepper

__all__ = ["PARAMETER_RULES", "PARAMETER_UNITS", "RobotSlave"]

#: The unit of each scalar field of :class:`RobotParameters` (docs/model.md §1).
PARAMETER_UNITS = {
    "m": "kg",
    "Iv": "kg.m2",
    "R": "m",
    "D_in": "m",
    "D_out": "m",
    "I0": "kg.m2",
    "kt": "N.m/A",
    "kb": "V.s/rad",
    "n": "1",
    "b0": "N.m.s/rad",
    "Ra": "Ohm",
}
#: What each checked parameter must be (the FMU's front binary refuses other values with
#: fmi2Error; the model refuses them at initialisation): ``"positive"``, ``"nonnegative"``
#: (0 meaning none for ``saturation`` and ``max_step``) or ``"even_at_least_2"``; every other
#: Real parameter and input must be finite.
PARAMETER_RULES = {
    **dict.fromkeys(PARAMETER_UNITS, "positive"),
    "rtol": "positive",
    "atol": "positive",
    "max_step": "nonnegative",
    "saturation": "nonnegative",
    "switches_per_turn": "even_at_least_2",
}
#: Each rule's check and its words in a message.
_RULE_CHECKS: dict[str, tuple[Any, str]] = {
    "positive": (lambda v: v > 0, "positive"),
    "nonnegative": (lambda v: v >= 0, "zero or positive"),
    "even_at_least_2": (lambda v: v >= 2 and v % 2 == 0, "an even integer >= 2"),
}
_STATE_UNITS = {"x": "m", "y": "m", "theta": "rad", "vx": "m/s", "vy": "m/s", "omega": "rad/s"}


class UnitReal(Real):
    """A Real variable with its unit (pythonfmu's has none)."""

    def __init__(self, name: str, unit: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        node = super().to_xml()
        node.find("Real").set("unit", self.unit)  # type: ignore[union-attr]
        return node


class RobotSlave(Fmi2Slave):
    """The detailed switched robot as an FMI 2.0 co-simulation slave.

    Subclassed by the generated script with :attr:`ROBOT` (``RobotParameters.to_dict()``)
    and :attr:`OPTIONS` (``reset``, ``sliding``, ``saturation``, tolerances, initial state).

    Parameters
    ----------
    **kwargs
        What pythonfmu passes (``instance_name``, ``resources``, ``visible``).
    """

    ROBOT: ClassVar[dict[str, Any]] = RobotParameters.paper().to_dict()
    OPTIONS: ClassVar[dict[str, Any]] = {}
    author = "omni_analysis"
    version = __version__
    description = (
        f"omni_analysis {__version__}: the switched dynamic model of an omnidirectional robot "
        "whose wheels switch contact radius (docs/model.md of omni_analysis); needs a Python "
        "with omni_analysis installed"
    )

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = RobotParameters.from_dict(self.ROBOT)
        opts = self.OPTIONS
        N = self.N = robot.n_wheels
        self._stepper: Stepper | None = None
        self._initialised = False
        self._bad_input: str | None = None
        self._start_time = 0.0
        self.parameters_valid = True
        self._register_parameters(robot, opts)
        for i in range(N):
            setattr(self, f"u{i + 1}", 0.0)
            self.register_variable(
                UnitReal(f"u{i + 1}", "V", causality=Fmi2Causality.input, setter=self._input(i))
            )
        x0 = np.asarray(opts.get("initial_state") or [0.0] * (6 + N), dtype=float)
        self._show_start(robot, x0)  # the outputs' start values
        for name in self._state_names():
            unit = _STATE_UNITS.get(name, "rad")
            self.register_variable(UnitReal(name, unit, **_output()))
        for i in range(N):
            self.register_variable(UnitReal(f"L{i + 1}", "m", **_output()))
        self.register_variable(Integer("mode", **_output(discrete=True)))
        for i in range(N):
            self.register_variable(Boolean(f"sliding{i + 1}", **_output(discrete=True)))
            self.register_variable(Integer(f"switches{i + 1}", **_output(discrete=True)))
        self.register_variable(Integer("slides", **_output(discrete=True)))
        self.register_variable(
            Boolean(
                "parameters_valid",
                causality=Fmi2Causality.local,
                variability=Fmi2Variability.discrete,
                description="false when the parameters set were refused at initialisation",
            )
        )

    # ------------------------------------------------------------------ variables
    def _register_parameters(self, robot: RobotParameters, opts: dict[str, Any]) -> None:
        for name in SCALAR_FIELDS:
            setattr(self, name, float(getattr(robot, name)))
            self.register_variable(
                UnitReal(name, PARAMETER_UNITS[name], **_parameter(self._parameter(name)))
            )
        for i, angle in enumerate(robot.psi):
            setattr(self, f"psi{i + 1}", float(angle))
            self.register_variable(
                UnitReal(f"psi{i + 1}", "rad", **_parameter(self._parameter(f"psi{i + 1}")))
            )
        self.switches_per_turn = int(robot.switches_per_turn)
        self.register_variable(
            Integer("switches_per_turn", **_parameter(self._parameter("switches_per_turn")))
        )
        names = [
            *(f"{s}_0" for s in _STATE_UNITS),
            *(f"phi{i + 1}_0" for i in range(robot.n_wheels)),
        ]
        x0 = opts.get("initial_state") or [0.0] * (6 + robot.n_wheels)
        units = [*_STATE_UNITS.values(), *["rad"] * robot.n_wheels]
        for name, value, unit in zip(names, x0, units, strict=True):
            setattr(self, name, float(value))
            self.register_variable(UnitReal(name, unit, **_parameter(self._parameter(name))))
        self.saturation = float(opts.get("saturation") or 0.0)
        self.register_variable(
            UnitReal("saturation", "V", **_parameter(self._parameter("saturation")))
        )
        self.reset_impact = bool(opts.get("reset") == "impact")
        self.register_variable(
            Boolean("reset_impact", **_parameter(self._parameter("reset_impact")))
        )
        self.sliding_filippov = bool(opts.get("sliding") == "filippov")
        self.register_variable(
            Boolean("sliding_filippov", **_parameter(self._parameter("sliding_filippov")))
        )
        tol = Tolerances(**opts.get("tolerances", {}))
        for name in ("rtol", "atol", "max_step"):
            value = float(getattr(tol, name))
            setattr(self, name, 0.0 if name == "max_step" and math.isinf(value) else value)
            unit = "s" if name == "max_step" else "1"  # max_step 0: no limit
            self.register_variable(UnitReal(name, unit, **_parameter(self._parameter(name))))

    def _parameter(self, name: str) -> Any:
        def set_value(value: Any) -> None:
            if self._initialised:
                self.log(
                    f"parameter {name} cannot change after initialisation (it is fixed); "
                    "the value is kept",
                    Fmi2Status.error,
                )
                return
            setattr(self, name, value)

        return set_value

    def _input(self, i: int) -> Any:
        def set_value(value: float) -> None:
            if not math.isfinite(value):
                self.log(
                    f"input u{i + 1} = {value!r} is not a finite voltage [V]", Fmi2Status.error
                )
                self._bad_input = f"u{i + 1}"
                return
            setattr(self, f"u{i + 1}", float(value))

        return set_value

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:  # noqa: B006 - pythonfmu's signature
        """The model description, with the variables' units declared.

        Parameters
        ----------
        model_options : dict
            pythonfmu's model options.

        Returns
        -------
        xml.etree.ElementTree.Element
            The ``fmiModelDescription`` element.
        """
        root = super().to_xml(model_options)
        units = Element("UnitDefinitions")
        for unit in sorted({v.unit for v in self.vars.values() if isinstance(v, UnitReal)}):
            SubElement(units, "Unit", attrib={"name": unit})
        children = list(root)
        at = next(k for k, c in enumerate(children) if c.tag == "CoSimulation") + 1
        root.insert(at, units)
        return root

    # ------------------------------------------------------------------ FMI calls
    def setup_experiment(
        self, start_time: float, stop_time: float | None, tolerance: float | None
    ) -> None:
        """Keep the start time: the robot's clock starts there.

        Parameters
        ----------
        start_time : float
            The experiment's start [s].
        stop_time, tolerance : float or None
            Not used (the tolerances are the ``rtol``/``atol`` parameters).

        Returns
        -------
        None
        """
        self._start_time = float(start_time)

    def exit_initialization_mode(self) -> None:
        """Build the stepper from the parameters as set (an invalid robot is logged, and
        every step then refused).

        Returns
        -------
        None
        """
        self._initialised = True
        self._bad_input = None
        try:
            self._check_rules()
            self._stepper = self._new_stepper()
        except Exception as exc:  # logged; every step is then refused
            self._stepper = None
            self._setup_error = str(exc)
            self.parameters_valid = False
            self.log(f"the robot's parameters are not valid: {exc}", Fmi2Status.error)
            return
        self.parameters_valid = True
        self._show_start(self._stepper.robot, self._stepper.state)

    def _check_rules(self) -> None:
        """Each parameter as :data:`PARAMETER_RULES` asks (RobotParameters checks the rest)."""
        for name, rule in PARAMETER_RULES.items():
            value = getattr(self, name)
            check, words = _RULE_CHECKS[rule]
            if not check(value):
                raise ValueError(f"parameter {name} = {value!r} must be {words}")

    def _new_stepper(self) -> Stepper:
        fields = {name: getattr(self, name) for name in SCALAR_FIELDS}
        psi = tuple(getattr(self, f"psi{i + 1}") for i in range(self.N))
        robot = RobotParameters(**fields, psi=psi, switches_per_turn=int(self.switches_per_turn))
        x0 = [getattr(self, f"{s}_0") for s in _STATE_UNITS] + [
            getattr(self, f"phi{i + 1}_0") for i in range(self.N)
        ]
        return Stepper(
            robot,
            initial_state=x0,
            t0=self._start_time,
            reset="impact" if self.reset_impact else "continuous",
            sliding="filippov" if self.sliding_filippov else "equivalent",
            saturation=self.saturation if self.saturation > 0 else None,
            tolerances=Tolerances(
                rtol=self.rtol, atol=self.atol, max_step=self.max_step or math.inf
            ),
        )

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the robot over one communication step with the inputs held.

        Parameters
        ----------
        current_time : float
            The step's start [s].
        step_size : float
            Its length [s], positive.

        Returns
        -------
        bool
            False (the step refused, a message logged) for a bad call or a failed step.
        """
        if not self._initialised:
            self.log("doStep before the FMU was initialised", Fmi2Status.error)
            return False
        if self._stepper is None:
            self.log(
                f"doStep refused: {getattr(self, '_setup_error', 'no robot')}", Fmi2Status.error
            )
            return False
        if not (math.isfinite(step_size) and step_size > 0):
            self.log(
                f"communicationStepSize = {step_size!r} must be a positive finite time [s]",
                Fmi2Status.error,
            )
            return False
        end = self._stepper.time
        if not (math.isfinite(current_time) and abs(current_time - end) <= 1e-9 * max(1, abs(end))):
            self.log(
                f"currentCommunicationPoint = {current_time!r} s must be where the last step "
                f"ended ({end!r} s): the FMU cannot go back or skip time",
                Fmi2Status.error,
            )
            return False
        if self._bad_input is not None:
            self.log(f"doStep refused: input {self._bad_input} is not finite", Fmi2Status.error)
            self._bad_input = None
            return False
        u = [getattr(self, f"u{i + 1}") for i in range(self.N)]
        try:
            out = self._stepper.advance(current_time + step_size, u)
        except Exception as exc:
            self.log(f"the step from t = {current_time!r} s failed: {exc}", Fmi2Status.error)
            return False
        self._publish(out)
        return True

    def _state_names(self) -> list[str]:
        return [*_STATE_UNITS, *(f"phi{i + 1}" for i in range(self.N))]

    def _show(
        self,
        state: Any,
        radii: Any,
        mode: int,
        sliding: Any,
        switches: Any,
        slides: int,
    ) -> None:
        """Set every output."""
        for name, value in zip(self._state_names(), np.asarray(state).tolist(), strict=True):
            setattr(self, name, value)
        for i in range(self.N):
            setattr(self, f"L{i + 1}", float(radii[i]))
            setattr(self, f"sliding{i + 1}", bool(sliding[i]))
            setattr(self, f"switches{i + 1}", int(switches[i]))
        self.mode, self.slides = int(mode), int(slides)

    def _show_start(self, robot: RobotParameters, state: np.ndarray) -> None:
        """The outputs at the start: the state, its sectors' radii and mode, no events."""
        radii = contact_radius(robot, state[6:])
        mode = int(mode_index(radii == robot.D_out))
        self._show(state, radii, mode, [False] * self.N, [0] * self.N, 0)

    def _publish(self, out: Any) -> None:
        stepper = self._stepper
        assert stepper is not None
        self._show(
            out.state, out.radii, out.mode, out.sliding, stepper.switch_counts, stepper.slides
        )


def _output(discrete: bool = False) -> dict[str, Any]:
    out = {"causality": Fmi2Causality.output, "initial": Fmi2Initial.exact}
    return out | ({"variability": Fmi2Variability.discrete} if discrete else {})


def _parameter(setter: Any) -> dict[str, Any]:
    return {
        "causality": Fmi2Causality.parameter,
        "variability": Fmi2Variability.fixed,
        "setter": setter,
    }
