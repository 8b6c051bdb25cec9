"""The documentation site builds with no warning and shows what it claims.

``make docs`` runs the same build: Sphinx with ``-W`` (a broken
cross-reference, an undocumented parameter, a failing notebook cell or a
dangling internal link fails it). Here it is built once into a temporary
folder, and the HTML is checked: every public name of ``fmu_switch`` has an
entry in the API reference, the CLI page names every sub-command of the
parser, every plot cell of the notebooks shows an image, and the claims table
of the reproduction page has one row per row of the ``claims.csv`` that this
very build wrote.
"""

from __future__ import annotations

import argparse
from html import escape as html_escape
import inspect
import io
import re
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

pytest.importorskip("sphinx")
pytest.importorskip("myst_nb")
pytest.importorskip("numpydoc")
pytest.importorskip("sphinxarg")

pytestmark = [pytest.mark.slow,
              # Sphinx's deprecation notices about its extensions' internals (myst-parser)
              pytest.mark.filterwarnings("ignore:.*is deprecated. Check CHANGES for Sphinx API")]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    from sphinx.cmd.build import build_main

    out = tmp_path_factory.mktemp("docs")
    html, doctrees, warnings = out / "html", out / "doctrees", out / "warnings.txt"
    log = io.StringIO()
    with redirect_stdout(log), redirect_stderr(log):
        status = build_main(["-E", "-W", "--keep-going", "-q", "-b", "html", "-d", str(doctrees),
                             "-w", str(warnings), str(DOCS), str(html)])
    text = warnings.read_text() if warnings.exists() else ""
    assert status == 0, f"sphinx exited with {status}:\n{text}\n{log.getvalue()[-4000:]}"
    assert text.strip() == "", f"warnings:\n{text}"
    return html


def _page(site: Path, name: str) -> str:
    path = site / name
    assert path.is_file(), f"{name} missing from the site"
    return path.read_text(encoding="utf-8")


def test_index_and_pages(site):
    index = _page(site, "index.html")
    for page in ("getting_started", "reproduction", "models", "analysis", "cosimulation", "modelica",
                 "sweeps", "own_tools", "pytest_plugin", "hardening", "cli", "api",
                 "notebooks/paper_figures", "notebooks/wrist_design"):
        assert f'href="{page}.html"' in index, f"index does not link {page}"
        _page(site, f"{page}.html")


def test_every_public_name_has_an_api_entry(site):
    import fmu_switch

    ids = set()
    for page in (site / "api").glob("*.html"):
        ids |= set(re.findall(r'<dt class="sig[^"]*" id="([^"]+)"', page.read_text(encoding="utf-8")))
    missing = []
    for name in fmu_switch.__all__:
        obj = getattr(fmu_switch, name)
        if not callable(obj):
            continue
        canonical = f"{obj.__module__}.{obj.__qualname__}"
        if canonical not in ids:
            missing.append(f"{name} ({canonical})")
    assert not missing, f"no API entry for: {', '.join(missing)}"
    # the top-level page links each of them
    top = _page(site, "api/fmu_switch.html")
    for name in fmu_switch.__all__:
        obj = getattr(fmu_switch, name)
        if callable(obj):
            assert f"#{obj.__module__}.{obj.__qualname__}" in top, f"fmu_switch page does not link {name}"


def test_every_module_function_has_an_api_entry(site):
    """Beyond the top level: every callable in every public module's __all__."""
    import importlib
    import pkgutil

    import fmu_switch

    ids = set()
    for page in (site / "api").glob("*.html"):
        ids |= set(re.findall(r'id="(fmu_switch\.[^"]+)"', page.read_text(encoding="utf-8")))
    missing = []
    for info in pkgutil.walk_packages(fmu_switch.__path__, "fmu_switch."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if callable(obj) and not inspect.ismodule(obj):
                canonical = f"{obj.__module__}.{obj.__qualname__}"
                if canonical not in ids:
                    missing.append(canonical)
    assert not missing, f"no API entry for: {', '.join(sorted(set(missing)))}"


def test_cli_page_names_every_subcommand(site):
    from fmu_switch.cli import build_parser

    cli = _page(site, "cli.html")
    parser = build_parser()
    commands = [name for action in parser._actions if isinstance(action, argparse._SubParsersAction)
                for name in action.choices]
    assert len(commands) >= 10
    for name in commands:
        assert re.search(rf"<h3>{re.escape(name)}<a ", cli), f"CLI page has no section for {name}"
    for option in ("--rate", "--vary", "--out", "--map", "--interface"):
        assert option in cli


def test_notebook_pages_show_every_figure(site):
    sys.path.insert(0, str(ROOT / "tests"))
    from test_notebooks import DRAWS, NOTEBOOKS

    import nbformat

    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        plot_cells = [c for c in nb.cells if c.cell_type == "code" and DRAWS.search(c.source)]
        html = _page(site, f"notebooks/{path.stem}.html")
        # myst-nb renders each code cell as one div; its outputs follow the source
        cells = re.split(r'<div class="cell docutils container"', html)[1:]
        code_cells = [c for c in nb.cells if c.cell_type == "code"]
        assert len(cells) == len(code_cells), path.name
        drawing = [html_cell for html_cell, cell in zip(cells, code_cells) if DRAWS.search(cell.source)]
        assert len(drawing) == len(plot_cells) > 0
        for cell in drawing:
            imgs = re.findall(r'<img[^>]+src="([^"]+)"', cell)
            assert len(imgs) == 1, f"{path.name}: a plot cell shows {len(imgs)} images"
            assert (site / "notebooks" / imgs[0]).resolve().is_file()


def test_reproduction_page_is_this_builds_run(site):
    import pandas as pd

    html = _page(site, "reproduction.html")
    claims_csv = site / "reproduction" / "claims.csv"
    assert claims_csv.is_file(), "the build did not run the reproduction into its output folder"
    claims = pd.read_csv(claims_csv)
    table = re.search(r'<table[^>]*id="claims".*?</table>', html, re.S)
    assert table, "no claims table"
    rows = re.findall(r"<tr>", table.group(0).split("<tbody>", 1)[1])
    assert len(rows) == len(claims) >= 15
    for claim in claims["claim"]:
        assert html_escape(claim) in table.group(0), f"claim missing: {claim}"
    assert re.search(r'<table[^>]*id="summary"', html)
    # the figures are images of this page's output, written by this build
    imgs = re.findall(r'<img[^>]+src="([^"]+)"', html)
    assert len(imgs) >= 6
    for src in imgs:
        assert (site / src).resolve().is_file()
        assert "figures/" not in src, "a committed figure instead of the build's own"
    for name in ("fig2", "fig3", "fig5", "rates"):
        assert (site / "reproduction" / f"{name}.png").stat().st_mtime >= claims_csv.stat().st_mtime - 60
