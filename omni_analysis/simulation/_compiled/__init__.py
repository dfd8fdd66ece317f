"""The compiled simulator core (numba): the event loop of ``_integrator.py`` in machine code.

What it offers: :func:`plan` (whether a simulation can run here, and why not) and
:func:`.bridge.simulate_compiled` (run it and return the same :class:`SimulationResult` as
the interpreted core; imported on use, as it loads numba). It covers the detailed model (both
resets, both sliding models), the average model and fixed modes, with the built-in inputs
(the inverse dynamics of circle and line references, constant and sampled voltages),
saturation, the built-in tracking controllers
(:func:`omni_analysis.control.tracking.computed_torque`, continuous or sampled) and the
user's controllers: python-control LTI systems, numba functions, and any discrete-time
controller (its Python function called at the sample instants, where the loop pauses). A
user's callable input, a Python ``k(t, x)`` evaluated continuously, a continuous nonlinear
python-control system and encoder quantisation stay in the interpreted core, which is also
the reference the compiled one is tested against (same events, states within round-off;
docs/model.md §11).

The modules: ``kernels`` (model matrices, vector fields, inputs), ``discrete`` (sectors,
sliding wheels, event rows), ``stepper`` (DOP853 step, continuous extension, Brent's method),
``events`` (event location and handling), ``loop`` (the integration loop, resumable), ``laws``
(the controllers in the loop), and on the Python side ``bridge`` (packing a simulation into
arrays and the result back), ``controllers`` (packing the loop's controller) and
``user_functions`` (the user's numba functions as first-class functions of the core).
Functions are compiled on first use and cached on disk (``cache=True``), so a machine compiles
them once.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

    from .._integrator import _Settings
    from .._plant import _Plant
    from ..inputs import InputSignal
    from ..loop import FeedbackLaw

__all__ = ["announce_compile", "fresh_cache", "is_cached", "plan", "refresh", "remove_cache"]


def _numba_missing() -> str | None:
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a declared dependency
        return "numba is not installed"
    return None


def plan(
    law: FeedbackLaw,
    signal: InputSignal,
    settings: _Settings,
    timepts: np.ndarray | None,
    plant: _Plant,
) -> tuple[str | None, tuple[Any, ...] | None]:
    """Whether the compiled core can run this simulation, and its controller arrays.

    Parameters
    ----------
    law : FeedbackLaw
        The loop: open (perhaps saturated) or a controller
        (:func:`.controllers.controller_arrays` says which ones run compiled).
    signal : InputSignal
        The input (a built-in closed form is needed).
    settings : _Settings
        Budgets (they size the output buffer).
    timepts : ndarray or None
        Requested output times.
    plant : _Plant
        The robot.

    Returns
    -------
    tuple
        ``(reason, ctl)``: why not (a sentence for an error message) and None, or None and
        the controller arrays.
    """
    missing = _numba_missing()
    if missing is not None:
        return missing, None
    if signal.builtin is None:
        return (
            "the input is a user's callable (the compiled core evaluates references' inverse "
            "dynamics, constant and sampled voltages)",
            None,
        )
    fresh_cache()
    announce_compile()
    from .bridge import fits
    from .controllers import controller_arrays

    ctl, reason = controller_arrays(law, plant)
    if ctl is None:
        return reason, None
    if not fits(settings, timepts, plant.N, law.n_extra):
        return "the budgets max_steps/max_events would need an output buffer above 1 GiB", None
    return None, ctl


_SOURCES = ("kernels", "discrete", "stepper", "events", "loop", "laws")
_STAMP = "omni_analysis_core.sha256"
_FRESH: list[bool] = []


_ANNOUNCED: list[bool] = []


def announce_compile() -> None:
    """Warn (once per process, :class:`~omni_analysis.simulation.CoreCompileWarning`) when
    the first compiled run is about to compile the core: a minute without a word looks hung.

    Returns
    -------
    None
    """
    if _ANNOUNCED:
        return
    _ANNOUNCED.append(True)
    if not is_cached():
        import warnings

        from ..errors import CoreCompileWarning

        warnings.warn(
            "compiling the simulator core for this machine (once, about a minute; later runs "
            "and processes load it from numba's cache)",
            CoreCompileWarning,
            stacklevel=4,
        )


def core_sources() -> list[Path]:
    """The files whose content keys the core's cache: every kernel file and ``_dop853.py``
    (the step-size controller's constants the kernels read).

    Returns
    -------
    list of Path
        The source files, in a fixed order.
    """
    here = Path(__file__).parent
    return [here / f"{name}.py" for name in _SOURCES] + [here.parent / "_dop853.py"]


def fresh_cache() -> None:
    """Drop the core's cached machine code when any of its source files changed.

    numba invalidates a cached function only when *its own* file changes, but the kernels
    call each other across files: after an edit of ``laws.py`` the cached ``loop.run``
    would still call the old law. The core's cache is therefore keyed on all its sources: a
    hash of them is kept next to the cache, and when it differs the core's cache files are
    removed (numba rebuilds them on first use). Runs once per process; never raises.
    """
    if _FRESH:
        return
    _FRESH.append(True)
    try:
        import hashlib

        from .loop import run

        folder = Path(run._cache._cache_path)  # type: ignore[attr-defined]
        digest = hashlib.sha256(b"".join(f.read_bytes() for f in core_sources())).hexdigest()
        refresh(folder, digest)
    except Exception:  # numba's internals moved, or the cache is read-only: leave it be
        return


def refresh(folder: Path, digest: str) -> bool:
    """Remove the core's cache files in ``folder`` unless its stamp is ``digest``.

    Parameters
    ----------
    folder : Path
        numba's cache folder of the core.
    digest : str
        Hash of the core's sources.

    Returns
    -------
    bool
        True when the cache was stale and was removed (and the new stamp written).
    """
    stamp = folder / _STAMP
    if stamp.exists() and stamp.read_text().strip() == digest:
        return False
    _remove_files(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stamp.write_text(digest + "\n")
    return True


def _remove_files(folder: Path) -> None:
    if folder.is_dir():
        for f in folder.iterdir():
            if f.suffix in (".nbi", ".nbc") and f.name.split(".")[0] in _SOURCES:
                f.unlink(missing_ok=True)


def remove_cache() -> None:
    """Remove every cache file of the core (an unreadable one made every run fail).

    Returns
    -------
    None
    """
    from .loop import run

    _remove_files(Path(run._cache._cache_path))  # type: ignore[attr-defined]


def is_cached() -> bool:
    """Whether this machine already holds the compiled core (best effort, from numba's index).

    Returns
    -------
    bool
        False when the first compiled run will compile the core (tens of seconds); True when
        it is cached, numba is missing, or it cannot be told.
    """
    if _numba_missing() is not None:
        return True
    fresh_cache()
    try:
        import os

        from .loop import run

        index = run._cache._cache_file._index_path  # type: ignore[attr-defined]
        return bool(os.path.exists(index))
    except Exception:  # numba's internals moved: say nothing rather than something wrong
        return True
