"""Results files of a sweep: CSV or Parquet, written atomically, recognised on re-runs."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .._files import write_atomic

__all__ = ["FORMATS", "read_results", "results_lock", "write_results"]

FORMATS = (".csv", ".parquet")
#: Columns every sweep results file has (how a re-run recognises one).
REQUIRED = ("task_id", "task_hash", "status", "error")
#: The last column of every row written: a row without it (cut off by a crash or an editor)
#: is not finished, and a resumed sweep runs its task again.
END_COLUMN, END_MARK = "row_end", "end"


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"results file must end in .csv or .parquet; got {path.name!r}")
    return suffix


def read_results(path: str | os.PathLike[str]) -> Any:
    """A sweep's results file as a DataFrame; anything else is refused.

    Parameters
    ----------
    path : path
        A ``.csv`` or ``.parquet`` file written by :func:`write_results`.

    Returns
    -------
    pandas.DataFrame
        Its finished rows: a row cut short (without its end mark) is left out, and
        ``attrs["torn_rows"]`` counts them, so that a resumed sweep runs those tasks again.
    """
    import pandas as pd

    p = Path(path)
    suffix = _format(p)
    try:
        if suffix == ".csv":
            df = pd.read_csv(p, dtype={"task_id": str, "task_hash": str}, keep_default_na=False)
        else:
            df = pd.read_parquet(p)
    except Exception as exc:
        raise ValueError(
            f"{p} exists and is not a sweep results file ({type(exc).__name__}); it is left "
            "as it is: choose another output file"
        ) from exc
    missing = [c for c in REQUIRED if c not in df.columns]
    if missing:
        raise ValueError(
            f"{p} exists and is not a sweep results file (no column(s) {missing}); it is "
            "left as it is: choose another output file"
        )
    complete = (
        df[END_COLUMN].astype(str) == END_MARK
        if END_COLUMN in df.columns
        else pd.Series(False, index=df.index)
    )
    torn = int((~complete).sum())
    df = df[complete].drop(columns=[END_COLUMN], errors="ignore").reset_index(drop=True)
    df.attrs["torn_rows"] = torn
    return df


def write_results(path: str | os.PathLike[str], df: Any) -> None:
    """Write ``df`` to ``path`` atomically, with the package's one writer.

    A temporary file beside ``path``, then one rename; the file gets the mode a new file gets
    from the umask, like any file a user makes.

    Parameters
    ----------
    path : path
        ``.csv`` or ``.parquet``.
    df : pandas.DataFrame
        The results.

    Returns
    -------
    None
    """
    p = Path(path)
    suffix = _format(p)
    if not p.parent.is_dir():
        raise ValueError(f"the folder of the results file does not exist: {p.parent}")
    marked = df.drop(columns=[END_COLUMN], errors="ignore").assign(**{END_COLUMN: END_MARK})
    if suffix == ".csv":
        write_atomic(p, lambda tmp: marked.to_csv(tmp, index=False))
    else:
        write_atomic(p, lambda tmp: marked.to_parquet(tmp, index=False))


@contextlib.contextmanager
def results_lock(path: Path | None) -> Iterator[None]:
    """Hold the results file's lock for a whole sweep; refuse at once if another sweep has it.

    Two sweeps writing one file would each rewrite it with only their own rows. The lock is
    an advisory ``flock`` on ``.NAME.lock`` beside the file, removed by its holder at the end
    (a sweep that locked a file already removed checks the inode and counts as refused, so
    two sweeps never both hold it). Where ``fcntl`` does not exist (Windows) no lock is
    taken.

    Parameters
    ----------
    path : Path or None
        The results file; None (no file) takes no lock.

    Yields
    ------
    None
        While the lock is held.
    """
    if path is None:
        yield
        return
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on this platform's CI
        yield
        return
    if not path.parent.is_dir():
        raise ValueError(f"the folder of the results file does not exist: {path.parent}")
    lock = path.with_name(f".{path.name}.lock")
    busy = ValueError(
        f"another sweep is writing {path} (it holds {lock.name}); wait for it to end, or "
        "write this sweep to another file"
    )
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
    held = False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise busy from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:  # the holder removed it between our open and our lock
            raise busy
        held = True
        yield
    finally:
        if held:
            with contextlib.suppress(OSError):
                lock.unlink()  # while still holding it: nobody can lock this inode meanwhile
        os.close(fd)  # releases the lock
