"""Results files of a sweep: CSV or Parquet, written atomically, recognised on re-runs."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .._files import write_atomic

__all__ = ["FORMATS", "read_results", "write_results"]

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
