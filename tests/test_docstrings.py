"""Every public function documents every argument (as python-control's docstrings test does)."""

import importlib
import inspect
import re

import pytest

import omni_analysis

MODULES = [
    importlib.import_module(f"omni_analysis.{name}")
    for name in (
        "cli",
        "closedloop",
        "contact",
        "dwell",
        "dynamics",
        "linearization",
        "lmi",
        "openloop",
        "parameters",
        "perturbation",
        "plotting",
        "references",
        "reporting",
        "simulation",
        "stability",
        "switching",
        "systems",
        "tracking",
    )
]
PUBLIC = [getattr(omni_analysis, n) for n in omni_analysis.__all__]
PUBLIC += [getattr(m, n) for m in MODULES for n in m.__all__]


def _callables():
    for obj in PUBLIC:
        if inspect.isfunction(obj):
            yield obj.__qualname__, obj, obj
        elif inspect.isclass(obj) and not issubclass(obj, Exception):
            yield obj.__qualname__, obj, obj


@pytest.mark.parametrize(
    ("name", "obj", "doc_of"), list(_callables()), ids=lambda x: x if isinstance(x, str) else ""
)
def test_documented(name, obj, doc_of):
    doc = inspect.getdoc(doc_of) or ""
    assert doc.strip(), f"{name} has no docstring"
    if inspect.isclass(obj):
        return
    for pname, par in inspect.signature(obj).parameters.items():
        if par.kind in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
            continue
        pattern = rf"^(\w+, )*{pname}(, \w+)* :"
        assert re.search(pattern, doc, flags=re.M), f"{name}: argument {pname!r} is not documented"
    assert re.search(r"^Returns\n-------$", doc, flags=re.M), f"{name} has no Returns section"
