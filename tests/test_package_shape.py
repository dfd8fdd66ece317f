"""The package's shape: no function of 100 lines or more outside the compiled kernels."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "omni_analysis"
KERNELS = ROOT / "simulation" / "_compiled"
LIMIT = 100


def test_functions_are_shorter_than_the_limit():
    long = []
    for path in sorted(ROOT.rglob("*.py")):
        if path.parent == KERNELS and path.name != "bridge.py":
            continue  # numba kernels: one loop each, kept whole for the compiler
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = node.end_lineno - node.lineno + 1
                if length >= LIMIT:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({length})")
    assert not long, long
