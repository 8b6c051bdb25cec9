"""The notebooks run in a real Jupyter kernel and every plot cell shows its figure.

Running the cells is not enough (a library that switched matplotlib to Agg
made every plot cell of paper_figures.ipynb show nothing while the cells
ran fine): each code cell that draws must leave an ``image/png`` output of a
plausible size, and no cell may fail. The notebooks are executed here with
nbclient, the kernel Jupyter itself uses, with their outputs stripped in git.
"""

from __future__ import annotations

import base64
import re
import struct
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
#: a cell draws when it calls a plot function or a result's .plot()
DRAWS = re.compile(r"\bplot_\w+\(|\.plot\(|\bphase_portrait\(")


def _png_size(data: str) -> tuple[int, int]:
    raw = base64.b64decode(data)
    assert raw[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    return struct.unpack(">II", raw[16:24])       # IHDR width, height


def test_notebooks_are_found():
    assert [p.name for p in NOTEBOOKS] == ["paper_figures.ipynb", "wrist_design.ipynb"]


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_and_shows_every_figure(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.get("outputs"), f"{path.name}: outputs are stripped in git"
    client = nbclient.NotebookClient(nb, timeout=900, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()                                       # raises CellExecutionError on a failing cell
    drawing = [c for c in nb.cells if c.cell_type == "code" and DRAWS.search(c.source)]
    assert drawing, f"{path.name} has no plot cell"
    for cell in drawing:
        images = [o["data"]["image/png"] for o in cell.outputs
                  if o.get("output_type") in ("display_data", "execute_result") and "image/png" in o.get("data", {})]
        assert len(images) == 1, f"{path.name}: cell {cell.source[:60]!r} showed {len(images)} images"
        w, h = _png_size(images[0])
        assert w >= 300 and h >= 200, f"{path.name}: image of {w}x{h} px"
