"""Physical parameters of a switch-wheeled omnidirectional robot (SI units).

Everything inside the toolbox is SI. The paper (seed paper, Section IV) quotes the motor
back-emf constant as a *speed* constant, ``k_b = 328 rpm/V``; :func:`speed_constant_to_back_emf`
turns that into the SI back-emf constant in V*s/rad (docs/model.md §1).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .._repr import shown

__all__ = [
    "MAX_WHEELS",
    "U_MAX",
    "RobotParameters",
    "check_wheel_limit",
    "speed_constant_to_back_emf",
]

#: Most wheels a robot may have: the toolbox builds the ``2**N`` contact modes (Table I) in
#: many places, and 2**12 = 4096 modes is the largest table that stays quick to build.
MAX_WHEELS = 12
#: The motor voltage limit [V] the analyses assume unless told otherwise (``u_max``): the paper
#: gives none, and 24 V is a common supply for such drives.
U_MAX = 24.0
#: Largest parameter file read [bytes].
_MAX_FILE_BYTES = 1 << 20


class _DuplicateKeyError(ValueError):
    pass


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKeyError(f"key {key!r} appears twice")
        out[key] = value
    return out


#: A kinematic matrix ``J_M`` whose smallest singular value is below this fraction of its
#: largest, in any contact mode, counts as singular (the wheels cannot drive the robot there).
_MIN_RELATIVE_SINGULAR_VALUE = 1e-8

#: Scalar fields of :class:`RobotParameters`, in the paper's order.
SCALAR_FIELDS: tuple[str, ...] = (
    "m",
    "Iv",
    "R",
    "D_in",
    "D_out",
    "I0",
    "kt",
    "kb",
    "n",
    "b0",
    "Ra",
)


def speed_constant_to_back_emf(rpm_per_volt: float) -> float:
    """Convert a motor speed constant in rpm/V to the back-emf constant in V*s/rad.

    Parameters
    ----------
    rpm_per_volt : float
        Motor speed constant [rpm/V], as printed in data sheets (and in the paper).

    Returns
    -------
    float
        Back-emf constant ``k_b`` [V*s/rad] = ``60 / (2*pi*rpm_per_volt)``.

    Examples
    --------
    >>> round(speed_constant_to_back_emf(328.0), 6)
    0.029114
    """
    if isinstance(rpm_per_volt, bool) or not isinstance(
        rpm_per_volt, (int, float, np.integer, np.floating)
    ):
        raise ValueError(
            f"speed constant must be a number in rpm/V (not a string or a boolean); got "
            f"{rpm_per_volt!r}"
        )
    try:
        value = float(rpm_per_volt)
    except OverflowError:
        value = math.inf
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(
            f"speed constant must be a finite positive number in rpm/V; got {shown(rpm_per_volt)}"
        )
    return 60.0 / (2.0 * math.pi * value)


def check_wheel_limit(
    robot: RobotParameters, limit: int, analyses: str, why: str, still: str
) -> None:
    """Refuse, before any work, a robot with more wheels than an analysis takes.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    limit : int
        The most wheels the analysis takes.
    analyses : str
        What refuses (``"the reports analyse"``), the start of the message.
    why : str
        Why the limit, in parentheses after it.
    still : str
        What still takes the robot.

    Returns
    -------
    None
    """
    if robot.n_wheels > limit:
        raise ValueError(
            f"{analyses} robots of at most {limit} wheels ({why}); this robot has "
            f"{robot.n_wheels}. {still}"
        )


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"parameter {name} must be a real number; got {shown(value)}")
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out) or out <= 0.0:
        raise ValueError(f"parameter {name} must be finite and positive; got {shown(value)}")
    return out


def _degrees_to_radians(name: str, degrees: Any) -> list[float]:
    """A parameter file's ``psi_deg``: wheel directions in degrees, as radians."""
    ok = isinstance(degrees, list) and all(
        not isinstance(a, bool) and isinstance(a, (int, float)) for a in degrees
    )
    if not ok:
        raise ValueError(
            f"parameter file {name!r}: psi_deg must be a list of wheel directions in degrees; "
            f"got {degrees!r}"
        )
    try:
        return [math.radians(float(a)) for a in degrees]
    except OverflowError:
        raise ValueError(f"parameter file {name!r}: psi_deg holds a too large integer") from None


def _read_table(path: str | os.PathLike[str], name: str) -> Any:
    """The parsed content of a parameter file; every failure a ValueError naming the file."""
    try:
        if os.path.getsize(path) > _MAX_FILE_BYTES:
            raise ValueError(
                f"parameter file {name!r} is larger than {_MAX_FILE_BYTES // 1024} KiB; "
                "a robot's parameters fit in a few hundred bytes"
            )
        with open(path, "rb") as fb:
            raw = fb.read()
    except OSError as exc:
        raise ValueError(f"cannot read parameter file {name!r}: {exc}") from exc
    kind = "TOML" if name.lower().endswith(".toml") else "JSON"
    try:
        text = raw.decode("utf-8")
        if kind == "TOML":
            return tomllib.loads(text)
        return json.loads(text, object_pairs_hook=_no_duplicate_keys)
    except UnicodeDecodeError as exc:
        raise ValueError(f"parameter file {name!r} is not UTF-8 text: {exc}") from exc
    except RecursionError as exc:
        raise ValueError(
            f"parameter file {name!r} nests lists or tables deeper than can be read; a "
            "robot's parameters are one flat table of numbers and lists of numbers"
        ) from exc
    except _DuplicateKeyError as exc:
        raise ValueError(f"parameter file {name!r}: {exc}") from exc
    except ValueError as exc:  # JSONDecodeError, TOMLDecodeError, an integer of > 4300 digits
        raise ValueError(f"parameter file {name!r} is not valid {kind}: {exc}") from exc


@dataclass(frozen=True)
class RobotParameters:
    """Parameters of an N-wheeled robot with switching wheel contact radius, all in SI units.

    Field names follow the paper (eqs. (3)-(9)).

    Parameters
    ----------
    m : float
        Robot mass [kg].
    Iv : float
        Robot moment of inertia about the vertical axis through the centre of gravity [kg*m^2].
    R : float
        Wheel radius [m].
    D_in : float
        Inner contact radius: distance from the robot centre to the inner contact point [m].
    D_out : float
        Outer contact radius [m]; must exceed ``D_in``.
    I0 : float
        Moment of inertia of motor, gear train and wheel, referred to the motor shaft [kg*m^2].
    kt : float
        Motor torque constant [N*m/A].
    kb : float
        Motor back-emf constant [V*s/rad] (use :func:`speed_constant_to_back_emf` for rpm/V).
    n : float
        Gear reduction ratio [-].
    b0 : float
        Viscous friction of motor, gear and wheel shaft, referred to the motor shaft [N*m*s/rad].
    Ra : float
        Armature resistance [Ohm].
    psi : tuple of float
        Traction direction of each wheel in the moving frame [rad] (docs/model.md §2); the number
        of entries is the number of wheels N >= 3. Default: the paper's (120°, 240°, 0°).
    switches_per_turn : int
        Contact switches per shaft turn (even, >= 2): 8 for MY wheel-II (the paper); the sector
        law of docs/model.md §3 is generalised to sectors of width ``2*pi/switches_per_turn``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> round(p.p0, 3), round(p.p1, 1), round(p.p2, 2)
    (2.425, 363.4, 23.93)
    >>> p.n_wheels
    3
    """

    m: float
    Iv: float
    R: float
    D_in: float
    D_out: float
    I0: float
    kt: float
    kb: float
    n: float
    b0: float
    Ra: float
    psi: tuple[float, ...] = field(default=(2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0, 0.0))
    switches_per_turn: int = 8

    def __post_init__(self) -> None:
        for name in SCALAR_FIELDS:
            object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        if self.D_in >= self.D_out:
            raise ValueError(
                f"parameter D_in must be smaller than D_out; got D_in={self.D_in!r} "
                f">= D_out={self.D_out!r}"
            )
        try:
            psi = tuple(float(a) for a in np.asarray(self.psi, dtype=float).reshape(-1))
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"parameter psi must be a sequence of wheel angles in rad; got {self.psi!r}"
            ) from exc
        if np.ndim(self.psi) != 1 or len(psi) < 3:
            raise ValueError(
                f"parameter psi must be a 1-D sequence of at least 3 wheel angles [rad]; "
                f"got {self.psi!r}"
            )
        if len(psi) > MAX_WHEELS:
            raise ValueError(
                f"parameter psi: at most {MAX_WHEELS} wheels are supported (the toolbox builds "
                f"all 2**N contact modes); got {len(psi)}"
            )
        if not all(math.isfinite(a) for a in psi):
            raise ValueError(f"parameter psi must hold finite angles [rad]; got {self.psi!r}")
        beyond = [a for a in psi if abs(a) > 2.0 * math.pi]
        if beyond:
            warnings.warn(
                f"parameter psi: {beyond[0]:g} rad is more than a full turn: degrees given as "
                "radians? psi is in radians (np.radians(...)); a parameter file may give "
                "psi_deg instead",
                UserWarning,
                stacklevel=3,
            )
        object.__setattr__(self, "psi", psi)
        self._check_kinematics(psi)
        spt = self.switches_per_turn
        if isinstance(spt, bool) or not isinstance(spt, (int, np.integer)) or spt < 2 or spt % 2:
            raise ValueError(
                "parameter switches_per_turn must be an even integer >= 2 "
                f"(alternating inner/outer sectors); got {spt!r}"
            )
        object.__setattr__(self, "switches_per_turn", int(spt))

    def _check_kinematics(self, psi: tuple[float, ...]) -> None:
        """``J_M`` must have full rank 3 in every contact mode and at the average radius."""
        N = len(psi)
        bits = (np.arange(2**N)[:, None] >> np.arange(N - 1, -1, -1)[None, :]) & 1
        radii = np.vstack(
            [
                np.where(bits == 1, self.D_out, self.D_in),
                np.full((1, N), 0.5 * (self.D_in + self.D_out)),
            ]
        )
        J = np.empty((radii.shape[0], N, 3))
        J[:, :, 0] = np.cos(psi)
        J[:, :, 1] = np.sin(psi)
        J[:, :, 2] = radii
        sv = np.linalg.svd(J, compute_uv=False)
        bad = np.nonzero(sv[:, -1] < _MIN_RELATIVE_SINGULAR_VALUE * sv[:, 0])[0]
        if bad.size:
            k = int(bad[0])
            where = "at the average radius" if k == 2**N else f"in contact mode {k + 1}"
            raise ValueError(
                "parameter psi: the wheels cannot drive all three velocity components "
                f"{where} (the kinematic matrix J_M with radii {radii[k].tolist()} m is "
                f"singular, rank < 3); got psi={self.psi!r}, D_in={self.D_in!r}, "
                f"D_out={self.D_out!r}"
            )

    # ------------------------------------------------------------------ constructors
    @classmethod
    def paper(cls, **changes: Any) -> RobotParameters:
        """The paper's robot (Section IV), with ``k_b = 328 rpm/V`` converted to V*s/rad.

        Parameters
        ----------
        **changes
            Fields to override, by name (SI units).

        Examples
        --------
        >>> RobotParameters.paper(m=40.0).m
        40.0
        """
        values: dict[str, Any] = dict(
            m=33.0,
            Iv=1.35,
            R=0.06,
            D_in=0.2,
            D_out=0.3,
            I0=9.7e-6,
            kt=0.0292,
            kb=speed_constant_to_back_emf(328.0),
            n=30.0,
            b0=6e-5,
            Ra=0.61,
        )
        unknown = set(changes) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {sorted(unknown)}; expected some of "
                f"{[f.name for f in dataclasses.fields(cls)]}"
            )
        values.update(changes)
        return cls(**values)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RobotParameters:
        """Build parameters from a mapping (e.g. a JSON file's content), all SI.

        Unknown keys raise ``ValueError``; missing ones are an error too, except ``psi`` and
        ``switches_per_turn``, which default to the paper's robot.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"robot parameters must be a mapping; got {type(data).__name__}")
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = set(data) - set(names)
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; expected some of {names}")
        missing = [k for k in SCALAR_FIELDS if k not in data]
        if missing:
            raise ValueError(f"missing parameter(s) {missing}")
        return cls(**dict(data))

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> RobotParameters:
        """Read parameters from a JSON (``.json``) or TOML (``.toml``) file of SI values.

        The back-emf constant may be given as the data-sheet speed constant instead:
        ``kb_rpm_per_volt = 328`` is converted with :func:`speed_constant_to_back_emf`; the
        wheel directions may be given in degrees as ``psi_deg = [90, 210, 330]``. Fields left
        out are taken from the paper's robot.

        Parameters
        ----------
        path : path
            The file; its suffix chooses the format (anything but ``.toml`` is read as JSON).

        Raises ``ValueError`` naming the file (and the field) for unreadable, oversized or
        non-UTF-8 files, duplicate JSON keys, a non-table, unknown keys or bad values.

        Returns
        -------
        RobotParameters
            The validated parameters.
        """
        name = os.fspath(path)
        data = _read_table(path, name)
        if not isinstance(data, dict):
            raise ValueError(f"parameter file {name!r} must hold a JSON object / TOML table")
        if "kb_rpm_per_volt" in data:
            if "kb" in data:
                raise ValueError(f"parameter file {name!r} gives both kb and kb_rpm_per_volt")
            try:
                data["kb"] = speed_constant_to_back_emf(data.pop("kb_rpm_per_volt"))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"parameter file {name!r}: kb_rpm_per_volt: {exc}") from exc
        if "psi_deg" in data:
            if "psi" in data:
                raise ValueError(f"parameter file {name!r} gives both psi and psi_deg")
            data["psi"] = _degrees_to_radians(name, data.pop("psi_deg"))
        base = cls.paper().to_dict()
        unknown = set(data) - set(base)
        if unknown:
            raise ValueError(
                f"parameter file {name!r}: unknown parameter(s) {sorted(unknown)}; "
                f"expected some of {sorted(base)}, kb_rpm_per_volt or psi_deg"
            )
        base.update(data)
        try:
            return cls.from_dict(base)
        except ValueError as exc:
            raise ValueError(f"parameter file {name!r}: {exc}") from exc

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> RobotParameters:
        """Read a JSON parameter file; see :meth:`from_file`.

        Parameters
        ----------
        path : path
            The file.
        """
        return cls.from_file(path)

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a plain dict (JSON-serialisable), all SI.

        Returns
        -------
        dict
            Field name to value (``psi`` as a list of angles [rad]).

        Examples
        --------
        >>> RobotParameters.paper().to_dict()["D_out"]
        0.3
        """
        out: dict[str, Any] = {name: getattr(self, name) for name in SCALAR_FIELDS}
        out["psi"] = list(self.psi)
        out["switches_per_turn"] = self.switches_per_turn
        return out

    def to_toml(self) -> str:
        """The parameters as a TOML parameter file (``--params`` and :meth:`from_file` read it).

        Floats are written with :func:`repr`, so reading the text back gives the same values
        exactly.

        Returns
        -------
        str
            TOML text, one ``field = value`` line per field (SI units).

        Examples
        --------
        >>> import tomllib
        >>> p = RobotParameters.paper()
        >>> RobotParameters.from_dict(tomllib.loads(p.to_toml())) == p
        True
        """
        lines = [f"{name} = {getattr(self, name)!r}" for name in SCALAR_FIELDS]
        lines.append("psi = [" + ", ".join(repr(a) for a in self.psi) + "]")
        lines.append(f"switches_per_turn = {self.switches_per_turn}")
        return "\n".join(lines) + "\n"

    def replace(self, **changes: Any) -> RobotParameters:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Fields and their new values, SI (``m=40.0``, ``D_in=0.18``).

        Returns
        -------
        RobotParameters
            The changed copy.

        Examples
        --------
        >>> RobotParameters.paper().replace(m=40.0).m
        40.0
        """
        fields = [f.name for f in dataclasses.fields(self) if f.init]
        unknown = sorted(set(changes) - set(fields))
        if unknown:
            raise ValueError(f"unknown robot parameter(s) {unknown}; expected some of {fields}")
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ derived
    @property
    def n_wheels(self) -> int:
        """Number of wheels N."""
        return len(self.psi)

    @property
    def p0(self) -> float:
        """``n^2 I0 / R^2`` [kg]: motor-side inertia reflected to the contact (eq. 9)."""
        return self.n**2 * self.I0 / self.R**2

    @property
    def p1(self) -> float:
        """``(n^2/R^2)(b0 + kt*kb/Ra)`` [N*s/m]: friction plus back-emf damping (eq. 9)."""
        return self.n**2 / self.R**2 * (self.b0 + self.kt * self.kb / self.Ra)

    @property
    def p2(self) -> float:
        """``n*kt/(R*Ra)`` [N/V]: traction force per volt at stall (eq. 9)."""
        return self.n * self.kt / (self.R * self.Ra)

    @property
    def L_average(self) -> float:
        """Average contact radius ``L_a = (D_in + D_out)/2`` [m] (Section III)."""
        return 0.5 * (self.D_in + self.D_out)

    @cached_property
    def directions(self) -> np.ndarray:
        """Traction directions as an (N, 2) array of ``(cos psi_i, sin psi_i)``."""
        psi = np.asarray(self.psi)
        out = np.column_stack([np.cos(psi), np.sin(psi)])
        out.setflags(write=False)
        return out

    @property
    def sector_width(self) -> float:
        """Angular width of one contact sector [rad]: ``2*pi/switches_per_turn``."""
        return 2.0 * math.pi / self.switches_per_turn
