"""The documentation's code runs as written and its numbers come from stored results."""

import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GUIDES = sorted((ROOT / "docs" / "guide").glob("*.md"))


@pytest.mark.parametrize("page", GUIDES, ids=lambda p: p.stem)
def test_guide_python_blocks_run(page, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a guide that writes a file writes it here
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S)
    namespace: dict = {"__name__": "__main__"}  # as a script runs them
    for code in blocks:  # one namespace per page: later blocks may use earlier names
        exec(compile(code, str(page), "exec"), namespace)
    capsys.readouterr()


def test_the_sweep_guides_example_runs_as_a_script_under_spawn(tmp_path):
    """Worker processes started by spawning (macOS, Windows, Linux from Python 3.14) import
    the script again: the example's __main__ guard keeps it working there."""
    import subprocess

    page = (ROOT / "docs" / "guide" / "sweeps.md").read_text(encoding="utf-8")
    code = re.findall(r"```python\n(.*?)```", page, flags=re.S)[0]
    code = code.replace('"count": 20', '"count": 2')  # the same script, fewer tasks
    spawn = 'import multiprocessing\n\nmultiprocessing.set_start_method("spawn", force=True)\n'
    script = tmp_path / "sweep_example.py"
    script.write_text(spawn + code, encoding="utf-8")
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "'ok': 4" in done.stdout


def test_every_guide_and_tutorial_is_in_the_site():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    pages = GUIDES + sorted((ROOT / "docs" / "tutorials").glob("*.md"))
    for page in pages:
        assert f"{page.parent.name}/{page.stem}" in index, page


def test_benchmark_tables_quote_the_stored_results():
    sys.path.insert(0, str(ROOT))
    from benchmarks import tables

    for name, table in tables.TABLES.items():
        text = table()
        assert text.count("\n|") >= 2, name  # a table with rows
    # a ratio on the page is the ratio of the stored times (computed here independently)
    rows = {
        r["method"]: r["time"]
        for r in json.loads((tables.RESULTS / "closed_loop.json").read_text())
    }
    chained = rows["chaining simulate per sample (3,000 calls)"]
    sampled = rows["simulate, 100 Hz controller in the loop"]
    assert f"{chained / sampled:.1f}×" in tables.closed_loop()
    stored = json.loads((tables.RESULTS / "compiled_core.json").read_text())
    assert f"{stored['first_call']['compile_s']:.0f} s" in tables.compiled_core()


def test_docs_quote_no_typed_benchmark_figures():
    """Speed figures live on the generated benchmark page only."""
    pattern = re.compile(r"\d+(\.\d+)?× (faster|slower)|faster than [^.]*\d+(\.\d+)?×")
    for page in [ROOT / "README.md", *GUIDES, *sorted((ROOT / "docs" / "tutorials").glob("*.md"))]:
        assert not pattern.search(page.read_text(encoding="utf-8")), page


def test_every_dotted_name_the_docs_cite_exists():
    """``omni_analysis.x.y`` in docstrings, guides and the README names a real object."""
    import importlib

    pattern = re.compile(r"\bomni_analysis(?:\.[A-Za-z_]\w*)+(?![\w/.])")  # not a schema
    texts = [ROOT / "README.md", *GUIDES, *sorted((ROOT / "docs" / "tutorials").glob("*.md"))]
    texts += sorted((ROOT / "omni_analysis").rglob("*.py"))
    missing = set()
    for path in texts:
        for name in set(pattern.findall(path.read_text(encoding="utf-8"))):
            parts = name.split(".")
            for k in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
                try:
                    obj = importlib.import_module(".".join(parts[:k]))
                except ImportError:
                    continue
                try:
                    for attr in parts[k:]:
                        obj = getattr(obj, attr)
                except AttributeError:
                    missing.add(f"{path.name}: {name}")
                break
    assert not missing, sorted(missing)


def test_the_design_guide_states_the_design_sizes_the_report_uses():
    from omni_analysis.reporting.analyses import DESIGN_SIZES

    text = (ROOT / "docs" / "guide" / "design.md").read_text(encoding="utf-8")
    rows = {"report": "| the report (default) |", "full": "| `--design-full` |"}
    for name, start in rows.items():
        (line,) = [line for line in text.splitlines() if line.startswith(start)]
        s = DESIGN_SIZES[name]
        for fact in (
            f"{s.wheel_angle_draws:,}",
            f"{s.map_size} x {s.map_size}",
            f"| {s.map_draws:,} |",
            f"from {s.sobol_samples:,}",
            f"{s.sobol_max:,}",
        ):
            assert fact in line, (name, fact)
