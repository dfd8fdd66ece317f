"""Sphinx configuration of the omni_analysis documentation (build: see CONTRIBUTING.md)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # benchmarks.tables for the benchmark page

import omni_analysis  # noqa: E402

project = "omni_analysis"
author = "omni_analysis developers"
copyright = "omni_analysis developers, BSD 3-Clause"
release = version = omni_analysis.__version__

extensions = [
    "myst_nb",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax shipped with the site: maths render offline too
]

exclude_patterns = ["_build", "**.ipynb_checkpoints", "figures", "_ext", "jupyter_execute"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}

# MyST: $...$ and $$...$$ maths, ::: fences, heading anchors for "docs/model.md §N" links
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# Tutorials and the benchmark page run at build time; a failing cell fails the build
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_timeout = 300
nb_render_markdown_format = "myst"
nb_merge_streams = True

# API reference from the docstrings (numpydoc sections)
autosummary_generate = True
autodoc_default_options = {"members": True, "inherited-members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()  # tests/test_docstrings.py checks the sections

html_theme = "pydata_sphinx_theme"
html_title = "omni_analysis"
html_static_path = ["_static"]
templates_path = ["_templates"]
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
suppress_warnings = ["mystnb.unknown_mime_type"]

# -- the API pages: one per layer, listing the layer's ``__all__`` (nothing kept by hand) ----
LAYERS = [
    ("omni_analysis.model", "What the robot is"),
    ("omni_analysis.simulation", "Simulation"),
    ("omni_analysis.lmi", "LMIs"),
    ("omni_analysis.control", "Control"),
    ("omni_analysis.certify", "Certificates"),
    ("omni_analysis.studies", "Studies"),
    ("omni_analysis.plotting", "Figures"),
    ("omni_analysis.reporting", "Reports"),
    ("omni_analysis.sweep", "Sweeps"),
    ("omni_analysis.fmu", "The robot as an FMU"),
]


def _write_api_pages():
    import importlib

    folder = Path(__file__).resolve().parent / "api"
    folder.mkdir(exist_ok=True)
    index = [
        "API reference",
        "=============",
        "",
        ".. automodule:: omni_analysis",
        "   :no-members:",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
    ]
    for name, title in LAYERS:
        module = importlib.import_module(name)
        names = sorted(n for n in module.__all__ if not n.isupper())
        # each object under the module that defines it (autosummary links by that real name)
        # (relative to the package; an object another layer defines is documented there)
        names = [
            f"{getattr(module, n).__module__.removeprefix(name + '.')}.{n}"
            for n in names
            if getattr(module, n).__module__.startswith(name + ".")
        ]
        head = f"``{name}``: {title}"
        text = [
            head,
            "=" * len(head),
            "",
            f".. automodule:: {name}",
            "   :no-members:",
            "",
            ".. autosummary::",
            "   :toctree: generated",
            "   :nosignatures:",
            "",
        ]
        text += [f"   {n}" for n in names]
        page = folder / f"{name.split('.')[-1]}.rst"
        new = "\n".join(text) + "\n"
        if not page.exists() or page.read_text() != new:
            page.write_text(new)
        index.append(f"   api/{name.split('.')[-1]}")
    index += ["   cli", ""]
    new = "\n".join(index)
    page = Path(__file__).resolve().parent / "api.rst"
    if not page.exists() or page.read_text() != new:
        page.write_text(new)


# written when the configuration loads, before Sphinx looks for source files
_write_api_pages()
