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
