"""Contact law of switch wheels: sectors, switching angles and the contact modes of Table I.

The paper's law (Section II-A, docs/model.md §3): ``L_i = D_out`` for ``phi_i`` in
``(-pi/8 + k*pi/2, pi/8 + k*pi/2]`` and ``L_i = D_in`` for ``phi_i`` in
``(pi/8 + k*pi/2, 3*pi/8 + k*pi/2]``. With ``w = 2*pi/switches_per_turn`` (``pi/4`` for the
paper's MY wheel-II) the outer sectors are ``(-w/2 + 2kw, w/2 + 2kw]`` and the inner ones
``(w/2 + 2kw, 3w/2 + 2kw]``; the switching angles are ``w/2 + k*w``.

Sectors are numbered by the integer ``s = ceil(phi/w - 1/2)``: sector ``s`` is
``(w*(s - 1/2), w*(s + 1/2)]``, an outer contact when ``s`` is even.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .parameters import RobotParameters

__all__ = [
    "MAX_SHAFT_ANGLE",
    "ContactMode",
    "contact_mode",
    "contact_modes",
    "contact_radius",
    "mode_index",
    "sector_index",
    "switching_angle",
]


#: Largest shaft angle magnitude [rad] the contact law accepts. A double near 1e9 rad is
#: resolved to 1.2e-7 rad, still far below a sector width; near 1e15 rad the resolution is
#: 0.125 rad and the sector is meaningless. Reduce larger angles modulo a full turn first.
MAX_SHAFT_ANGLE = 1e9


def check_shaft_angles(phi: float | np.ndarray | list[float], name: str = "phi") -> np.ndarray:
    """Shaft angles as a float array: finite and within ``MAX_SHAFT_ANGLE``, else ValueError.

    Parameters
    ----------
    phi : float or array_like
        Wheel shaft angle(s) [rad].
    name : str
        What to call them in the error message.

    Returns
    -------
    ndarray
        ``phi`` as floats, same shape.
    """
    arr = np.asarray(phi, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"wheel angles {name} must be finite [rad]; got {arr.tolist()}")
    if arr.size and float(np.max(np.abs(arr))) > MAX_SHAFT_ANGLE:
        raise ValueError(
            f"wheel angles {name} must satisfy abs({name}) <= {MAX_SHAFT_ANGLE:g} rad (a double "
            "loses the sector resolution beyond); reduce them modulo 2*pi first; got a maximum "
            f"of {float(np.max(np.abs(arr))):.3g} rad"
        )
    return arr


@dataclass(frozen=True)
class ContactMode:
    """One contact mode: which wheels touch on their outer crown.

    Attributes
    ----------
    index : int
        1-based mode number in Table I order: ``1 + sum_i b_i * 2**(N - i)`` with ``b_i = 1``
        when wheel i is on ``D_out`` (docs/model.md §3).
    outer : tuple of bool
        ``outer[i]`` is true when wheel ``i+1`` is on its outer contact.
    radii : tuple of float
        Contact radii ``L_i`` [m].
    """

    index: int
    outer: tuple[bool, ...]
    radii: tuple[float, ...]

    @property
    def label(self) -> str:
        """Short label, e.g. ``'mode 3 (in, out, in)'``."""
        parts = ", ".join("out" if b else "in" for b in self.outer)
        return f"mode {self.index} ({parts})"


def _radii(outer: tuple[bool, ...], robot: RobotParameters) -> tuple[float, ...]:
    return tuple(robot.D_out if b else robot.D_in for b in outer)


def mode_index(outer: tuple[bool, ...] | list[bool] | np.ndarray) -> int:
    """Table I mode number of a contact pattern (``True`` = outer contact).

    Parameters
    ----------
    outer : sequence of bool
        ``outer[i]`` is true when wheel ``i+1`` touches on ``D_out``.

    Returns
    -------
    int
        The 1-based Table I mode number.

    Examples
    --------
    >>> mode_index((False, True, False))
    3
    """
    bits = [bool(b) for b in np.asarray(outer).reshape(-1)]
    return 1 + sum(b << (len(bits) - 1 - i) for i, b in enumerate(bits))


def contact_modes(robot: RobotParameters) -> tuple[ContactMode, ...]:
    """All ``2**N`` contact modes in Table I order (mode 1 = every wheel on ``D_in``).

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters; ``robot.n_wheels`` sets N.

    Returns
    -------
    tuple of ContactMode
        The ``2**N`` modes, mode 1 first.

    Examples
    --------
    >>> modes = contact_modes(RobotParameters.paper())
    >>> len(modes), modes[1].radii
    (8, (0.2, 0.2, 0.3))
    """
    if not isinstance(robot, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")
    return _modes_cached(robot)


@lru_cache(maxsize=64)
def _modes_cached(robot: RobotParameters) -> tuple[ContactMode, ...]:
    modes = []
    for k, outer in enumerate(itertools.product((False, True), repeat=robot.n_wheels)):
        modes.append(ContactMode(index=k + 1, outer=outer, radii=_radii(outer, robot)))
    return tuple(modes)


def contact_mode(robot: RobotParameters, mode: int | str | ContactMode) -> ContactMode:
    """Look a mode up by Table I number, by ``"mode:K"``, or pass a :class:`ContactMode` through.

    Parameters
    ----------
    robot : RobotParameters
        The robot (number of wheels, radii).
    mode : int, str or ContactMode
        Table I number ``1..2**N``, ``"mode:K"``, or a mode of these parameters.

    Returns
    -------
    ContactMode
        The mode of these parameters.

    Raises ``ValueError`` for a number outside ``1..2**N`` or a mode of another geometry.

    Examples
    --------
    >>> contact_mode(RobotParameters.paper(), "mode:8").radii
    (0.3, 0.3, 0.3)
    """
    modes = contact_modes(robot)
    if isinstance(mode, ContactMode):
        if mode not in modes:
            raise ValueError(
                f"{mode.label} is not a contact mode of these parameters "
                f"(radii {mode.radii}, expected one of the {len(modes)} modes of contact_modes())"
            )
        return mode
    if isinstance(mode, str):
        text = mode.strip().lower()
        if not text.startswith("mode:"):
            raise ValueError(f"mode name must look like 'mode:3'; got {mode!r}")
        try:
            mode = int(text[5:])
        except ValueError as exc:
            raise ValueError(f"mode name must look like 'mode:3'; got {mode!r}") from exc
    if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)):
        raise ValueError(f"mode must be an int, 'mode:K' or a ContactMode; got {mode!r}")
    if not 1 <= int(mode) <= len(modes):
        raise ValueError(f"mode number must be in 1..{len(modes)}; got {mode}")
    return modes[int(mode) - 1]


def sector_index(robot: RobotParameters, phi: float | np.ndarray) -> np.ndarray:
    """Sector number ``s`` of each shaft angle: sector ``s`` is ``(w*(s-1/2), w*(s+1/2)]``.

    Even sectors are outer contacts. The switching angles are the floating-point numbers
    ``(k + 1/2) * w`` (:func:`switching_angle`), and the sector is decided by exact comparison
    with them, so an angle equal to a switching angle belongs to the sector below it (the
    paper's closed right end) and the next float above it to the sector above. Non-finite
    angles and angles beyond ``MAX_SHAFT_ANGLE`` raise ``ValueError``.

    Parameters
    ----------
    robot : RobotParameters
        Supplies ``switches_per_turn``.
    phi : float or array_like
        Wheel shaft angle(s) [rad], any shape.

    Returns
    -------
    ndarray of int64
        The sector numbers, with the shape of ``phi``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> sector_index(p, [0.0, np.pi / 8, 0.5, -0.5]).tolist()
    [0, 0, 1, -1]
    """
    phi_arr = check_shaft_angles(phi)
    w = robot.sector_width
    s = np.ceil(phi_arr / w - 0.5)
    # One correction each way makes the float comparison with the boundaries exact.
    s = np.where(phi_arr > (s + 0.5) * w, s + 1.0, s)
    s = np.where(phi_arr <= (s - 0.5) * w, s - 1.0, s)
    return s.astype(np.int64)


def contact_radius(robot: RobotParameters, phi: float | np.ndarray) -> np.ndarray:
    """Contact radius ``L(phi)`` [m] of the paper's half-open sector law, vectorised.

    Parameters
    ----------
    robot : RobotParameters
        Supplies ``D_in``, ``D_out`` and ``switches_per_turn``.
    phi : float or array_like
        Wheel shaft angle(s) [rad], any shape.

    Returns
    -------
    ndarray
        ``D_out`` on outer sectors, ``D_in`` on inner ones, with the shape of ``phi``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> contact_radius(p, [0.0, np.pi / 8, np.pi / 8 + 1e-9, -np.pi / 8]).tolist()
    [0.3, 0.3, 0.2, 0.2]
    """
    s = sector_index(robot, phi)
    return np.where(s % 2 == 0, robot.D_out, robot.D_in)


def switching_angle(robot: RobotParameters, sector: int | np.ndarray, side: int) -> np.ndarray:
    """Switching angle bounding ``sector`` above (``side=+1``) or below (``-1``) [rad].

    Parameters
    ----------
    robot : RobotParameters
        Supplies ``switches_per_turn``.
    sector : int or array_like of int
        Sector number(s) (see :func:`sector_index`).
    side : {-1, +1}
        Lower or upper end of the sector.

    Returns
    -------
    ndarray
        The switching angle(s) [rad], with the shape of ``sector``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> float(switching_angle(p, 0, 1)) == np.pi / 8  # upper end of sector 0
    True
    """
    if side not in (-1, 1):
        raise ValueError(f"side must be -1 or +1; got {side!r}")
    return (np.asarray(sector, dtype=float) + 0.5 * side) * robot.sector_width
