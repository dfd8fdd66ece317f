"""Writing into a user's folder without ever losing or leaving anything.

:class:`ReportFolder` is how the reports reach disk:

- it refuses ``/`` and the home directory, and a path that is a file;
- it keeps a manifest (``.omni-analysis-manifest.json``) of the files it wrote and their
  SHA-256, and refuses to replace a file it did not write, or one changed since it wrote it,
  unless ``force=True``;
- it stages everything in a hidden folder *inside* the output folder, created before any
  computing starts (so an unwritable folder fails at once, and renames never cross file
  systems: a mount point or a tmpfs ``--out`` works), and moves each file into place with an
  atomic :func:`os.replace` only when all of them exist;
- it removes the files of an earlier run that this run does not write (if unchanged), and on
  any error, ``KeyboardInterrupt`` or termination it removes its staging folder and any folder
  it created, leaving the output folder as it was.

:func:`write_text_atomic` writes one file the same way (``omni-analysis lmi --json``).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import socket
import tempfile
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from types import TracebackType

from .._files import write_atomic

__all__ = [
    "MANIFEST",
    "ManifestWarning",
    "OutputWriteError",
    "ReportFolder",
    "UnsafeOutputError",
    "write_text_atomic",
]

#: The manifest file, in the output folder.
MANIFEST = ".omni-analysis-manifest.json"
_STAGING_PREFIX = ".omni-report-"
# a staging folder's name: the prefix, the writing process and host, mkdtemp's random part
_STAGING_NAME = re.compile(r"^\.omni-report-(\d+)@([A-Za-z0-9.]*)-[a-z0-9_]+$")


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9.]", "", socket.gethostname())[:64]


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True  # another user's process, or not a pid: leave its folder alone
    return True


def remove_abandoned_staging(out: Path) -> list[Path]:
    """Remove the staging folders that runs killed on this host left in ``out``.

    A run killed with SIGKILL (the kernel's out-of-memory killer, say) cannot clean up. Its
    staging folder names its process and host; one whose process no longer runs on this host
    is removed (a folder, never through a link). Folders of live processes, of other hosts
    (a shared file system) and of any other name are left alone.

    Parameters
    ----------
    out : Path
        The output folder.

    Returns
    -------
    list of Path
        The folders removed.
    """
    removed = []
    host = _host()
    try:
        entries = list(out.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = _STAGING_NAME.match(entry.name)
        if not match or match.group(2) != host or entry.is_symlink() or not entry.is_dir():
            continue
        if not _process_alive(int(match.group(1))):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


class UnsafeOutputError(ValueError):
    """Writing there would overwrite or endanger a user's files (a bad argument)."""


class OutputWriteError(OSError):
    """The output could not be written (permissions, disk full, read-only file system)."""


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _refuse_dangerous(path: Path) -> Path:
    resolved = path.expanduser().resolve()
    if resolved == Path(resolved.anchor):
        raise UnsafeOutputError(f"refusing to write reports into the root folder {resolved}")
    if resolved == Path.home().resolve():
        raise UnsafeOutputError(
            f"refusing to write reports into the home folder {resolved}; give a subfolder"
        )
    if resolved.exists() and not resolved.is_dir():
        raise UnsafeOutputError(f"output path {str(path)!r} exists and is not a folder")
    return resolved


def _io_error(action: str, path: Path, exc: OSError) -> OutputWriteError:
    reason = exc.strerror or str(exc)
    return OutputWriteError(exc.errno, f"cannot {action} {path}: {reason}")


class ReportFolder:
    """An output folder written all at once, with a manifest of what the toolbox wrote.

    Use as ``folder.check(names)`` (before computing), then ``with folder:`` around the
    computation, writing each file at ``folder.path(name)`` and finishing with
    ``folder.commit()``. Leaving the ``with`` block without ``commit`` discards everything.

    Parameters
    ----------
    out : path
        The output folder (created if missing).
    force : bool
        Replace files the toolbox did not write (or that were changed since).
    known : iterable of str, optional
        Every relative path this program may write here: a manifest entry naming anything
        else is ignored (never replaced or deleted as stale). Default: any path inside.
    """

    def __init__(
        self,
        out: str | os.PathLike[str],
        *,
        force: bool = False,
        known: Iterable[str] | None = None,
    ) -> None:
        self.out = _refuse_dangerous(Path(out))
        self.force = bool(force)
        self.known = None if known is None else frozenset(known)
        self.previous = self._read_manifest()
        self.staging: Path | None = None
        self._created: list[Path] = []
        self._staged: list[str] = []

    def _read_manifest(self) -> dict[str, str]:
        """The manifest's entries that name a plain file of ours inside the folder.

        The manifest is data from disk: an entry that leaves the folder (``..``, an absolute
        path), passes through a link, names a link or a folder, or is not a name this
        program writes is ignored with a warning, so it can never make a later run replace
        or delete anything else.
        """
        path = self.out / MANIFEST
        if path.is_symlink():
            warnings.warn(f"{path} is a link; ignored", ManifestWarning, stacklevel=3)
            return {}
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            files = {str(k): str(v) for k, v in data["files"].items()}
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return {}
        kept = {}
        for rel, digest in files.items():
            why = _unsafe_entry(self.out, rel, self.known)
            if why:
                warnings.warn(
                    f"{path}: entry {rel!r} ignored ({why})", ManifestWarning, stacklevel=3
                )
            else:
                kept[rel] = digest
        return kept

    def conflicts(self, names: Iterable[str]) -> list[str]:
        """Names that exist in the folder but are not the toolbox's unchanged files.

        Parameters
        ----------
        names : iterable of str
            Relative paths about to be written.

        Returns
        -------
        list of str
            The relative paths that would overwrite a user's file.
        """
        out = []
        for rel in names:
            dst = self.out / rel
            if not dst.exists() and not dst.is_symlink():
                continue
            if dst.is_symlink() or not dst.is_file():
                out.append(rel)
                continue
            known = self.previous.get(rel)
            if known is None or known != _sha256(dst):
                out.append(rel)
        return out

    def check(self, names: Iterable[str]) -> None:
        """Raise :class:`UnsafeOutputError` if writing ``names`` would replace a user's file.

        Parameters
        ----------
        names : iterable of str
            Relative paths about to be written.

        Returns
        -------
        None
        """
        names = list(names)
        for rel in names:
            link = _link_on_the_way(self.out, rel)
            if link is not None:  # refused even with --force: it would write elsewhere
                raise UnsafeOutputError(
                    f"{link} is a link: writing {rel} there would write outside {self.out}; "
                    "remove the link or choose another --out"
                )
        if self.force:
            return
        found = self.conflicts(names)
        if found:
            shown = ", ".join(found[:5]) + (f" and {len(found) - 5} more" if len(found) > 5 else "")
            raise UnsafeOutputError(
                f"{self.out} holds files that omni-analysis did not write (or that changed "
                f"since): {shown}; choose another --out, move them, or pass --force"
            )

    # ------------------------------------------------------------------ staging
    def __enter__(self) -> ReportFolder:
        missing = []
        probe = self.out
        while not probe.exists():
            missing.append(probe)
            probe = probe.parent
        try:
            for folder in reversed(missing):
                folder.mkdir()
                self._created.append(folder)
            remove_abandoned_staging(self.out)
            prefix = f"{_STAGING_PREFIX}{os.getpid()}@{_host()}-"
            self.staging = Path(tempfile.mkdtemp(prefix=prefix, dir=self.out))
        except OSError as exc:
            self._remove_created()
            raise _io_error("write into", self.out, exc) from None
        return self

    def path(self, rel: str) -> Path:
        """Where to write the file ``rel`` now (inside the staging folder).

        Parameters
        ----------
        rel : str
            Relative path in the output folder, e.g. ``"figures/case1_pose.png"``.

        Returns
        -------
        Path
            The staging path (its folder exists).
        """
        if self.staging is None:
            raise RuntimeError("ReportFolder.path() is only valid inside 'with folder:'")
        target = self.staging / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        self._staged.append(rel)
        return target

    @property
    def staged(self) -> list[str]:
        """The relative paths staged so far, in order."""
        return list(dict.fromkeys(self._staged))

    def write_text(self, rel: str, text: str) -> None:
        """Stage a UTF-8 text file (a final newline is added if missing).

        Parameters
        ----------
        rel : str
            Relative path in the output folder.
        text : str
            Its content.

        Returns
        -------
        None
        """
        target = self.path(rel)
        try:
            target.write_text(text if text.endswith("\n") else text + "\n", encoding="utf-8")
        except OSError as exc:
            raise _io_error("write", self.out / rel, exc) from None

    def stage(self, rel: str, write: Callable[[Path], None]) -> None:
        """Stage a file produced by ``write(path)`` (a figure's ``savefig``, say).

        Parameters
        ----------
        rel : str
            Relative path in the output folder.
        write : callable
            Writes the file at the path it is given.

        Returns
        -------
        None
        """
        target = self.path(rel)
        try:
            write(target)
        except OSError as exc:
            raise _io_error("write", self.out / rel, exc) from None

    def commit(self) -> list[Path]:
        """Move every staged file into place, drop stale files, write the manifest.

        Returns
        -------
        list of Path
            The files written, in the order they were staged.
        """
        assert self.staging is not None
        names = self.staged
        self.check(names)  # again: the folder may have changed while computing
        manifest: dict[str, str] = {}
        written = []
        try:
            for rel in names:
                src, dst = self.staging / rel, self.out / rel
                digest = _sha256(src)
                if not dst.parent.exists():
                    dst.parent.mkdir(parents=True)
                    self._created.append(dst.parent)
                os.replace(src, dst)
                manifest[rel] = digest
                written.append(dst)
            self._drop_stale(set(names))
        except OSError as exc:
            self._write_manifest({**self._unchanged_previous(set(names)), **manifest})
            raise _io_error("write into", self.out, exc) from None
        self._write_manifest(manifest)
        self._created = []  # the folders now hold the reports: keep them
        return written

    def _unchanged_previous(self, names: set[str]) -> dict[str, str]:
        keep = {}
        for rel, digest in self.previous.items():
            dst = self.out / rel
            if rel not in names and dst.is_file() and _sha256(dst) == digest:
                keep[rel] = digest
        return keep

    def _drop_stale(self, names: set[str]) -> None:
        """Remove files of an earlier run that this run did not write, if unchanged."""
        for rel in self._unchanged_previous(names):
            dst = self.out / rel
            dst.unlink()
            parent = dst.parent
            while parent != self.out and parent.is_dir() and not any(parent.iterdir()):
                parent.rmdir()
                parent = parent.parent

    def _write_manifest(self, files: dict[str, str]) -> None:
        text = json.dumps(
            {"written_by": "omni-analysis report", "files": dict(sorted(files.items()))},
            indent=2,
        )
        write_text_atomic(self.out / MANIFEST, text + "\n")

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        self._remove_created()

    def _remove_created(self) -> None:
        for folder in reversed(self._created):
            try:
                folder.rmdir()  # only if empty: never removes anything else
            except OSError:
                pass
        self._created = []


class ManifestWarning(UserWarning):
    """An entry of the output folder's manifest was ignored (outside it, a link, unknown)."""


def _link_on_the_way(out: Path, rel: str) -> Path | None:
    """The first link among the folders between ``out`` and ``out / rel``, if any."""
    probe = out
    for part in Path(rel).parts[:-1]:
        probe = probe / part
        if probe.is_symlink():
            return probe
    return None


def _unsafe_entry(out: Path, rel: str, known: frozenset[str] | None) -> str:
    """Why a manifest entry must not be trusted ('' when it may)."""
    pure = Path(rel)
    if pure.is_absolute() or not pure.parts or any(p in ("..", ".", "") for p in pure.parts):
        return "not a path inside the folder"
    if known is not None and rel not in known:
        return "not a file omni-analysis writes"
    if _link_on_the_way(out, rel) is not None:
        return "it passes through a link"
    target = out / pure
    if target.is_symlink() or (target.exists() and not target.is_file()):
        return "not a plain file"
    return ""


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file beside it and one rename.

    Parameters
    ----------
    path : path
        The file to write (its folder must exist).
    text : str
        The content (UTF-8).

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    if target.is_dir():
        raise UnsafeOutputError(f"{target} is a folder; give a file name")
    try:
        return write_atomic(target, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    except OSError as exc:
        raise _io_error("write", target, exc) from None
