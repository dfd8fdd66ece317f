"""The README's Python examples run as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_blocks_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README should show a runnable example"
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
    out = capsys.readouterr().out
    assert "2.425 363.4 23.93" in out
    assert "True" in out.strip().splitlines()
    assert "switch" in out


def test_ci_runs_the_readme_test_command():
    ci = (README.parent / ".ci" / "run").read_text().strip().splitlines()
    assert ci[-1] in README.read_text()  # the tests, last: pytest's summary closes the log
    setup = {"#!/usr/bin/env bash", "set -euo pipefail", 'cd "$(dirname "$0")/.."'}
    setup.add("python3 -m venv .venv")
    shown = [line for line in ci if line not in setup]
    assert all(line in README.read_text() for line in shown), shown  # nothing the README hides


def test_open_loop_guide_includes_the_committed_report_table():
    """The guide shows the report's summary table by inclusion, never a typed copy."""
    guide = (README.parent / "docs" / "guide" / "open_loop.md").read_text()
    report = (README.parent / "reports" / "open_loop.md").read_text()
    start, end = '"## Summary"', '"Errors are detailed minus"'
    assert f":start-after: {start}" in guide and f":end-before: {end}" in guide
    assert start.strip('"') in report and end.strip('"') in report
    assert (
        report.index(start.strip('"')) < report.index("| quantity |") < report.index(end.strip('"'))
    )


def test_readme_is_a_front_page():
    text = README.read_text()
    assert len(text.splitlines()) <= 200
    for link in ("CITATION.cff", "CONTRIBUTING.md", "CHANGELOG.md", "examples/robot.toml"):
        assert link in text and (README.parent / link).exists(), link


def test_project_cites_its_own_model_document():
    """The package, tests and README cite docs/model.md, never a file outside the project."""
    root = README.parent
    model = (root / "docs" / "model.md").read_text()
    sections = {int(m) for m in re.findall(r"\n## §(\d+) ", model)}
    assert sections == set(range(1, max(sections) + 1)) and max(sections) >= 12
    texts = [README, *sorted((root / "omni_analysis").rglob("*.py"))]
    texts += [
        p for d in ("", "guide", "tutorials") for p in sorted((root / "docs" / d).glob("*.md"))
    ]
    texts += sorted((root / "tests").rglob("*.py")) + sorted((root / "benchmarks").rglob("*.py"))
    outside = ("MODEL" + "_NOTES", "../" + "shared")  # spelled apart: this file is read too
    cited = set()
    for path in texts:
        text = path.read_text()
        assert not any(word in text for word in outside), path
        cited |= {int(m) for m in re.findall(r"docs/model\.md`? §(\d+)", text)}
    assert cited and cited <= sections  # every section cited exists


def test_packaging_ships_types_and_license():
    root = README.parent
    assert (root / "omni_analysis" / "py.typed").exists()
    assert "BSD 3-Clause" in (root / "LICENSE").read_text()
    pyproject = (root / "pyproject.toml").read_text()
    assert 'license = "BSD-3-Clause"' in pyproject and "Typing :: Typed" in pyproject
