"""The one Markdown table helper of every report (and of the benchmark page)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

__all__ = ["markdown_table", "quantity_table"]


def markdown_table(
    header: Sequence[str], rows: Iterable[Sequence[object]], align: str | None = None
) -> list[str]:
    """A GitHub-flavoured Markdown table, as lines.

    Parameters
    ----------
    header : sequence of str
        Column titles.
    rows : iterable of sequences
        The cells of each row, already formatted (``str()`` is applied to each).
    align : str, optional
        One letter per column, ``"l"`` (left, ``---``) or ``"r"`` (right, ``---:``); default
        the first column left and the others right, as numbers are.

    Returns
    -------
    list of str
        The header line, the alignment line and one line per row.

    Examples
    --------
    >>> from omni_analysis.reporting import markdown_table
    >>> print("\\n".join(markdown_table(["mode", "L1 [m]"], [[1, "0.2"], [2, "0.3"]])))
    | mode | L1 [m] |
    |---|---:|
    | 1 | 0.2 |
    | 2 | 0.3 |
    """
    n = len(header)
    align = align if align is not None else "l" + "r" * (n - 1)
    if len(align) != n or set(align) - {"l", "r"}:
        raise ValueError(f"align must give 'l' or 'r' for each of the {n} columns; got {align!r}")
    lines = [
        "| " + " | ".join(header) + " |",
        "|" + "".join("---|" if a == "l" else "---:|" for a in align),
    ]
    for k, row in enumerate(rows):
        cells = [str(c) for c in row]
        if len(cells) != n:
            raise ValueError(f"row {k} has {len(cells)} cells; the header has {n}")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def quantity_table(
    names: Sequence[str],
    items: Sequence[Any],
    rows: Iterable[tuple[str, Callable[[Any], str]]],
) -> list[str]:
    """A table of quantities (rows) for several cases (columns), as lines.

    Parameters
    ----------
    names : sequence of str
        Column title of each item.
    items : sequence
        The items, one per column (studies, case keys, ...).
    rows : iterable of (str, callable)
        Each row's label and ``fn(item) -> str``, its formatted cell for one item.

    Returns
    -------
    list of str
        :func:`markdown_table` lines with a ``quantity`` column.

    Examples
    --------
    >>> from omni_analysis.reporting.tables import quantity_table
    >>> rows = [("double", lambda x: str(2 * x)), ("square", lambda x: str(x * x))]
    >>> print("\\n".join(quantity_table(["a", "b"], [2, 3], rows)))
    | quantity | a | b |
    |---|---:|---:|
    | double | 4 | 6 |
    | square | 4 | 9 |
    """
    return markdown_table(
        ["quantity", *names], [[label, *(fn(x) for x in items)] for label, fn in rows]
    )
