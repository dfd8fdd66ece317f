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
    ci = (README.parent / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert ci in README.read_text()


def test_readme_open_loop_table_is_the_committed_report():
    report = (README.parent / "reports" / "open_loop.md").read_text()
    start = report.index("| quantity |")
    table = report[start : report.index("\n\n", start)]
    assert table in README.read_text(), "refresh the README table from reports/open_loop.md"


def test_project_cites_its_own_model_document():
    """The package, tests and README cite docs/model.md, never a file outside the project."""
    root = README.parent
    model = (root / "docs" / "model.md").read_text()
    sections = {int(m) for m in re.findall(r"\n## §(\d+) ", model)}
    assert sections == set(range(1, max(sections) + 1)) and max(sections) >= 12
    texts = [README, *sorted((root / "omni_analysis").rglob("*.py"))]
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
