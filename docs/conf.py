"""Sphinx configuration of the fmu_switch documentation site (``make docs``).

Markdown pages (MyST), the notebooks of ``notebooks/`` and the reproduction
page executed by myst-nb on every build, the command-line reference from the
argparse parser (sphinx-argparse), the API reference from the numpydoc
docstrings (autosummary over every public module). Built with ``-W``: every
warning (a broken cross-reference, an undocumented parameter, a failing
notebook cell, a dangling internal link) fails the build.
"""

import importlib
import inspect
import os
import pkgutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

import fmu_switch  # noqa: E402

project = "fmu_switch"
author = "fmu_switch authors"
copyright = "the fmu_switch authors"
release = version = fmu_switch.__version__

html_theme = "furo"
html_title = f"fmu_switch {release}"

extensions = [
    "myst_nb",                    # Markdown (myst-parser) + executed notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinxarg.ext",              # sphinx-argparse: the CLI reference from build_parser()
    "fmu_switch_docs",            # docs/_ext: API member lists, internal link check
]

root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "figures", "notebooks/.ipynb_checkpoints", "**/.ipynb_checkpoints"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

# -- cross-references: every internal one must resolve -------------------------
nitpicky = True
# what the package refers to outside itself (no intersphinx: the build is offline)
nitpick_ignore_regex = [
    (r"py:.*", r"(.*\.)?_[A-Za-z0-9]\w*"),       # private helpers have no page
    (r"py:.*", r"(numpy|np|pandas|pd|matplotlib|scipy|control|fmpy|dask|distributed|pyarrow|"
               r"pythonfmu|pytest|_pytest|sqlite3|pathlib|os|argparse|typing|collections|"
               r"concurrent|contextlib|ctypes|threading|dataclasses|enum|types|builtins|tomllib|tomli)(\..*)?"),
    (r"py:class", r"(Path|DataFrame|Figure|Axes|StateSpace|ndarray|Callable|Iterable|Iterator|"
                  r"Sequence|Mapping|Any|Exception|ValueError|TypeError|RuntimeError|"
                  r"UserWarning|Warning|OSError|KeyError|str|int|float|bool|dict|list|tuple|object)"),
]

# -- MyST ------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3          # [text](page.md#a-heading) links are checked

# -- myst-nb: notebooks run on every build -----------------------------------------
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_timeout = 600
nb_execution_in_temp = True       # the notebooks write nothing into the source tree
nb_merge_streams = True

# -- autodoc / autosummary / numpydoc ------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autosummary_ignore_module_all = True   # submodules listed; members from api_members below
autodoc_typehints = "none"        # numpydoc's Parameters give the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = {"PR01"}      # every parameter documented
# a dataclass (or an exception) documents its constructor's arguments as Attributes
numpydoc_validation_overrides = {"PR01": [r"\nAttributes\n----------\n"]}


def _public_modules():
    names = [m.name for m in pkgutil.walk_packages(fmu_switch.__path__, "fmu_switch.")]
    return ["fmu_switch"] + sorted(n for n in names
                                   if not any(part.startswith("_") for part in n.split(".")))


def _api_members():
    """For each public module, the names it documents (``__all__``, defined there).

    A re-exported object is documented once, in the module that defines it; the
    packages list their re-exports as a table linking there.
    """
    modules = {name: importlib.import_module(name) for name in _public_modules()}
    own = {}
    for modname, mod in modules.items():
        groups = {"functions": [], "classes": [], "exceptions": [], "data": [], "reexports": [],
                  # direct submodules, also one that a re-exported function shadows
                  # in the package namespace (fmu_switch.stability.design)
                  "submodules": [m for m in modules if m.rpartition(".")[0] == modname]}
        source = inspect.getsource(mod) if modname != "fmu_switch" else ""
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.ismodule(obj):
                continue
            home = getattr(obj, "__module__", None) if callable(obj) else None
            if callable(obj) and home != modname:
                if home in modules:
                    groups["reexports"].append(f"{home}.{obj.__qualname__}")
                continue
            if inspect.isclass(obj) and issubclass(obj, BaseException):
                groups["exceptions"].append(name)
            elif inspect.isclass(obj):
                groups["classes"].append(name)
            elif callable(obj):
                groups["functions"].append(name)
            elif f"\n{name} =" in source or f"\n{name}:" in source:
                groups["data"].append(name)
        groups["shadowed"] = []
        own[modname] = groups
    for modname, mod in modules.items():
        parent, _, last = modname.rpartition(".")
        if parent in modules and getattr(modules[parent], last, mod) is not mod:
            own[parent]["shadowed"].append(modname)
    return own


def _documented_elsewhere():
    """Classes whose constructor arguments are documented, but not as Parameters.

    A dataclass documents its fields with ``#:`` comments (autodoc shows them
    as attributes) or in an Attributes section; an Enum's signature is not a
    constructor to document. Such a class is exempt from PR01 only when every
    argument really is documented; one undocumented field keeps the warning.
    """
    import dataclasses
    import enum

    from sphinx.pycode import ModuleAnalyzer

    exempt = []
    for modname, groups in autosummary_context["api_members"].items():
        mod = importlib.import_module(modname)
        attr_docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
        for name in groups["classes"] + groups["exceptions"]:
            cls = getattr(mod, name)
            if issubclass(cls, enum.Enum):
                exempt.append(f"{modname}.{name}")
            elif dataclasses.is_dataclass(cls):
                fields = [f.name for f in dataclasses.fields(cls) if f.init]
                doc = inspect.getdoc(cls) or ""
                if all((name, f) in attr_docs or f"\n{f} :" in doc for f in fields):
                    exempt.append(f"{modname}.{name}")
    return exempt


autosummary_context = {"api_members": _api_members()}
numpydoc_validation_exclude = {rf"^{name.replace('.', '[.]')}$" for name in _documented_elsewhere()}
# PR01 holds for functions and classes, as in tests/test_docs.py; methods are
# not checked yet (several document their arguments in prose)
numpydoc_validation_exclude |= {rf"^{mod.replace('.', '[.]')}[.]{cls}[.][^.]+$"
                                for mod, groups in autosummary_context["api_members"].items()
                                for cls in groups["classes"] + groups["exceptions"]}
