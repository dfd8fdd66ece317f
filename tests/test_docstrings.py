"""Every public object documents itself in numpydoc form, checked with numpydoc's own parser.

The test walks every public module of the package (no hand-kept list): each function, class and
public method named in a module's ``__all__`` and defined there. A function's Parameters must
name its arguments in the order of its signature, and it has a Returns section unless it
returns None; a class documents its constructor's arguments under Parameters or Attributes.
The main entry points carry an Examples section (run by ``--doctest-modules``), and so do at
least 40 % of the public functions.
"""

import functools
import importlib
import inspect
import pkgutil
import warnings

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

import omni_analysis


def _public_modules():
    yield omni_analysis
    for info in pkgutil.walk_packages(omni_analysis.__path__, "omni_analysis."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            yield importlib.import_module(info.name)


MODULES = list(_public_modules())


def _objects():
    seen = set()
    for module in MODULES:
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if obj.__module__ != module.__name__ and module is not omni_analysis:
                continue  # documented where it is defined
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            yield f"{obj.__module__}.{obj.__qualname__}", obj
            if inspect.isclass(obj) and not issubclass(obj, BaseException):
                for attr, member in vars(obj).items():
                    if attr.startswith("_") or not inspect.isfunction(member):
                        continue
                    yield f"{obj.__module__}.{obj.__qualname__}.{attr}", member


OBJECTS = list(_objects())
FUNCTIONS = [(n, o) for n, o in OBJECTS if inspect.isfunction(o) and "." not in o.__qualname__]

#: The entry points a user starts from: each shows itself in a runnable example.
ENTRY_POINTS = {
    "RobotParameters",
    "simulate",
    "held_input",
    "read_log",
    "identify",
    "validate",
    "excitation",
    "mode_system",
    "average_system",
    "switched_system",
    "computed_torque",
    "cascade_tracking",
    "common_lyapunov",
    "max_common_decay_rate",
    "contraction_certificate",
    "synthesize_velocity_feedback",
    "stability_checks",
    "open_loop_study",
    "closed_loop_study",
    "switching_study",
    "perturbation_bound",
    "wheel_angle_study",
    "write_reports",
    "run_sweep",
}


@functools.cache
def _doc(obj):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpydoc warns about unknown sections: fail on them
        return ClassDoc(obj) if inspect.isclass(obj) else FunctionDoc(obj)


def _arguments(func):
    names = []
    for p in inspect.signature(func).parameters.values():
        if p.name in ("self", "cls"):
            continue
        prefix = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "")
        names.append(prefix + p.name)
    return names


def _documented(section):
    names = []
    for item in section:
        names += [n.strip() for n in item.name.split(",")]
    return names


@pytest.mark.parametrize(("name", "obj"), OBJECTS, ids=[n for n, _ in OBJECTS])
def test_documented(name, obj):
    doc = _doc(obj)
    assert doc["Summary"], f"{name} has no summary line"
    if inspect.isclass(obj):
        if issubclass(obj, BaseException) or "__init__" not in vars(obj):
            fields = getattr(obj, "__dataclass_fields__", {})
            expected = [f for f, v in fields.items() if v.init and not f.startswith("_")]
        else:
            expected = _arguments(obj.__init__)
        expected = [a for a in expected if not a.lstrip("*").startswith("_")]
        described = _documented(doc["Parameters"]) + _documented(doc["Attributes"])
        missing = [a for a in expected if a.lstrip("*") not in {d.lstrip("*") for d in described}]
        assert not missing, f"{name}: constructor arguments {missing} are not documented"
        return
    documented = _documented(doc["Parameters"])
    assert documented == _arguments(obj), (
        f"{name}: Parameters {documented} do not match the signature {_arguments(obj)}"
    )
    returns_none = inspect.signature(obj).return_annotation in (None, "None")
    if not returns_none and not isinstance(inspect.getattr_static(obj, "__wrapped__", 0), property):
        assert doc["Returns"] or doc["Yields"], f"{name} has no Returns section"


@pytest.mark.parametrize("entry", sorted(ENTRY_POINTS))
def test_entry_points_have_examples(entry):
    found = [o for n, o in OBJECTS if n.rsplit(".", 1)[-1] == entry]
    assert found, f"{entry} is not a public object"
    assert _doc(found[0])["Examples"], f"{entry} has no Examples section"


def test_most_public_functions_have_examples():
    with_examples = [n for n, o in FUNCTIONS if _doc(o)["Examples"]]
    share = len(with_examples) / len(FUNCTIONS)
    assert share >= 0.40, f"{len(with_examples)} of {len(FUNCTIONS)} public functions ({share:.0%})"


def test_the_checker_catches_a_missing_parameter():
    def f(a, b):
        """Add.

        Parameters
        ----------
        a : int
            One.

        Returns
        -------
        int
            The sum.
        """
        return a + b

    with pytest.raises(AssertionError, match="do not match the signature"):
        test_documented("f", f)
