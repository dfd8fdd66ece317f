"""Event-accurate simulation of the switched robot, with sliding on attractive surfaces.

The detailed model is a hybrid system: between events each wheel stays in one contact sector
and the dynamics are one smooth mode of Table I (eqs. 2, 7, 9). :func:`simulate` integrates a
mode with an 8th-order Dormand–Prince method, watches linear event functions of the state
(the distance of each ``phi_i`` to the ends of its sector, and for sliding wheels the sliding
conditions), locates their zeros by root finding on the 7th-order continuous extension, and
restarts in the new mode exactly there.

Switching surfaces (docs/model.md §6). When wheel i reaches a switching angle ``b``, the shaft
rate with the radius of the sector it is entering, ``(d_i·v + L_new*omega)/R``, decides:

- it still points onward: a ``"switch"``; the mode flips and the velocity is kept
  (``reset="continuous"``, the paper's assumption) or mapped by the plastic impact
  ``M2(L+) V+ = M1 V- + p0 J(L+)^T J(L-) V-`` (``reset="impact"``, docs/model.md §5; wheels
  that slide meanwhile enter it with their equivalent radius on both sides, and their ``L*``
  follows the new velocity);
- it points back while the rate in the sector it leaves points into the surface: both sides
  flow into the surface, no crossing solution exists, and the wheel *slides*: ``phi_i``
  stays on ``b`` and eq. (9) uses the equivalent radius
  ``L_i* = -(cos psi_i vx + sin psi_i vy)/omega``, which makes ``phi_dot_i = 0`` and lies
  between ``D_in`` and ``D_out`` (``"slide_start"``). The wheel leaves (``"slide_end"``) when
  ``L_i*`` reaches the radius of one of the two sectors, into that sector. Several wheels may
  slide at once. Sliding starts and ends keep the velocity continuous under both resets.
- both rates point back into the sector it is in: the wheel touched the angle and leaves it
  again (a grazing touch, no event).

A crossing that begins on a surface (right after an event) is located inside the step, never
at its start, and a slide starts only with ``D_in <= L* <= D_out``.

A Zeno guard raises :class:`ZenoError` when many events pile up in a tiny time window, and a
step budget raises :class:`SimulationError`, so a simulation never hangs.

The package: :func:`simulate` (``driver``), :class:`Stepper` (``stepper``: the same run
advanced one communication step at a time, for a co-simulation master), the result
(``results``) and its events (``events``), the input signals (``inputs``) and the errors; the
integrator, its right-hand sides and its discrete state are private modules. The integrator
exists twice: interpreted (``_integrator``, ``_plant``, ``_hybrid``, ``_dop853``: the reference,
runs everything) and compiled with numba (``_compiled``: open loop with built-in inputs, the
same events and states within round-off); ``simulate(core=...)`` chooses, by default the
compiled one where it applies.
"""

from .driver import compiled_core_is_cached as compiled_core_is_cached
from .driver import simulate as simulate
from .errors import CoreCompileWarning as CoreCompileWarning
from .errors import SimulationError as SimulationError
from .errors import ZenoError as ZenoError
from .events import Event as Event
from .events import EventKind as EventKind
from .events import SlidingInterval as SlidingInterval
from .inputs import held_input as held_input
from .options import Budgets as Budgets
from .options import Tolerances as Tolerances
from .results import SimulationResult as SimulationResult
from .results import concatenate as concatenate
from .stepper import StepOutput as StepOutput
from .stepper import Stepper as Stepper

__all__ = [
    "Budgets",
    "CoreCompileWarning",
    "Event",
    "EventKind",
    "SimulationError",
    "SimulationResult",
    "SlidingInterval",
    "StepOutput",
    "Stepper",
    "Tolerances",
    "ZenoError",
    "compiled_core_is_cached",
    "concatenate",
    "held_input",
    "simulate",
]
