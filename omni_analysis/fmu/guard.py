"""The FMU's front binary: FMI calls checked in C before pythonfmu's binary sees them.

pythonfmu answers a refused step with ``fmi2Discard`` and any Python exception with
``fmi2Fatal``; an importer never sees ``fmi2Error``. :func:`install_guard` compiles
``guard.c`` (beside this module) with a table of the FMU's variables read from its
``modelDescription.xml``, makes it the FMU's binary for this platform and keeps pythonfmu's
beside it as ``<modelIdentifier>_pythonfmu``: bad use is refused with ``fmi2Error`` and a
message naming the variable before Python is reached.
"""

from __future__ import annotations

import io
import json
import os
import platform
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from .slave import PARAMETER_RULES

__all__ = ["GUARD_SOURCE", "INNER_SUFFIX", "compiler", "guard_platform", "install_guard"]

#: The C source of the front binary.
GUARD_SOURCE = Path(__file__).with_name("guard.c")
#: What pythonfmu's binary is renamed to, after the model identifier.
INNER_SUFFIX = "_pythonfmu"
#: The compiler's time limit [s].
COMPILE_TIMEOUT = 120.0

_KINDS = {"input": "INPUT", "parameter": "FIXED", "output": "OUTPUT", "local": "LOCAL"}
_TYPES = {"Real": "REAL", "Integer": "INTEGER", "Boolean": "BOOLEAN", "String": "STRING"}


def guard_platform() -> tuple[str, str] | None:
    """The FMI binaries folder and library suffix the guard is built for here, if any.

    Returns
    -------
    tuple of str or None
        ``("linux64", ".so")`` or ``("darwin64", ".dylib")``; None elsewhere (Windows, or
        a machine pythonfmu ships no binary for).
    """
    machine = platform.machine().lower()
    if sys.platform.startswith("linux") and machine in ("x86_64", "amd64"):
        return "linux64", ".so"
    if sys.platform == "darwin" and machine in ("x86_64", "arm64"):
        return "darwin64", ".dylib"
    return None


def compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc``, ``gcc`` or ``clang`` on the PATH.

    Returns
    -------
    str or None
        Its path or name; None when there is none.
    """
    named = os.environ.get("CC", "").strip()
    if named:
        return named
    return next((found for c in ("cc", "gcc", "clang") if (found := shutil.which(c))), None)


def variable_table(model_description: bytes) -> str:
    """The C table of the FMU's variables (``guard_variables.h``).

    Parameters
    ----------
    model_description : bytes
        The FMU's ``modelDescription.xml``.

    Returns
    -------
    str
        C source defining ``VARIABLES``, ``N_VARIABLES``, ``VALID_VR`` and ``INNER_SUFFIX``.
    """
    root = ElementTree.fromstring(model_description)
    rows, valid = [], None
    for v in root.iter("ScalarVariable"):
        name, typed = v.get("name", ""), v[0]
        causality = v.get("causality", "local")
        if causality not in _KINDS or typed.tag not in _TYPES:
            raise ValueError(f"model description: variable {name!r} is of an unknown kind")
        if causality == "parameter" and v.get("variability") != "fixed":
            raise ValueError(f"model description: parameter {name!r} is not fixed")
        vr = int(v.get("valueReference", "-1"))
        if name == "parameters_valid":
            valid = vr
        rule = PARAMETER_RULES.get(name, "finite") if typed.tag != "Boolean" else "any"
        unit = typed.get("unit", "1")
        rows.append(
            f"    {{{vr}u, {_TYPES[typed.tag]}, {_KINDS[causality]}, {rule.upper()}, "
            f"{json.dumps(name)}, {json.dumps(unit)}}},"
        )
    if valid is None:
        raise ValueError("model description: no parameters_valid variable")
    return "\n".join(
        [
            "static const variable VARIABLES[] = {",
            *rows,
            "};",
            "#define N_VARIABLES (sizeof VARIABLES / sizeof VARIABLES[0])",
            f"#define VALID_VR {valid}u",
            f"#define INNER_SUFFIX {json.dumps(INNER_SUFFIX)}",
            "",
        ]
    )


def install_guard(fmu: bytes, workdir: Path, identifier: str) -> bytes:
    """The FMU with the guard as its binary for this platform.

    Parameters
    ----------
    fmu : bytes
        The FMU pythonfmu built.
    workdir : Path
        An empty scratch folder (the compiler's files).
    identifier : str
        The model identifier (the binary's name).

    Returns
    -------
    bytes
        The new FMU: ``binaries/<platform>/<identifier><ext>`` the guard, pythonfmu's binary
        renamed ``<identifier>_pythonfmu<ext>``; every other entry unchanged.

    Raises
    ------
    RuntimeError
        No guard can be built here: no supported platform, no C compiler, or it failed.
    """
    where = guard_platform()
    if where is None:
        raise RuntimeError(
            f"the FMU's checking binary can be built on 64-bit Linux or macOS only (this is "
            f"{sys.platform} {platform.machine()}); pass guard=False (--no-guard) to ship "
            "pythonfmu's binary alone"
        )
    cc = compiler()
    if cc is None:
        raise RuntimeError(
            "the FMU's checking binary needs a C compiler (set CC, or install gcc or clang); "
            "or pass guard=False (--no-guard): bad use then gets fmi2Discard or fmi2Fatal"
        )
    folder, ext = where
    binary = f"binaries/{folder}/{identifier}{ext}"
    with zipfile.ZipFile(io.BytesIO(fmu)) as zf:
        entries = {info.filename: zf.read(info) for info in zf.infolist()}
    if binary not in entries:
        raise RuntimeError(f"pythonfmu built no {binary} for this platform")
    (workdir / "guard_variables.h").write_text(
        variable_table(entries["modelDescription.xml"]), encoding="utf-8"
    )
    out = workdir / f"{identifier}{ext}"
    command = [cc, "-shared", "-fPIC", "-O2", "-std=c99", "-fvisibility=hidden", "-Wall"]
    command += ["-I", str(workdir), "-o", str(out), str(GUARD_SOURCE), "-ldl", "-lm"]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=COMPILE_TIMEOUT, check=False
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise RuntimeError(
            f"the C compiler {cc!r} could not build the FMU's binary: {exc}"
        ) from exc
    if done.returncode != 0 or not out.is_file():
        raise RuntimeError(
            f"the C compiler {cc!r} failed to build the FMU's binary:\n{done.stderr[-2000:]}"
        )
    entries[f"binaries/{folder}/{identifier}{INNER_SUFFIX}{ext}"] = entries.pop(binary)
    entries[binary] = out.read_bytes()
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(entries, key=lambda n: (n != "modelDescription.xml", n)):
            zf.writestr(name, entries[name])
    return buffer.getvalue()
