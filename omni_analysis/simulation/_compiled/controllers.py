"""Python side of the compiled core: the compiled form of the loop's controller.

:func:`controller_arrays` packs a :class:`~omni_analysis.simulation.loop.FeedbackLaw` into
the arrays and function slots the kernels read (docstring of :mod:`.laws`), or says why the
interpreted core must run it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...model.references import CircleReference, LineReference
from .._plant import _Plant
from ..loop import FeedbackLaw, SampledFeedback
from .laws import (
    CASCADE,
    CIRCLE,
    CONTINUOUS,
    EXTERNAL,
    I_M,
    I_NC,
    K_START,
    LINE,
    LTI,
    N_CI,
    SAMPLED,
    USER,
)
from .user_functions import (
    is_numba_function,
    placeholder,
    sampled_feedback,
    state_feedback,
    system_function,
)

__all__ = ["controller_arrays"]


def controller_arrays(law: FeedbackLaw, plant: _Plant) -> tuple[tuple[Any, ...] | None, str | None]:
    """The compiled form of the loop, or why it must stay in the interpreted core.

    Compiled: saturation; a :func:`~omni_analysis.control.tracking.computed_torque` law; a
    python-control ``StateSpace`` or ``TransferFunction``, continuous (its states integrated
    with the plant's) or discrete (updated at its sample instants); a ``numba.njit``
    ``k(t, x)``; a discrete-time ``nlsys`` whose functions are ``numba.njit``; and any other
    discrete-time python-control system (kind ``EXTERNAL``: its Python functions run only at
    the sample instants, the plant between them in the core).

    Parameters
    ----------
    law : FeedbackLaw
        The controller in the loop.
    plant : _Plant
        The simulated robot.

    Returns
    -------
    tuple
        ``(ctl, None)`` with ``ctl = (ci, cf, limits, held, La, ws, when, aux, fns)`` for
        :mod:`.laws`, or ``(None, reason)``.
    """
    N = plant.N
    ci = np.zeros(N_CI, dtype=np.int64)
    limits = np.zeros(N) if law.limits is None else law.limits.astype(float)
    ci[2] = 0 if law.limits is None else 1
    fns = (placeholder(), placeholder())
    cf = np.zeros(K_START + 3 * N)
    if law.k is not None:
        if not is_numba_function(law.k):
            return None, "the controller is a Python callable k(t, x) (a numba.njit one runs here)"
        fns, reason = _user_feedback(law)
        if reason is not None:
            return None, reason
        ci[0], ci[4] = CONTINUOUS, USER
    elif law.io is not None:
        cf, fns, reason = _law_arrays(law, plant, ci, fns)
        if reason is not None:
            return None, reason
    ctl = (
        ci,
        cf,
        limits,
        np.zeros(N),
        np.full(N, plant.p.L_average),
        np.zeros((4, N)),
        np.zeros(1),
        np.zeros(1 + 6 + 2 * N),
        fns,
    )
    return ctl, None


def _user_feedback(law: FeedbackLaw) -> tuple[tuple[Any, Any], str | None]:
    """The adapter of a numba ``k(t, x)``, or why it cannot be made (the run then checks the
    function's output once in Python at its first instant: shape, dtype)."""
    try:
        adapter = state_feedback(law.k)  # type: ignore[arg-type]
    except Exception as exc:  # numba's typing errors: the interpreted core runs it
        return (None, None), f"the numba controller k(t, x) did not compile ({_first_line(exc)})"
    return (adapter, placeholder()), None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0][:160] if text else ''}"


_OTHER_TRACKING = (
    "the controller is a computed_torque law with encoders, not designed for these "
    "parameters, or tracking a reference without a kernel (the interpreted core runs it)"
)
_OTHER_CONTINUOUS = (
    "the controller is a continuous-time python-control system other than a StateSpace, a "
    "TransferFunction or a computed_torque law (the interpreted core runs it)"
)


def _law_arrays(
    law: FeedbackLaw, plant: _Plant, ci: np.ndarray, fns: tuple[Any, Any]
) -> tuple[np.ndarray, tuple[Any, Any], str | None]:
    """``cf`` and ``fns`` of a python-control controller (its kinds into ``ci``), or why not."""
    io = law.io
    assert io is not None
    spec = getattr(io.system, "compiled_law", None)
    if isinstance(spec, dict) and spec.get("law") in ("computed_torque", "cascade"):
        cf = _tracking_arrays(spec, io.discrete, plant, ci)
        return (np.zeros(0), fns, _OTHER_TRACKING) if cf is None else (cf, fns, None)
    if _is_state_space(io.system):
        return _lti_arrays(law, plant.N, ci), fns, None
    if not io.discrete:
        return np.zeros(0), fns, _OTHER_CONTINUOUS
    user = _user_system(law, ci)
    if user is not None:
        return user
    ci[0] = EXTERNAL
    return np.zeros(K_START + 3 * plant.N), fns, None


def _user_system(
    law: FeedbackLaw, ci: np.ndarray
) -> tuple[np.ndarray, tuple[Any, Any], None] | None:
    """A discrete ``nlsys`` whose ``outfcn`` (and ``updfcn``, with states) are numba
    functions: their adapters and ``cf = (input indices, xd)``; None for any other."""
    io = law.io
    assert io is not None
    if isinstance(io, SampledFeedback):
        return _sampled_user_feedback(io, ci)
    sys = io.system
    out_fn, upd_fn = getattr(sys, "outfcn", None), getattr(sys, "updfcn", None)
    if not is_numba_function(out_fn) or (io.nstates and not is_numba_function(upd_fn)):
        return None
    try:
        out_adapter = system_function(out_fn)  # type: ignore[arg-type]
        upd_adapter = system_function(upd_fn) if io.nstates else placeholder()  # type: ignore[arg-type]
    except Exception:  # numba's typing errors: run its Python functions at the samples
        return None
    if not np.array_equal(io.output_order, np.arange(law.n)):
        return None  # outputs named in another order: the Python side reorders them
    ci[0], ci[4] = SAMPLED, USER
    ci[I_NC], ci[I_M] = io.nstates, io.input_index.size
    cf = np.concatenate([io.input_index.astype(float), law.x0.astype(float)])
    return cf, (out_adapter, upd_adapter), None


def _sampled_user_feedback(
    io: SampledFeedback, ci: np.ndarray
) -> tuple[np.ndarray, tuple[Any, Any], None] | None:
    """A numba ``k(t, x)`` with a sample period: its adapter (None for a Python callable)."""
    if not is_numba_function(io.k):
        return None
    try:
        adapter = sampled_feedback(io.k)
    except Exception:  # numba's typing errors: call it from Python at the samples
        return None
    ci[0], ci[4] = SAMPLED, USER
    ci[I_NC], ci[I_M] = 0, io.n_plant
    return io.input_index.astype(float), (adapter, placeholder()), None


def _is_state_space(system: object) -> bool:
    import control  # a python-control controller is in the loop: it is imported already

    return isinstance(system, control.StateSpace)


def _lti_arrays(law: FeedbackLaw, N: int, ci: np.ndarray) -> np.ndarray:
    """``cf`` of an LTI controller: ``A, B, C, D`` by rows in the plant's input order, the
    plant outputs it reads and (discrete) its initial state (docstring of :mod:`.laws`)."""
    io = law.io
    assert io is not None
    sys = io.system
    A, B = np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float)
    C = np.asarray(sys.C, dtype=float)[io.output_order]
    D = np.asarray(sys.D, dtype=float)[io.output_order]
    ci[0], ci[4] = (SAMPLED if io.discrete else CONTINUOUS), LTI
    ci[I_NC], ci[I_M] = io.nstates, io.input_index.size
    parts = [A.ravel(), B.ravel(), C.ravel(), D.ravel(), io.input_index.astype(float)]
    return np.concatenate([*parts, law.x0.astype(float) if io.discrete else np.zeros(0)])


def _tracking_arrays(
    spec: dict[str, object], discrete: bool, plant: _Plant, ci: np.ndarray
) -> np.ndarray | None:
    """``cf`` of a computed-torque or cascade law (and its kinds in ``ci``), or None."""
    cf = np.zeros(K_START + 3 * plant.N)
    ref = spec["reference"]
    if spec.get("encoder_counts") is not None or spec["params"] != plant.p:
        return None
    if isinstance(ref, CircleReference):
        ci[3] = CIRCLE
        cf[6:13] = (*ref.center, ref.radius, ref.alpha, ref.beta, ref.phase, ref.theta0)
    elif type(ref) is LineReference:
        ci[3] = LINE
        cf[6:12] = (*ref.start, ref.rate[0], ref.rate[1], ref.rate[2])
    else:
        return None
    ci[0] = SAMPLED if discrete else CONTINUOUS
    ci[1] = 1 if spec["model"] == "switching" else 0
    if spec["law"] == "cascade":
        ci[4] = CASCADE
        cf[0] = spec["kp"]  # type: ignore[assignment]
        cf[K_START:] = np.asarray(spec["K"], dtype=float).reshape(-1)
    else:
        cf[0:3], cf[3:6] = spec["kp"], spec["kd"]
    return cf
