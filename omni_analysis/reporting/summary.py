"""``summary.json``: its schema, its validator, and strict JSON (no NaN or Infinity)."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["OPTIONAL_KEYS", "SUMMARY_SCHEMA", "strict_json", "validate_summary"]

#: The sections a report can leave out (``--skip``), by their key in ``summary.json``.
OPTIONAL_KEYS = ("stability", "certificates", "closed_loop", "design")

#: Keys every ``summary.json`` holds (type checks in :func:`validate_summary`); the keys of
#: :data:`OPTIONAL_KEYS` may be missing when ``"skipped"`` lists them.
SUMMARY_SCHEMA: dict[str, Any] = {
    "schema": str,
    "parameters": dict,
    "model": dict,
    "cases": {
        "*": {
            "switch_counts": list,
            "sliding_episodes": int,
            "max_position_error": list,
            "rms_position_error": list,
            "max_perturbation_norm": float,
            "max_perturbation_component": list,
            "perturbation_bound": float,
            "switching": dict,
        }
    },
    "switches_per_turn": (dict, type(None)),
    "skipped": list,
    "closed_loop": dict,
    "design": {"wheel_angles": dict, "maps": list, "sensitivity": dict, "effects": dict},
    "paper_statements": list,
    "certificates": {
        "box": dict,
        "modes": dict,
        "average": dict,
        "largest_box_modes": dict,
        "largest_box_average": dict,
        "rate_map": dict,
        "error_bounds": dict,
        "all_verified": bool,
    },
    "stability": {
        "nonrotating_velocity_modes": dict,
        "lqr_heading0_linearisation": dict,
        "rotating_linearisation_grid": dict,
        "all_verified": bool,
        "all_passed": bool,
    },
}


def validate_summary(data: Any, schema: Any = None, path: str = "summary") -> None:
    """Check a ``summary.json`` against :data:`SUMMARY_SCHEMA`; raise ``ValueError`` if not.

    Parameters
    ----------
    data : object
        The loaded JSON.
    schema : object, optional
        Sub-schema (internal recursion).
    path : str
        Location for error messages.

    Returns
    -------
    None
        Raises ``ValueError`` naming the first missing or mistyped key.
    """
    top = schema is None
    schema = SUMMARY_SCHEMA if schema is None else schema
    skipped: set[str] = set()
    if top and isinstance(data, dict):
        listed = data.get("skipped", [])
        if not isinstance(listed, list) or any(k not in OPTIONAL_KEYS for k in listed):
            raise ValueError(f"summary.skipped must list keys among {', '.join(OPTIONAL_KEYS)}")
        skipped = set(listed)
        for k in skipped & set(data):
            raise ValueError(f"summary.{k} is present but listed as skipped")
    if isinstance(schema, dict):
        if not isinstance(data, dict):
            raise ValueError(f"{path} must be an object")
        if "*" in schema:
            if not data:
                raise ValueError(f"{path} must not be empty")
            for k, v in data.items():
                validate_summary(v, schema["*"], f"{path}.{k}")
            return
        for k, sub in schema.items():
            if k in skipped:
                continue
            if k not in data:
                raise ValueError(f"{path}.{k} is missing")
            validate_summary(data[k], sub, f"{path}.{k}")
        return
    types = schema if isinstance(schema, tuple) else (schema,)
    if float in types:
        types = (*types, int)
    if not isinstance(data, types) or (isinstance(data, bool) and bool not in types):
        raise ValueError(f"{path} must be {' or '.join(t.__name__ for t in types)}")


def strict_json(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by ``null`` (strict JSON, RFC 8259).

    In a dict, a key whose value was not finite gets a sibling ``"<key>_reason"`` saying what
    it was (``"inf"``, ``"-inf"``, ``"nan"``), so that nothing is lost silently.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, numbers and strings.

    Returns
    -------
    object
        The same structure, strict-JSON serialisable with ``allow_nan=False``.

    Examples
    --------
    >>> from omni_analysis.reporting import strict_json
    >>> strict_json({"rate": float("nan"), "v": [1.0, float("inf")]})
    {'rate': None, 'rate_reason': 'not finite: nan', 'v': [1.0, None]}
    """
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
                out.setdefault(f"{k}_reason", f"not finite: {v}")
            else:
                out[k] = strict_json(v)
        return out
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _strip_timings(obj: Any) -> Any:
    """Drop wall-clock fields so that the summary is deterministic."""
    if isinstance(obj, dict):
        return {k: _strip_timings(v) for k, v in obj.items() if k != "solve_time"}
    if isinstance(obj, list):
        return [_strip_timings(v) for v in obj]
    return obj
