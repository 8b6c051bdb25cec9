"""Every command block of the README and docs/*.md runs as written, in a fresh folder.

A ``console`` block is a list of ``$ command`` lines, each followed by the output
the page shows; a ``sh`` block is a script; a ``python`` block a program. Each
runs by bash (or python) in an empty folder that sees the repository's
``examples/``, ``fmus/``, ``modelica/``, ``bench/``, ``tests/`` and ``.venv/`` (the paths the
pages name), with ``.venv/bin`` first on the PATH. Where a page shows output,
every shown line must appear in what the command printed, in order, with its
numbers compared to 4 significant digits, measured times and sizes (a number
followed by s, ms, MB, GB, runs/s) free, and ``...`` standing for anything
(runs differ in times and free disk, not in words or results).

A block preceded by ``<!-- docs-test: skip REASON -->`` is left out (the test
suite itself, a cluster of one's own, a benchmark of minutes): the test lists
them, so that nothing is left out silently.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SEEN = ("examples", "fmus", "bench", "tests", ".venv", "notebooks", "modelica")
FENCE = re.compile(r"^( *)```(console|sh|python)\s*$")     # indented too: a block inside a list item
SKIP = re.compile(r"^<!-- docs-test: skip (.+?) -->\s*$")
NUMBER = re.compile(r"[-+]?(?:\d+(?:[.,]\d+)*(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?", re.IGNORECASE)


def blocks():
    """(page, line, language, text, skip reason or None) of every runnable block."""
    out = []
    for page in PAGES:
        lines = page.read_text(encoding="utf-8").splitlines()
        i = 0
        while i < len(lines):
            m = FENCE.match(lines[i])
            if not m:
                i += 1
                continue
            indent = len(m.group(1))
            j = i + 1
            while j < len(lines) and not lines[j].lstrip(" ").startswith("```"):
                j += 1
            skip = SKIP.match(lines[i - 1].lstrip(" ")) if i else None
            text = "\n".join(line[indent:] if line[:indent].isspace() else line for line in lines[i + 1:j])
            out.append((page, i + 1, m.group(2), text, skip.group(1) if skip else None))
            i = j + 1
    return out


BLOCKS = blocks()


def _id(b):
    return f"{b[0].relative_to(ROOT)}:{b[1]}"


MEASURED = re.compile(r"\s?(?:s|ms|us|µs|min|h|kB|MB|GB|runs/s)\b")


def _numbers_close(shown: str, got: str) -> bool:
    """The same numbers to 4 digits, but for measured times and sizes (a number followed by s, ms, MB, ...)."""
    a, b = list(NUMBER.finditer(shown)), list(NUMBER.finditer(got))
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if MEASURED.match(shown, x.end()):
            continue
        u, v = float(x.group().replace(",", "")), float(y.group().replace(",", ""))
        if not (u == v or math.isclose(u, v, rel_tol=5e-4, abs_tol=1e-12)):
            return False
    return True


def _matches(shown: str, got: str) -> bool:
    """``got`` is the line ``shown``: same words, numbers to 4 digits, ``...`` anything."""
    number = f"(?:{NUMBER.pattern})"
    pattern = ".*".join(number.join(re.escape(t) for t in NUMBER.split(part)) for part in shown.strip().split("..."))
    if not re.fullmatch(pattern, got.strip(), flags=re.IGNORECASE):
        return False
    return "..." in shown or _numbers_close(shown, got)


def _console(text: str):
    """``[(command, [shown output lines])]`` of a console block."""
    steps = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("$ "):
            command = line[2:]
            while command.rstrip().endswith("\\") and i + 1 < len(lines):   # a command continued
                i += 1
                command = command.rstrip()[:-1] + " " + lines[i].strip()
            steps.append((command, []))
        elif steps and line.strip():
            steps[-1][1].append(line)
        i += 1
    return steps


@pytest.fixture
def fresh(tmp_path):
    for name in SEEN:
        if (ROOT / name).exists():
            (tmp_path / name).symlink_to(ROOT / name)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               MPLBACKEND="Agg")
    return tmp_path, env


@pytest.mark.slow
@pytest.mark.parametrize("block", [b for b in BLOCKS if b[4] is None], ids=_id)
def test_the_block_runs_as_written(block, fresh):
    page, line, lang, text, _ = block
    folder, env = fresh
    if lang == "python":
        done = subprocess.run([sys.executable, "-c", text], cwd=folder, env=env, capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, f"{_id(block)}:\n{done.stderr[-3000:]}"
        return
    if lang == "sh":
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", text], cwd=folder, env=env, capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, f"{_id(block)}:\n{done.stderr[-3000:]}"
        return
    for command, shown in _console(text):
        done = subprocess.run(["bash", "-o", "pipefail", "-c", command], cwd=folder, env=env, capture_output=True,
                              text=True, timeout=300)
        got = (done.stdout + done.stderr).splitlines()
        expect_error = any(s.startswith("fmu-switch") and ": error:" in s for s in shown)
        assert (done.returncode == 2) if expect_error else (done.returncode == 0), (
            f"{_id(block)}: `{command}` exited {done.returncode}:\n{done.stderr[-3000:]}")
        at = 0
        for s in shown:
            while at < len(got) and not _matches(s, got[at]):
                at += 1
            assert at < len(got), (f"{_id(block)}: `{command}` did not print, in order,\n  {s}\n"
                                   f"it printed:\n" + "\n".join(f"  {g}" for g in got))
            at += 1


def test_skipped_blocks_say_why():
    """The blocks left out, each with its reason (and no more than a few)."""
    skipped = [(_id(b), b[4]) for b in BLOCKS if b[4] is not None]
    assert all(reason.strip() for _, reason in skipped)
    assert len(skipped) <= len(BLOCKS) // 3, skipped
