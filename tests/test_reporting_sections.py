"""The report's sections: every file a run writes comes from one list."""

from omni_analysis.reporting import OPTIONAL_SECTIONS, SECTIONS, report_files
from omni_analysis.reporting.open_loop_md import FIGURES
from omni_analysis.reporting.sections import OPEN_LOOP_FIGURES


def test_the_sections_list_every_file_of_the_committed_report():
    from pathlib import Path

    committed = Path(__file__).resolve().parent.parent / "reports"
    on_disk = {
        str(p.relative_to(committed))
        for p in committed.rglob("*")
        if p.is_file() and not p.name.startswith(".")
    }
    assert set(report_files((1, 2))) == on_disk


def test_optional_sections_are_the_skippable_ones():
    assert {s.name for s in SECTIONS if s.optional} == set(OPTIONAL_SECTIONS)
    assert set(FIGURES) == set(OPEN_LOOP_FIGURES)  # each tag has a title and a plot


def test_skipping_a_section_drops_exactly_its_files():
    full = report_files((1, 2))
    for section in SECTIONS:
        if section.optional:
            rest = report_files((1, 2), skip=[section.name])
            assert sorted(set(full) - set(rest)) == sorted(section.files((1, 2)))
