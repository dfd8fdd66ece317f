"""The one atomic file writer of the package (reports, the ``lmi`` JSON, sweep results).

A file is written to a temporary file beside its target, given the mode a new file gets from
the umask (``0644`` under the usual ``022``; :func:`tempfile.mkstemp` alone would leave
``0600``) or the mode of the file it replaces, and moved into place with one
:func:`os.replace`: a reader sees the old file or the new one, never half of one, and a
failure leaves the target as it was and no temporary file behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["new_file_mode", "write_atomic"]


def new_file_mode(target: Path) -> int:
    """The mode ``target`` should get: its own if it exists, else what the umask gives.

    Parameters
    ----------
    target : Path
        The file about to be written.

    Returns
    -------
    int
        Permission bits.
    """
    try:
        return target.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomic(path: str | os.PathLike[str], write: Callable[[Path], None]) -> Path:
    """Write ``path`` atomically: ``write(tmp)`` fills a temporary file, then one rename.

    Parameters
    ----------
    path : path
        The file (its folder must exist).
    write : callable
        ``write(tmp_path)`` writes the whole content to ``tmp_path``.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        Creating, writing or renaming failed; the target is unchanged.
    """
    target = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, new_file_mode(target))
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return target
