"""The package's folders are its layers: every import points down, no cycles, no private reach.

The imports are parsed from the source (every ``import`` and ``from ... import`` anywhere in a
module, including those inside functions), so the test needs no list kept by hand beyond the
order of the layers, which is the architecture itself (CONTRIBUTING.md).
"""

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "omni_analysis"

#: Layer of each top-level package or module; a module may import its own package or a lower
#: layer. Packages of one layer (``simulation`` and ``lmi``; ``reporting`` and ``sweep``) are
#: independent of each other.
LAYERS = {
    "_lazy": 0,
    "_files": 0,
    "_repr": 0,
    "_plotting": 0,
    "_version": 0,
    "_parallel": 0,
    "model": 1,
    "simulation": 2,
    "lmi": 2,
    "control": 3,
    "certify": 4,
    "studies": 5,
    "plotting": 6,
    "reporting": 7,
    "sweep": 7,
    "fmu": 7,
    "cli": 8,
    "__init__": 9,
    "__main__": 9,
}


def _module_name(path: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    is_package = parts[-1] == "__init__"
    if is_package and len(parts) > 2:
        parts = parts[:-1]
    return ".".join(parts), is_package


@functools.cache
def _imports(path: Path, source: str | None = None) -> list[tuple[int, str, str]]:
    """``(line, imported module, imported name or "")`` of every omni_analysis import."""
    name, is_package = _module_name(path)
    source = path.read_text() if source is None else source
    package = name.split(".") if is_package else name.split(".")[:-1]
    if name == "omni_analysis.__init__":
        package = ["omni_analysis"]
    found = []
    for node in ast.walk(ast.parse(source, str(path))):
        if isinstance(node, ast.Import):
            found += [
                (node.lineno, a.name, "")
                for a in node.names
                if a.name.split(".")[0] == "omni_analysis"
            ]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] == "omni_analysis":
                found += [(node.lineno, module, a.name) for a in node.names]
    return found


def _top(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


MODULES = sorted(ROOT.rglob("*.py"))


def test_every_module_has_a_layer():
    tops = {_top(_module_name(p)[0]) for p in MODULES}
    assert tops <= set(LAYERS), f"give these a layer: {sorted(tops - set(LAYERS))}"


def _upward(path: Path, source: str | None = None) -> list[str]:
    me = _top(_module_name(path)[0])
    found = []
    for line, module, _ in _imports(path, source):
        other = _top(module if module != "omni_analysis" else "omni_analysis.__init__")
        if other == me or (other == "__init__" and me == "cli"):
            continue  # the command line may use the public surface
        if LAYERS[other] >= LAYERS[me]:
            found.append(
                f"{path.relative_to(ROOT)}:{line} imports {module} "
                f"(layer {other}, {LAYERS[other]}) from layer {me} ({LAYERS[me]})"
            )
    return found


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_point_down(path):
    assert _upward(path) == []


def _is_private(module: str, name: str) -> bool:
    parts = module.split(".")[1:] + ([name] if name else [])
    return any(p.startswith("_") and not p.startswith("__") for p in parts)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_names_across_packages(path):
    me = _top(_module_name(path)[0])
    for line, module, name in _imports(path):
        other = _top(module)
        if other == me or LAYERS.get(other) == 0 or other == "__init__":  # shared infrastructure
            continue
        assert not _is_private(module, name), (
            f"{path.relative_to(ROOT)}:{line} reaches into {module}.{name} of another package"
        )


def test_no_import_cycles():
    graph: dict[str, set[str]] = {}
    names = {_module_name(p)[0].removesuffix(".__init__"): p for p in MODULES}
    for mod, path in names.items():
        deps = set()
        for _, module, name in _imports(path):
            target = f"{module}.{name}" if f"{module}.{name}" in names else module
            if target in names and target != mod and not mod.startswith(target + "."):
                deps.add(target)
        graph[mod] = {d for d in deps if not d.startswith(mod + ".")}
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = [*trail[trail.index(nxt) :], nxt] if nxt in trail else [node, nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt, [*trail, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])


@pytest.mark.parametrize(
    ("where", "source", "caught"),
    [
        ("model/dynamics.py", "from ..control.tracking import computed_torque\n", True),
        ("model/dynamics.py", "def f():\n    from omni_analysis.studies import design\n", True),
        ("simulation/driver.py", "from ..lmi import common_lyapunov\n", True),  # a sibling
        ("studies/design.py", "from ..plotting import _style\n", True),
        ("studies/design.py", "from ..simulation import simulate\n", False),
        ("model/dynamics.py", "from .contact import contact_radius\n", False),
    ],
)
def test_the_checker_sees_an_upward_import(where, source, caught):
    """The parser resolves relative and function-level imports against the module's place."""
    assert bool(_upward(ROOT / where, source)) == caught


def test_no_package_exports_a_name_of_its_own_submodule():
    """``from omni_analysis.certify import cascade_estimate`` must give the function whichever
    submodules were imported before (an import binds the submodule on its package)."""
    import importlib
    import pkgutil

    import omni_analysis

    for info in pkgutil.walk_packages(omni_analysis.__path__, "omni_analysis."):
        if info.ispkg:
            package = importlib.import_module(info.name)
            submodules = {s.name for s in pkgutil.iter_modules(package.__path__)}
            assert not submodules & set(getattr(package, "__all__", ())), info.name
