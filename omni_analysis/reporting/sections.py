"""The report's sections and the files each writes: one list, read by the writer and its plan.

:func:`report_files` (what a run will write, checked before anything is computed) and the
renderers of :mod:`.build` (what it does write) take every file name from here; the writer
asserts that the two agree.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .summary import OPTIONAL_KEYS

__all__ = [
    "DESIGN_FIGURES",
    "FIGURE_FORMATS",
    "OPEN_LOOP_FIGURES",
    "OPTIONAL_SECTIONS",
    "SECTIONS",
    "Section",
    "animation_file",
    "case_figure",
    "check_formats",
    "closed_loop_figure",
    "closed_loop_slugs",
    "design_figure",
    "figure_variants",
    "report_files",
    "written_sections",
]

#: The reports that ``skip=`` (``--skip``) can leave out, each with its figures and its key of
#: ``summary.json``. The model, open-loop, switching and perturbation reports are always
#: written: every other analysis starts from their simulations.
OPTIONAL_SECTIONS = OPTIONAL_KEYS

#: File-name tags of the open-loop study's figures per case (the paper's Figs. 6-10).
OPEN_LOOP_FIGURES = ("pose", "path", "velocity", "voltages", "contact_radius")
#: File-name tags of the design report's figures.
DESIGN_FIGURES = (
    "distribution",
    "radius",
    "map_ratio_speed",
    "map_rotation_speed",
    "map_spt",
    "sensitivity",
    "drift",
)


def case_figure(case: int | str, tag: str) -> str:
    """``figures/case{case}_{tag}.png``.

    Parameters
    ----------
    case : int or str
        The paper's case.
    tag : str
        What the figure shows.

    Returns
    -------
    str
        The path relative to the report folder.
    """
    return f"figures/case{case}_{tag}.png"


def closed_loop_slugs(cases: Sequence[int]) -> list[str]:
    """File-name tags of the closed-loop study's references: the cases run, and the line.

    Parameters
    ----------
    cases : sequence of int
        The paper's cases run.

    Returns
    -------
    list of str
        ``case1``, ``case2`` (those run) and ``line``.
    """
    return [f"case{c}" for c in cases] + ["line"]


def closed_loop_figure(slug: str, tag: str) -> str:
    """``figures/closed_loop_{slug}_{tag}.png``.

    Parameters
    ----------
    slug : str
        The reference (:func:`closed_loop_slugs`).
    tag : str
        ``"error"`` or ``"radii"``.

    Returns
    -------
    str
        The path relative to the report folder.
    """
    return f"figures/closed_loop_{slug}_{tag}.png"


def design_figure(tag: str) -> str:
    """``figures/design_{tag}.png``.

    Parameters
    ----------
    tag : str
        One of :data:`DESIGN_FIGURES`.

    Returns
    -------
    str
        The path relative to the report folder.
    """
    return f"figures/design_{tag}.png"


@dataclass(frozen=True)
class Section:
    """One report of the folder and its figures.

    Attributes
    ----------
    name : str
        The section's name (an optional one is a name of :data:`OPTIONAL_SECTIONS`).
    optional : bool
        Whether ``skip=`` may leave it out.
    files : callable
        ``files(cases) -> list of str``: the files it writes for these cases.
    """

    name: str
    optional: bool
    files: Callable[[Sequence[int]], list[str]]


def _open_loop(cases: Sequence[int]) -> list[str]:
    figures = [case_figure(c, t) for c in cases for t in OPEN_LOOP_FIGURES]
    return [*figures, *(animation_file(c) for c in cases), "open_loop.md"]


def _switching(cases: Sequence[int]) -> list[str]:
    per_case = [case_figure(c, t) for c in cases for t in ("modes", "dwell")]
    return [*per_case, "figures/switches_per_turn.png", "switching.md"]


def _closed_loop(cases: Sequence[int]) -> list[str]:
    figures = [
        closed_loop_figure(s, t) for s in closed_loop_slugs(cases) for t in ("error", "radii")
    ]
    return [*figures, "closed_loop.md"]


SECTIONS = (
    Section("model", False, lambda cases: ["model.md"]),
    Section("open_loop", False, _open_loop),
    Section("switching", False, _switching),
    Section(
        "perturbation",
        False,
        lambda cases: [case_figure(c, "perturbation") for c in cases] + ["perturbation.md"],
    ),
    Section("stability", True, lambda cases: ["stability.md"]),
    Section(
        "certificates",
        True,
        lambda cases: [
            "figures/contraction_map.png",
            "figures/error_bounds.png",
            "certificates.md",
        ],
    ),
    Section("closed_loop", True, _closed_loop),
    Section(
        "design", True, lambda cases: [design_figure(t) for t in DESIGN_FIGURES] + ["design.md"]
    ),
    Section("index", False, lambda cases: ["README.md", "summary.json"]),
)


def written_sections(skip: Sequence[str]) -> frozenset[str]:
    """The optional sections to write; unknown or repeated names are an error.

    Parameters
    ----------
    skip : sequence of str
        Optional sections to leave out.

    Returns
    -------
    frozenset of str
        The optional sections that are written.
    """
    if isinstance(skip, str):
        raise ValueError(f"skip must be a sequence of section names; got the string {skip!r}")
    skip = list(skip)
    unknown = [s for s in skip if s not in OPTIONAL_SECTIONS]
    if unknown or len(set(skip)) != len(skip):
        raise ValueError(
            f"skip must name distinct sections among {', '.join(OPTIONAL_SECTIONS)}; got {skip}"
        )
    return frozenset(OPTIONAL_SECTIONS) - frozenset(skip)


#: The figure formats a report writes (``formats=``, ``--format``); the first is linked.
FIGURE_FORMATS = ("png", "svg")


def check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    """Distinct figure formats among :data:`FIGURE_FORMATS`, as a tuple.

    Parameters
    ----------
    formats : sequence of str
        The formats asked for.

    Returns
    -------
    tuple of str
        The same, checked.
    """
    if isinstance(formats, str):
        formats = [f.strip() for f in formats.split(",")]
    formats = tuple(formats)
    if not formats or len(set(formats)) != len(formats) or set(formats) - set(FIGURE_FORMATS):
        raise ValueError(
            f"formats must be distinct names among {', '.join(FIGURE_FORMATS)}; got {list(formats)}"
        )
    return formats


def figure_variants(rel: str, formats: Sequence[str]) -> list[str]:
    """The files of one figure, ``figures/x.png`` as each format.

    Parameters
    ----------
    rel : str
        The figure's path with the ``.png`` suffix.
    formats : sequence of str
        The formats written.

    Returns
    -------
    list of str
        One path per format.
    """
    stem = rel.removesuffix(".png")
    return [f"{stem}.{fmt}" for fmt in formats]


def animation_file(case: int | str) -> str:
    """``figures/case{case}_animation.gif``: the switching robot of one case.

    Parameters
    ----------
    case : int or str
        The paper's case.

    Returns
    -------
    str
        The path relative to the report folder.
    """
    return f"figures/case{case}_animation.gif"


def report_files(
    cases: Sequence[int], skip: Sequence[str] = (), formats: Sequence[str] = ("png",)
) -> list[str]:
    """The files :func:`~omni_analysis.reporting.write_reports` writes, relative to the folder.

    Parameters
    ----------
    cases : sequence of int
        The paper's cases to run.
    skip : sequence of str
        Optional sections left out (names from :data:`OPTIONAL_SECTIONS`).
    formats : sequence of str
        Figure formats among :data:`FIGURE_FORMATS`.

    Returns
    -------
    list of str
        Relative paths (Markdown, figures, ``summary.json``), section by section.

    Examples
    --------
    >>> from omni_analysis.reporting import report_files
    >>> "switching.md" in report_files((1, 2)), "design.md" in report_files((1,), skip=["design"])
    (True, False)
    """
    keep = written_sections(skip)
    formats = check_formats(formats)
    files = [f for s in SECTIONS if not s.optional or s.name in keep for f in s.files(cases)]
    return [v for f in files for v in (figure_variants(f, formats) if f.endswith(".png") else [f])]
