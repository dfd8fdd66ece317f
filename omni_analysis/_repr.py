"""Short ``repr`` for the result objects: scalars in full, arrays and nested results in brief."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

__all__ = ["short_repr", "shown"]


def shown(value: Any) -> str:
    """``repr(value)`` for an error message, except an integer too long to print or to be a
    float (a file's ``1000...0``), which is described by its length."""
    if isinstance(value, int) and abs(value) > 10**308:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    return repr(value)


_MAX = 300


def _brief(value: Any) -> str:
    if isinstance(value, np.ndarray) and value.ndim == 1 and value.size <= 4:
        return "(" + ", ".join(_brief(v) for v in value.tolist()) + ")"
    if isinstance(value, np.ndarray):
        return f"<array {'x'.join(map(str, value.shape)) or 'scalar'}>"
    if isinstance(value, bool | np.bool_):
        return repr(bool(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if value is None:
        return "None"
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if dataclasses.is_dataclass(value):
        return f"{type(value).__name__}(...)"
    if isinstance(value, tuple | list):
        if len(value) <= 4 and all(isinstance(v, int | float | np.number) for v in value):
            return "(" + ", ".join(_brief(v) for v in value) + ")"
        return f"<{len(value)} items>"
    if isinstance(value, dict):
        return f"<dict of {len(value)}>"
    return f"<{type(value).__name__}>"


def short_repr(self: Any) -> str:
    """``Name(field=value, ...)`` with arrays as shapes and nested results as names.

    Parameters
    ----------
    self : dataclass instance
        The result object.

    Returns
    -------
    str
        At most a few hundred characters, readable at a glance.
    """
    parts = [
        f"{f.name}={_brief(getattr(self, f.name))}" for f in dataclasses.fields(self) if f.repr
    ]
    text = f"{type(self).__name__}({', '.join(parts)})"
    return text if len(text) <= _MAX else text[: _MAX - 5] + " ...)"
