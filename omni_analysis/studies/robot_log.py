"""A real robot's log: logged motor voltages, encoder angles and (optionally) motion capture.

The format (docs/guide/identification.md): a CSV file (or Parquet with the same columns), one
row per sample, a header naming the columns, lines starting with ``#`` ignored:

``t`` [s]
    Sample time, strictly increasing (not necessarily uniform).
``u1 .. uN`` [V]
    The applied motor voltages, each held from its row to the next (zero-order hold).
``phi1 .. phiN`` [rad]
    The wheel shaft angles from the encoders, each from its encoder's own zero (which is not a
    sector boundary: the offset from the contact pattern is unknown and identified).
``x, y, theta`` [m, m, rad] (optional, all three or none)
    The world pose from a motion-capture system; ``theta`` may be wrapped to (-pi, pi]: it is
    unwrapped on reading.

Other columns are ignored. Every refusal names the file, the column and the line.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._files import write_atomic
from ..model.parameters import RobotParameters

__all__ = ["MAX_LOG_BYTES", "RobotLog", "read_log", "simulated_log"]

#: Largest log file read [bytes] (about 3 million rows of a three-wheeled robot).
MAX_LOG_BYTES = 512 << 20
_POSE = ("x", "y", "theta")


@dataclass(frozen=True)
class RobotLog:
    """One experiment's samples, validated (SI units).

    Attributes
    ----------
    time : ndarray, shape (K,)
        Sample times [s], strictly increasing.
    voltages : ndarray, shape (N, K)
        Motor voltages [V], each held from its sample to the next.
    encoder_angles : ndarray, shape (N, K)
        Encoder readings of the shaft angles [rad], each from its encoder's own zero.
    pose : ndarray, shape (3, K), or None
        Motion-capture pose ``x, y, theta`` [m, m, rad] (theta unwrapped), if logged.
    source : str
        Where the samples came from (the file name, or ``"<arrays>"``).
    """

    time: np.ndarray
    voltages: np.ndarray
    encoder_angles: np.ndarray
    pose: np.ndarray | None
    source: str = "<arrays>"

    def __post_init__(self) -> None:
        for name in ("time", "voltages", "encoder_angles", "pose"):
            arr = getattr(self, name)
            if arr is not None:
                arr = np.array(arr, dtype=float)
                arr.setflags(write=False)
                object.__setattr__(self, name, arr)

    def __repr__(self) -> str:
        pose = "with" if self.pose is not None else "without"
        return (
            f"<RobotLog {self.source!r}: {self.n_wheels} wheels, {self.time.size} samples over "
            f"{self.duration:.6g} s, {pose} motion capture>"
        )

    @property
    def n_wheels(self) -> int:
        """Number of wheels N."""
        return int(self.voltages.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first sample to the last [s]."""
        return float(self.time[-1] - self.time[0])

    @classmethod
    def from_arrays(
        cls,
        robot: RobotParameters,
        time: Any,
        voltages: Any,
        encoder_angles: Any,
        pose: Any = None,
    ) -> RobotLog:
        """A log from arrays, checked as a file is.

        Parameters
        ----------
        robot : RobotParameters
            The robot logged (its number of wheels and sector width).
        time : array_like, shape (K,)
            Sample times [s].
        voltages : array_like, shape (N, K)
            Motor voltages [V].
        encoder_angles : array_like, shape (N, K)
            Encoder angles [rad].
        pose : array_like, shape (3, K), optional
            Motion-capture pose [m, m, rad].

        Returns
        -------
        RobotLog
            The validated log.
        """
        columns: dict[str, np.ndarray] = {"t": _row_array(time, "time")}
        for name, rows, prefix in (
            ("voltages", voltages, "u"),
            ("encoder_angles", encoder_angles, "phi"),
        ):
            arr = _row_array(rows, name, ndim=2)
            for i, row in enumerate(arr):
                columns[f"{prefix}{i + 1}"] = row
        if pose is not None:
            arr = _row_array(pose, "pose", ndim=2)
            if arr.shape[0] != 3:
                raise ValueError(f"pose must have 3 rows (x, y, theta); got shape {arr.shape}")
            columns.update(zip(_POSE, arr, strict=True))
        lines = np.arange(1, columns["t"].size + 1)
        return _validated(columns, lines, "<arrays>", robot, "row")

    def to_csv(self, path: str | os.PathLike[str], *, comment: str = "") -> Path:
        """Write the log in the documented CSV format (atomically).

        Parameters
        ----------
        path : path
            The file to write.
        comment : str
            Text written first as ``#`` comment lines (for example how the log was made).

        Returns
        -------
        Path
            The file written.
        """
        names = ["t", *(f"u{i + 1}" for i in range(self.n_wheels))]
        names += [f"phi{i + 1}" for i in range(self.n_wheels)]
        data = [self.time, *self.voltages, *self.encoder_angles]
        if self.pose is not None:
            names += list(_POSE)
            data += list(self.pose)
        table = np.column_stack(data)
        buf = io.StringIO()
        for line in comment.splitlines():
            buf.write(f"# {line}\n")
        buf.write(",".join(names) + "\n")
        np.savetxt(buf, table, delimiter=",", fmt="%.10g")
        text = buf.getvalue()
        return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _row_array(value: Any, name: str, ndim: int = 1) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of numbers; got {value!r:.60}") from exc
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array; got shape {arr.shape}")
    return arr


def read_log(path: str | os.PathLike[str], robot: RobotParameters) -> RobotLog:
    """Read and check a robot log (CSV, or Parquet by its ``.parquet`` suffix).

    Parameters
    ----------
    path : path
        The log file (format in the module docstring and docs/guide/identification.md).
    robot : RobotParameters
        The robot logged: the log must have its number of wheels, and no encoder angle may
        jump by more than one contact sector between rows (angles in degrees or counts).

    Returns
    -------
    RobotLog
        The validated samples.

    Raises
    ------
    ValueError
        Naming the file, the column and the line: missing columns, a wrong number of wheels,
        non-numeric or non-finite values, time not strictly increasing, angle jumps.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> from importlib.resources import files
    >>> import omni_analysis as oa
    >>> log = oa.read_log(files("omni_analysis") / "data" / "example_log.csv",
    ...                   oa.RobotParameters.paper())
    >>> log.n_wheels, log.pose is not None
    (3, True)
    """
    name = os.fspath(path)
    size = os.stat(name).st_size
    if size > MAX_LOG_BYTES:
        raise ValueError(f"log {name!r}: {size} bytes is more than the {MAX_LOG_BYTES} read")
    if name.endswith(".parquet"):
        columns, lines, where = _parquet_columns(name)
    else:
        columns, lines, where = _csv_columns(name)
    return _validated(columns, lines, name, robot, where)


def _csv_columns(name: str) -> tuple[dict[str, np.ndarray], np.ndarray, str]:
    """The numeric columns of a CSV log and the file line of each row."""
    try:
        with open(name, encoding="utf-8", newline="") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise ValueError(f"log {name!r} is not UTF-8 text: {exc}") from exc
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    for number, fields in _data_lines(text):
        if header is None:
            header = [f.strip() for f in fields]
            continue
        if len(fields) != len(header):
            raise ValueError(
                f"log {name!r}, line {number}: {len(fields)} fields; the header has {len(header)}"
            )
        rows.append(fields)
        lines.append(number)
    if header is None:
        raise ValueError(f"log {name!r} has no header line (t, u1.., phi1.., ...)")
    duplicated = sorted({h for h in header if header.count(h) > 1})
    if duplicated:
        raise ValueError(f"log {name!r}: column(s) {duplicated} appear twice in the header")
    columns: dict[str, np.ndarray] = {}
    for j, col in enumerate(header):
        if not _is_ours(col):
            continue
        values = np.empty(len(rows))
        for k, fields in enumerate(rows):
            try:
                values[k] = float(fields[j])
            except ValueError:
                raise ValueError(
                    f"log {name!r}, line {lines[k]}, column {col!r}: {fields[j].strip()!r} is "
                    "not a number"
                ) from None
        columns[col] = values
    return columns, np.asarray(lines, dtype=int), "line"


def _data_lines(text: str) -> Any:
    """``(line number, fields)`` of every non-empty line not starting with ``#``."""
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        yield number, next(csv.reader([line]))


def _is_ours(col: str) -> bool:
    if col in ("t", *_POSE):
        return True
    for prefix in ("u", "phi"):
        rest = col[len(prefix) :]
        if col.startswith(prefix) and rest.isdigit() and not rest.startswith("0"):
            return True
    return False


def _parquet_columns(name: str) -> tuple[dict[str, np.ndarray], np.ndarray, str]:
    try:
        import pandas as pd

        frame = pd.read_parquet(name)
    except ImportError as exc:  # pragma: no cover - pyarrow is an extra
        raise ValueError(
            f"log {name!r}: reading Parquet needs pyarrow (pip install 'omni_analysis[dask]')"
        ) from exc
    columns: dict[str, np.ndarray] = {}
    for col in frame.columns:
        if isinstance(col, str) and _is_ours(col):
            try:
                columns[col] = frame[col].to_numpy(dtype=float)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"log {name!r}, column {col!r}: not numbers ({exc})") from exc
    return columns, np.arange(1, len(frame) + 1), "row"


def _validated(
    columns: dict[str, np.ndarray],
    lines: np.ndarray,
    name: str,
    robot: RobotParameters,
    where: str,
) -> RobotLog:
    """The log's checks, each naming the column and the line (``where`` says which it is)."""
    N = robot.n_wheels
    found_u = sorted(int(c[1:]) for c in columns if c.startswith("u"))
    needed = ["t", *(f"u{i}" for i in range(1, N + 1)), *(f"phi{i}" for i in range(1, N + 1))]
    missing = [c for c in needed if c not in columns]
    if missing:
        raise ValueError(
            f"log {name!r}: missing column(s) {missing}; a log of this {N}-wheeled robot needs "
            f"t, u1..u{N} and phi1..phi{N}"
        )
    extra = [f"u{i}" for i in found_u if i > N] + [
        c for c in columns if c.startswith("phi") and int(c[3:]) > N
    ]
    if extra:
        raise ValueError(
            f"log {name!r}: column(s) {extra} are for more wheels than the robot's {N}; "
            "check the log against the parameters"
        )
    pose_given = [c for c in _POSE if c in columns]
    if pose_given and len(pose_given) != 3:
        lacking = [c for c in _POSE if c not in columns]
        raise ValueError(f"log {name!r}: the pose needs x, y and theta; missing {lacking}")
    K = columns["t"].size
    if K < 2:
        raise ValueError(f"log {name!r} has {K} data rows; at least 2 are needed")
    for col, values in columns.items():
        bad = np.nonzero(~np.isfinite(values))[0]
        if bad.size:
            k = int(bad[0])
            raise ValueError(
                f"log {name!r}, {where} {lines[k]}, column {col!r}: {float(values[k])!r} is not "
                "a finite number"
            )
    t = columns["t"]
    back = np.nonzero(np.diff(t) <= 0.0)[0]
    if back.size:
        k = int(back[0]) + 1
        raise ValueError(
            f"log {name!r}, {where} {lines[k]}, column 't': time {float(t[k])!r} s does not "
            f"increase (previous row {float(t[k - 1])!r} s)"
        )
    w = robot.sector_width
    for i in range(1, N + 1):
        jumps = np.nonzero(np.abs(np.diff(columns[f"phi{i}"])) > w)[0]
        if jumps.size:
            k = int(jumps[0]) + 1
            step = columns[f"phi{i}"][k] - columns[f"phi{i}"][k - 1]
            raise ValueError(
                f"log {name!r}, {where} {lines[k]}, column 'phi{i}': the angle jumps by "
                f"{step:.6g} rad from the row before, more than one contact sector "
                f"({w:.6g} rad); encoder angles must be in radians and unwrapped "
                "(degrees or counts?)"
            )
    voltages = np.vstack([columns[f"u{i}"] for i in range(1, N + 1)])
    angles = np.vstack([columns[f"phi{i}"] for i in range(1, N + 1)])
    pose = None
    if pose_given:
        pose = np.vstack([columns["x"], columns["y"], np.unwrap(columns["theta"])])
    if not math.isfinite(float(t[-1] - t[0])):  # pragma: no cover - finite values checked
        raise ValueError(f"log {name!r}: time span is not finite")
    return RobotLog(t, voltages, angles, pose, name)


def simulated_log(
    robot: RobotParameters,
    times: Any,
    voltages: Any,
    *,
    encoder_offsets: Any = None,
    encoder_counts: int = 10_000,
    pose_noise: tuple[float, float] | None = (1e-3, 1e-3),
    initial_state: Any = None,
    seed: int = 0,
) -> RobotLog:
    """The log a robot would write: the switched model run on held voltages, then measured.

    The simulator's shaft angles ``phi`` become encoder readings ``q * floor((phi - offset) /
    q)`` with ``q = 2 pi / encoder_counts``; the pose gets white Gaussian noise. For testing
    an identification pipeline on data whose truth is known.

    Parameters
    ----------
    robot : RobotParameters
        The true robot.
    times : array_like, shape (K,)
        Sample times [s].
    voltages : array_like, shape (N, K)
        Voltages [V], each held to the next sample.
    encoder_offsets : array_like, shape (N,), optional
        True shaft angle at each encoder's zero [rad] (default zeros).
    encoder_counts : int
        Encoder counts per shaft turn.
    pose_noise : (float, float) or None
        Standard deviation of the position [m] and heading [rad] noise; None: no motion
        capture in the log.
    initial_state : array_like, shape (6 + N,), optional
        True initial state (default: at rest at the origin, each shaft at a random point of
        its encoder's first count after the offset, as when an encoder is reset).
    seed : int
        Seed of the noise.

    Returns
    -------
    RobotLog
        The measured log (``source`` ``"<simulated>"``).
    """
    from ..simulation import Tolerances, held_input, simulate

    T = np.asarray(times, dtype=float)
    N = robot.n_wheels
    rng = np.random.default_rng(seed)
    q = 2.0 * math.pi / encoder_counts
    offsets = np.zeros(N) if encoder_offsets is None else np.asarray(encoder_offsets, float)
    x0 = np.zeros(6 + N) if initial_state is None else np.array(initial_state, dtype=float)
    if initial_state is None:  # each shaft somewhere in its encoder's first count
        x0[6:] = offsets + q * rng.uniform(0.0, 1.0, N)
    res = simulate(
        robot,
        held_input(T, voltages),
        float(T[-1]),
        initial_state=x0,
        timepts=T,
        t0=float(T[0]),
        tolerances=Tolerances(rtol=1e-12, atol=1e-13),
    )
    X = res.states[:, np.searchsorted(res.time, T, side="left")]
    angles = q * np.floor((X[6:] - offsets[:, None]) / q)
    pose = None
    if pose_noise is not None:
        sd = np.array([pose_noise[0], pose_noise[0], pose_noise[1]])[:, None]
        pose = X[:3] + sd * rng.standard_normal(X[:3].shape)
    log = RobotLog.from_arrays(robot, T, voltages, angles, pose)
    return RobotLog(log.time, log.voltages, log.encoder_angles, log.pose, "<simulated>")
