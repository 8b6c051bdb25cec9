"""Parameter sweeps on Dask with a durable, resumable result store.

A sweep file (TOML) names a base scenario and the parameters to vary; every
run is one co-simulation (:func:`fmu_switch.cosim.run`) with its metrics
(:func:`fmu_switch.metrics.run_metrics`), a bouncing label read from the run
(:func:`fmu_switch.metrics.bounce_label`) and the Theorem 1 verdict of its parameters
(:func:`fmu_switch.stability.theorem1` on the mode gains (8a)-(8b)/(20)).

Sweep file
----------
::

    name = "fig5-wrist"            # optional, default the file's stem
    scenario = "paper-fig5"        # shipped name, or a TOML path (relative to this file)
    rate = 20000                   # controller rate [Hz], default the scenario's
    t_end = 0.4                    # [s], default the scenario's
    fmu = "plants/MyPlant.fmu"     # optional; default the reference FMU
    switch_on = "x"                # "x" or "F_e", contact criterion of the controller
    batch = 20                     # runs per Dask task, default automatic

    [set]                          # fixed overrides for every run
    b_f = 5.0

    [grid]                         # full product of all entries
    b_t = [20, 50, 100, 171, 300]
    k_t = { start = 1e4, stop = 2e5, num = 40, log = true }

    [random]                       # `samples` draws, crossed with the grid
    samples = 100
    seed = 1
    k_e = [5e5, 2e6]                             # uniform on [low, high]
    b_e = { low = 1, high = 100, log = true }    # log-uniform

    [map]                          # axes of the report's stability map
    x = "b_t"
    y = "k_t"

Execution: :func:`run_sweep` expands the file into runs, writes the plan to
the store, skips the runs already there, and submits the rest in batches to
a Dask cluster: a local ``distributed`` cluster with one single-threaded
worker process per core, or an existing scheduler. The FMU's bytes are
scattered to every worker once; each worker thread opens the FMU once and
reuses it for all its runs (:func:`worker_plant_loads` counts the openings).

Store: ``OUT/results.sqlite``, SQLite in WAL mode, written only by the
submitting process, one transaction per finished batch. A run's id is the
SHA-256 of everything that determines its result (all scenario parameters,
profile, FMU digest, mapping, contact criterion), so a rerun skips what is
stored, a changed base scenario or FMU gives new ids, and the primary key
makes duplicates impossible. SQLite's atomic commit means a ``kill -9`` loses
at most the batches in flight, never a committed run, and never leaves a
half-written row.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import sqlite3
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import numpy as np

from .errors import FmuSwitchError, ParameterError, ScenarioError
from .params import PARAMETER_NAMES, Scenario, load_scenario

__all__ = [
    "SweepFileError", "SweepSpec", "RunSpec", "load_sweep", "sweep_from_dict",
    "run_id", "verdict", "run_one", "run_batch", "worker_plant_loads", "plan_runs",
    "RESULT_VERSION",
    "ResultStore", "SweepSummary", "run_sweep", "load_table",
    "SweepReport", "sweep_report", "confusion_table", "STORE_NAME", "FAILED_STATUSES",
]

#: file name of the result store inside the output folder
STORE_NAME = "results.sqlite"
#: statuses of a run that did not give a usable result
FAILED_STATUSES = ("fmu-error", "diverged", "nan", "error")
#: names a sweep may vary or set: every scenario parameter and the run settings
SWEEPABLE = tuple(sorted([*PARAMETER_NAMES, "rate", "t_end", "t0"]))
_TOP_KEYS = ("name", "description", "scenario", "rate", "t_end", "fmu", "switch_on", "batch",
             "set", "grid", "random", "map")
_SCHEMA_VERSION = "1"
#: version of what a run computes; part of every run id, so that a change of
#: the label or the metrics reruns stored runs instead of mixing definitions
RESULT_VERSION = 3


class SweepFileError(ScenarioError):
    """A sweep file cannot be read or is inconsistent (a :class:`ScenarioError`)."""


# --------------------------------------------------------------------------
# Sweep file
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep's expansion (grid product, then random draws).
    run_id : str
        Hash of everything that determines the result (:func:`run_id`).
    params : dict
        The swept parameters of this run (``{"b_t": 171.0, "k_t": 5e4}``).
    fmu : str
        Key of the FMU the run uses (its SHA-256).
    """

    index: int
    run_id: str
    params: dict
    fmu: str


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file.

    Attributes
    ----------
    name : str
        Sweep name.
    scenario : Scenario
        Base scenario with ``rate``, ``t_end`` and ``[set]`` applied.
    fixed : dict
        The ``[set]`` overrides (and ``rate``, ``t_end`` when given).
    grid : dict
        ``name -> list of values``.
    random : dict
        ``name -> (low, high, log)``.
    samples, seed : int
        Random draws and their seed.
    fmu : Path or None
        User FMU; ``None``: the reference FMU matching each run.
    switch_on : str
        Contact criterion, ``"x"`` or ``"F_e"``.
    batch : int or None
        Runs per task; ``None``: automatic.
    map_axes : tuple of str or None
        ``(x, y)`` of the report's map.
    source : str
        Where the spec came from.
    text : str
        The sweep file's text, kept in the store.
    """

    name: str
    scenario: Scenario
    fixed: dict
    grid: dict
    random: dict
    samples: int = 0
    seed: int = 0
    fmu: Path | None = None
    switch_on: str = "x"
    batch: int | None = None
    map_axes: tuple | None = None
    source: str = "<sweep>"
    text: str = ""
    description: str = ""

    @property
    def swept(self) -> list[str]:
        """Names of the varied parameters, grid first."""
        return [*self.grid, *self.random]

    def __len__(self) -> int:
        n = math.prod(len(v) for v in self.grid.values()) if self.grid else 1
        return n * (self.samples if self.random else 1)

    def points(self) -> list[dict]:
        """The swept values of every run, in order: grid product x random draws.

        Random draws are made once (``numpy.random.default_rng(seed)``, one
        vector of ``samples`` per parameter in file order) and crossed with
        every grid point.
        """
        grid = [dict(zip(self.grid, combo)) for combo in itertools.product(*self.grid.values())]
        if not self.random:
            return grid
        rng = np.random.default_rng(self.seed)
        draws = {}
        for name, (lo, hi, log) in self.random.items():
            u = rng.random(self.samples)
            draws[name] = (np.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log
                           else lo + u * (hi - lo)).tolist()
        rand = [{n: draws[n][j] for n in self.random} for j in range(self.samples)]
        return [{**g, **r} for g in grid for r in rand]

    def scenario_for(self, params: Mapping[str, float]) -> Scenario:
        """The scenario of one run."""
        return self.scenario.with_overrides(params)

    def to_dict(self) -> dict:
        """JSON-ready description (kept in the store's meta table)."""
        return {"name": self.name, "scenario": self.scenario.name, "fixed": self.fixed,
                "grid": self.grid, "random": {k: list(v) for k, v in self.random.items()},
                "samples": self.samples, "seed": self.seed,
                "fmu": None if self.fmu is None else str(self.fmu), "switch_on": self.switch_on,
                "batch": self.batch, "map": list(self.map_axes) if self.map_axes else None,
                "source": self.source, "runs": len(self)}


def _number(source, where, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SweepFileError(f"{source}: {where} must be a finite number; found {value!r}")
    return float(value)


def _name(source, table, name) -> str:
    if name not in SWEEPABLE:
        raise SweepFileError(f"{source}: unknown parameter `{name}` in [{table}]; allowed: "
                             + ", ".join(SWEEPABLE))
    return name


def _grid_values(source, name, value) -> list[float]:
    where = f"[grid] `{name}`"
    if isinstance(value, list):
        if not value:
            raise SweepFileError(f"{source}: {where} is an empty list; give at least one value")
        return [_number(source, f"{where}[{i}]", v) for i, v in enumerate(value)]
    if isinstance(value, dict):
        allowed = {"start", "stop", "num", "log"}
        for k in value:
            if k not in allowed:
                raise SweepFileError(f"{source}: unknown key `{k}` in {where}; allowed: "
                                     + ", ".join(sorted(allowed)))
        for k in ("start", "stop", "num"):
            if k not in value:
                raise SweepFileError(f"{source}: {where} needs `start`, `stop` and `num`; `{k}` is missing")
        start = _number(source, f"{where}.start", value["start"])
        stop = _number(source, f"{where}.stop", value["stop"])
        num = value["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise SweepFileError(f"{source}: {where}.num must be an integer >= 1; found {num!r}")
        log = value.get("log", False)
        if not isinstance(log, bool):
            raise SweepFileError(f"{source}: {where}.log must be true or false; found {log!r}")
        if log:
            if start <= 0 or stop <= 0:
                raise SweepFileError(f"{source}: {where} with log = true needs start > 0 and stop > 0; "
                                     f"found start = {start:g}, stop = {stop:g}")
            return np.geomspace(start, stop, num).tolist()
        return np.linspace(start, stop, num).tolist()
    raise SweepFileError(f"{source}: {where} must be a list of numbers or a table "
                         f"{{start, stop, num, log}}; found {value!r}")


def _random_range(source, name, value) -> tuple[float, float, bool]:
    where = f"[random] `{name}`"
    if isinstance(value, list):
        if len(value) != 2:
            raise SweepFileError(f"{source}: {where} must be [low, high]; found {value!r}")
        lo, hi, log = value[0], value[1], False
    elif isinstance(value, dict):
        allowed = {"low", "high", "log"}
        for k in value:
            if k not in allowed:
                raise SweepFileError(f"{source}: unknown key `{k}` in {where}; allowed: "
                                     + ", ".join(sorted(allowed)))
        if "low" not in value or "high" not in value:
            raise SweepFileError(f"{source}: {where} needs `low` and `high`")
        lo, hi, log = value["low"], value["high"], value.get("log", False)
        if not isinstance(log, bool):
            raise SweepFileError(f"{source}: {where}.log must be true or false; found {log!r}")
    else:
        raise SweepFileError(f"{source}: {where} must be [low, high] or a table {{low, high, log}}; "
                             f"found {value!r}")
    lo, hi = _number(source, f"{where} low", lo), _number(source, f"{where} high", hi)
    if not lo < hi:
        raise SweepFileError(f"{source}: {where} needs low < high; found low = {lo:g}, high = {hi:g}")
    if log and lo <= 0:
        raise SweepFileError(f"{source}: {where} with log = true needs low > 0; found {lo:g}")
    return lo, hi, bool(log)


def sweep_from_dict(doc: Mapping[str, Any], source: str = "<sweep>", *, base_dir: Path | None = None,
                    text: str = "") -> SweepSpec:
    """Build a :class:`SweepSpec` from a parsed sweep file and check every run.

    Every run's scenario is built (so a value out of range is reported now,
    with the run), and every run length is checked against the rate.

    Parameters
    ----------
    doc : mapping
        The parsed TOML document (see the module docstring).
    source : str
        Name of the file, for messages.
    base_dir : Path, optional
        Folder that relative ``scenario`` and ``fmu`` paths start from;
        default the working directory.
    text : str
        The file's text, kept in the store.

    Raises
    ------
    SweepFileError
        Unknown or ill-typed keys (the message names the key and the allowed
        values), a parameter out of range in some run.
    ScenarioError
        The base scenario cannot be loaded.
    """
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    for key in doc:
        if key not in _TOP_KEYS:
            raise SweepFileError(f"{source}: unknown key `{key}`; allowed: {', '.join(_TOP_KEYS)}")
    if "scenario" not in doc:
        raise SweepFileError(f"{source}: `scenario` is missing; give a shipped scenario name "
                             "(paper-fig2, paper-fig3, paper-fig5) or a scenario TOML path")
    scen = doc["scenario"]
    if not isinstance(scen, str):
        raise SweepFileError(f"{source}: `scenario` must be a string; found {scen!r}")
    from .params import scenario_names
    if scen not in scenario_names() and not Path(scen).is_absolute():
        scen = str(base_dir / scen)
    tables = {}
    for t in ("set", "grid", "random", "map"):
        v = doc.get(t, {})
        if not isinstance(v, dict):
            raise SweepFileError(f"{source}: [{t}] must be a table; found {v!r}")
        tables[t] = v
    fixed = {}
    for k in ("rate", "t_end"):
        if k in doc:
            fixed[k] = _number(source, f"`{k}`", doc[k])
    for name, value in tables["set"].items():
        fixed[_name(source, "set", name)] = _number(source, f"[set] `{name}`", value)
    grid = {_name(source, "grid", n): _grid_values(source, n, v) for n, v in tables["grid"].items()}
    rand_tab = dict(tables["random"])
    samples = rand_tab.pop("samples", None)
    seed = rand_tab.pop("seed", 0)
    random = {_name(source, "random", n): _random_range(source, n, v) for n, v in rand_tab.items()}
    if random:
        if samples is None:
            raise SweepFileError(f"{source}: [random] needs `samples` (an integer >= 1)")
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise SweepFileError(f"{source}: [random] `samples` must be an integer >= 1; found {samples!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepFileError(f"{source}: [random] `seed` must be an integer >= 0; found {seed!r}")
    elif samples is not None:
        raise SweepFileError(f"{source}: [random] has `samples` but no parameter; add name = [low, high]")
    for a, b in (("grid", "random"), ("set", "grid"), ("set", "random")):
        names_a = set(fixed) if a == "set" else set(grid if a == "grid" else random)
        names_b = set(grid if b == "grid" else random)
        both = sorted(names_a & names_b)
        if both:
            where = "`rate`/`t_end`/[set]" if a == "set" else f"[{a}]"
            raise SweepFileError(f"{source}: `{both[0]}` is in both {where} and [{b}]; give it in one place")
    fmu = doc.get("fmu")
    if fmu is not None:
        if not isinstance(fmu, str):
            raise SweepFileError(f"{source}: `fmu` must be a path string; found {fmu!r}")
        fmu = Path(fmu) if Path(fmu).is_absolute() else base_dir / fmu
        if not fmu.is_file():
            raise SweepFileError(f"{source}: `fmu` = {doc['fmu']!r}: file {fmu} does not exist")
    switch_on = doc.get("switch_on", "x")
    if switch_on not in ("x", "F_e"):
        raise SweepFileError(f"{source}: `switch_on` = {switch_on!r} is not allowed; expected \"x\" or \"F_e\"")
    batch = doc.get("batch")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise SweepFileError(f"{source}: `batch` must be an integer >= 1; found {batch!r}")
    axes = None
    if tables["map"]:
        for k in tables["map"]:
            if k not in ("x", "y"):
                raise SweepFileError(f"{source}: unknown key `{k}` in [map]; allowed: x, y")
        swept = [*grid, *random]
        for k in ("x", "y"):
            v = tables["map"].get(k)
            if v not in swept:
                raise SweepFileError(f"{source}: [map] `{k}` = {v!r} is not allowed; expected one of "
                                     f"the swept parameters: {', '.join(swept) or '(none)'}")
        axes = (tables["map"]["x"], tables["map"]["y"])
        if axes[0] == axes[1]:
            raise SweepFileError(f"{source}: [map] `y` must differ from `x` ({axes[0]})")
    name = doc.get("name", Path(source).stem)
    try:
        base = load_scenario(scen, fixed)
    except ParameterError as exc:
        raise SweepFileError(f"{source}: {exc}") from None
    spec = SweepSpec(name=str(name), scenario=base, fixed=fixed, grid=grid, random=random,
                     samples=int(samples or 0), seed=int(seed), fmu=fmu, switch_on=switch_on,
                     batch=batch, map_axes=axes, source=source, text=text,
                     description=str(doc.get("description", "")))
    _check_runs(spec)
    return spec


def _check_runs(spec: SweepSpec) -> None:
    from .cosim import step_count
    seen = set()
    for i, p in enumerate(spec.points()):
        try:
            sc = spec.scenario_for(p)
            key = (sc.t0, sc.t_end, sc.rate)
            if key not in seen:
                step_count(*key)
                seen.add(key)
        except ParameterError as exc:
            vals = ", ".join(f"{k} = {v:g}" for k, v in p.items())
            raise SweepFileError(f"{spec.source}: run {i} ({vals}): {exc}") from None


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file.

    Parameters
    ----------
    path : str or Path
        The ``.toml`` sweep file.

    Raises
    ------
    SweepFileError
        Unreadable file, TOML syntax error, unknown key, bad value (named).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SweepFileError(f"cannot read sweep file {path}: {exc.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepFileError(f"{path}: TOML syntax error: {exc}") from None
    return sweep_from_dict(doc, str(path), base_dir=path.parent, text=text)


# --------------------------------------------------------------------------
# One run
# --------------------------------------------------------------------------

def run_id(scenario: Scenario, fmu_digest: str, switch_on: str = "x",
           mapping: Mapping[str, str] | None = None) -> str:
    """Identity of a run: SHA-256 (16 hex digits) of all that determines its result.

    All scenario parameters (floats by their exact ``repr``), the profile,
    the FMU's digest, the variable mapping, the contact criterion and
    :data:`RESULT_VERSION`.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario.
    fmu_digest : str
        SHA-256 of the FMU file.
    switch_on : str
        Contact criterion of the controller.
    mapping : mapping, optional
        Variable mapping of the FMU.
    """
    doc = {"version": RESULT_VERSION, "parameters": scenario.parameters(), "profile": scenario.profile,
           "fmu": fmu_digest, "switch_on": switch_on, "mapping": dict(mapping or {})}
    blob = json.dumps(doc, sort_keys=True, default=str, allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def verdict(scenario: Scenario) -> dict:
    """Theorem 1 of a scenario: ``certified``, ``condition``, ``Lambda``, mode gains.

    The same verdict as :func:`fmu_switch.stability.analyze` (without its
    numerical and reduced-model checks, which cost 10 ms a run). Where the
    theorem does not apply (``K2 <= K1``) ``certified`` is None and
    ``analysis_error`` says why.

    Parameters
    ----------
    scenario : Scenario
        The run's parameters.
    """
    from .errors import AnalysisError
    from .modes import mode_gains
    from .stability import theorem1
    g = mode_gains(scenario)
    out = {"K1": g.K1, "B1": g.B1, "K2": g.K2, "B2": g.B2}
    try:
        t = theorem1(*g.as_tuple())
    except AnalysisError as exc:
        return {**out, "certified": None, "condition": None, "Lambda": None, "analysis_error": str(exc)}
    return {**out, "certified": bool(t.guas), "condition": t.condition, "Lambda": t.Lambda,
            "analysis_error": None}


_local = threading.local()
_loads_lock = threading.Lock()
_LOADS: dict[str, int] = {}
_FMU_DIR: Path | None = None


def worker_plant_loads() -> dict[str, int]:
    """How often this process opened each FMU (by digest) for sweeps.

    Run it on the workers (``client.run(worker_plant_loads)``) to see that
    each opened its FMU once per thread, not once per run.
    """
    with _loads_lock:
        return dict(_LOADS)


def _fmu_file(digest: str, name: str, data: bytes) -> Path:
    global _FMU_DIR
    with _loads_lock:
        if _FMU_DIR is None:
            _FMU_DIR = Path(tempfile.mkdtemp(prefix="fmu_switch_sweep_"))
            import atexit
            import shutil
            atexit.register(shutil.rmtree, _FMU_DIR, True)
        path = _FMU_DIR / digest / name
        if not path.is_file():
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".part")
            tmp.write_bytes(data)
            os.replace(tmp, path)
    return path


def _plant(fmu: Mapping[str, Any]):
    """This thread's open plant for ``fmu`` (opened on first use)."""
    from .plant import PlantFMU
    cache = _local.__dict__.setdefault("plants", {})
    key = (fmu["digest"], tuple(sorted((fmu.get("mapping") or {}).items())))
    plant = cache.get(key)
    if plant is None:
        path = _fmu_file(fmu["digest"], fmu["name"], fmu["data"])
        plant = PlantFMU(path, fmu.get("mapping"))
        cache[key] = plant
        with _loads_lock:
            _LOADS[fmu["digest"]] = _LOADS.get(fmu["digest"], 0) + 1
    return key, plant


def _evict(key) -> None:
    plant = _local.__dict__.get("plants", {}).pop(key, None)
    if plant is not None:
        plant.close()


def _clean(v):
    """JSON-safe scalar: numpy -> Python, non-finite floats -> None."""
    if isinstance(v, (np.generic,)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_one(scenario: Scenario, plant, switch_on: str = "x") -> dict:
    """Co-simulate one scenario on an open plant and evaluate it.

    Parameters
    ----------
    scenario : Scenario
        The run.
    plant : PlantFMU
        An open plant, reused across runs.
    switch_on : str
        Contact criterion of the controller.

    Returns
    -------
    dict
        ``status`` (``"ok"``, ``"fmu-error"``, ``"diverged"`` from the
        co-simulation, ``"nan"`` for non-finite outputs), ``error``, the
        metrics of :class:`~fmu_switch.metrics.RunMetrics` (for ``"ok"``
        runs), :func:`~fmu_switch.metrics.bounce_label`, :func:`verdict`, ``samples``.
        Exceptions propagate; :func:`run_batch` records them.
    """
    from .cosim import run
    from .metrics import bounce_label, run_metrics
    df = run(scenario, plant, switch_on=switch_on)
    status, error = df.attrs["status"], df.attrs.get("error")
    out: dict[str, Any] = {}
    if status == "ok":
        cols = [c for c in ("x", "v", "F_e", "x_t", "v_t", "F_t") if c in df]
        finite = np.isfinite(df[cols].to_numpy())
        if not finite.all():
            k = int(np.flatnonzero(~finite.all(axis=1))[0])
            status, error = "nan", f"non-finite output at t = {df['time'].iloc[k]:.9g} s"
    if status == "ok":
        out.update(run_metrics(df).to_dict())
        out.update(bounce_label(df))
    out.update(verdict(scenario))
    out.update(status=status, error=error, samples=len(df))
    return {k: _clean(v) for k, v in out.items()}


def run_batch(base: Scenario, items: Sequence[tuple[str, dict]], fmu: Mapping[str, Any],
              switch_on: str = "x") -> list[dict]:
    """Run a batch of a sweep on this worker (the Dask task).

    Parameters
    ----------
    base : Scenario
        The sweep's base scenario.
    items : sequence of (run_id, params)
        The runs, as overrides of ``base``.
    fmu : mapping
        ``{"digest", "name", "data", "mapping"}``: the FMU's bytes (scattered
        once to each worker) and variable mapping.
    switch_on : str
        Contact criterion.

    Returns
    -------
    list of dict
        One record per run: ``run_id``, ``params``, ``result`` (see
        :func:`run_one`), ``elapsed`` [s], ``worker``. A run that raises is
        recorded with ``status = "error"`` and the exception; the batch goes on.
    """
    import socket
    worker = f"{socket.gethostname()}:{os.getpid()}"
    out = []
    for rid, params in items:
        t0 = time.perf_counter()
        key = None
        try:
            key, plant = _plant(fmu)
            result = run_one(base.with_overrides(params), plant, switch_on)
        except Exception as exc:  # a failing run is data; the sweep goes on
            if key is not None:
                _evict(key)  # the instance may be unusable; reopen for the next run
            result = {"status": "error", "error": f"{type(exc).__name__}: {exc}"}
            try:
                result.update({k: _clean(v) for k, v in verdict(base.with_overrides(params)).items()})
            except Exception:
                pass
        out.append({"run_id": rid, "params": params, "result": result,
                    "elapsed": time.perf_counter() - t0, "worker": worker})
    return out


# --------------------------------------------------------------------------
# The store
# --------------------------------------------------------------------------

class ResultStore:
    """The durable result store of a sweep: ``OUT/results.sqlite``.

    Tables: ``meta`` (key, value), ``plan`` (index, run_id, params) of the
    latest sweep written into the folder, ``runs`` (run_id primary key,
    params, status, error, result JSON, elapsed, worker, finished).

    Parameters
    ----------
    folder : str or Path
        Output folder; created if missing.
    """

    def __init__(self, folder: str | Path, *, create: bool = True):
        self.folder = Path(folder)
        self.path = self.folder / STORE_NAME
        if not create and not self.path.is_file():
            raise SweepFileError(f"{self.folder}: no sweep results here ({STORE_NAME} missing); "
                                 "run `fmu-switch sweep FILE --out DIR` first")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")  # WAL + NORMAL: atomic and crash-safe
        with self._tx():
            self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self.db.execute("CREATE TABLE IF NOT EXISTS plan (idx INTEGER PRIMARY KEY, "
                            "run_id TEXT NOT NULL, params TEXT NOT NULL)")
            self.db.execute("CREATE TABLE IF NOT EXISTS runs (run_id TEXT PRIMARY KEY, params TEXT, "
                            "status TEXT NOT NULL, error TEXT, result TEXT NOT NULL, elapsed REAL, "
                            "worker TEXT, finished REAL)")
            self.db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (_SCHEMA_VERSION,))

    def _tx(self):
        db = self.db

        class _Tx:
            def __enter__(self):
                db.execute("BEGIN IMMEDIATE")

            def __exit__(self, et, ev, tb):
                db.execute("COMMIT" if et is None else "ROLLBACK")
        return _Tx()

    def write_plan(self, spec: SweepSpec, runs: Sequence[RunSpec]) -> None:
        """Replace the plan with ``runs`` and record the sweep file (one transaction)."""
        with self._tx():
            self.db.execute("DELETE FROM plan")
            self.db.executemany("INSERT INTO plan VALUES (?, ?, ?)",
                                [(r.index, r.run_id, json.dumps(r.params)) for r in runs])
            for k, v in (("spec", json.dumps(spec.to_dict())), ("sweep_file", spec.text),
                         ("base_scenario", json.dumps(_scenario_doc(spec.scenario)))):
                self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (k, v))

    def finished_ids(self, *, include_failed: bool = True) -> set[str]:
        """Ids of the stored runs (without ``status = 'error'`` ones unless ``include_failed``)."""
        q = "SELECT run_id FROM runs" + ("" if include_failed else " WHERE status != 'error'")
        return {r[0] for r in self.db.execute(q)}

    def add(self, records: Sequence[dict]) -> None:
        """Store finished runs, all in one transaction."""
        now = time.time()
        with self._tx():
            self.db.executemany(
                "INSERT OR REPLACE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [(r["run_id"], json.dumps(r["params"]), r["result"]["status"], r["result"].get("error"),
                  json.dumps(r["result"], allow_nan=False), r.get("elapsed"), r.get("worker"), now)
                 for r in records])

    def count(self) -> int:
        """Number of stored runs."""
        return self.db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]

    def meta(self, key: str) -> str | None:
        """A value of the meta table."""
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def close(self) -> None:
        """Close the database."""
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _scenario_doc(sc: Scenario) -> dict:
    """A Scenario as a dict that :func:`_scenario_from_doc` rebuilds exactly."""
    import dataclasses
    doc = {"name": sc.name, "description": sc.description, "profile": sc.profile,
           "simulation": {"rate": sc.rate, "t0": sc.t0, "t_end": sc.t_end}}
    for g in ("manipulator", "environment", "controller", "initial", "wrist"):
        obj = getattr(sc, g)
        if obj is not None:
            doc[g] = {k: v for k, v in dataclasses.asdict(obj).items() if v is not None}
    return doc


def _scenario_from_doc(doc: dict) -> Scenario:
    from .params import scenario_from_dict
    return scenario_from_dict(doc, doc.get("name", "<store>"))


def load_table(out: str | Path, *, plan_only: bool = True):
    """The sweep's results as one DataFrame, one row per run in plan order.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    plan_only : bool
        Only the runs of the latest sweep written into the folder (with
        ``status = "pending"`` for those not finished); otherwise every
        stored run.

    Returns
    -------
    pandas.DataFrame
        ``index, run_id``, the swept parameters, ``status, error``, the
        verdict (``certified, condition, Lambda, K1, B1, K2, B2``), the
        bouncing label and the run metrics, ``elapsed, worker``.
    """
    import pandas as pd
    with ResultStore(out, create=False) as store:
        if plan_only:
            rows = store.db.execute(
                "SELECT p.idx, p.run_id, p.params, r.status, r.result, r.elapsed, r.worker "
                "FROM plan p LEFT JOIN runs r ON r.run_id = p.run_id ORDER BY p.idx").fetchall()
        else:
            rows = store.db.execute(
                "SELECT NULL, run_id, params, status, result, elapsed, worker FROM runs "
                "ORDER BY finished, run_id").fetchall()
    recs = []
    for idx, rid, params, status, result, elapsed, worker in rows:
        rec = {"index": idx, "run_id": rid, **json.loads(params)}
        res = json.loads(result) if result else {}
        rec["status"] = status or "pending"
        rec.update({k: v for k, v in res.items() if k != "status"})
        rec.update(elapsed=elapsed, worker=worker)
        recs.append(rec)
    df = pd.DataFrame(recs)
    lead = ["index", "run_id", *(json.loads(rows[0][2]) if rows else {}), "status", "error",
            "certified", "condition", "Lambda", "bouncing", "bounces", "off_wall", "settled_losses"]
    lead = [c for c in dict.fromkeys(lead) if c in df]
    tail = [c for c in ("elapsed", "worker") if c in df]
    df = df[[*lead, *[c for c in df if c not in lead and c not in tail], *tail]]
    return df


# --------------------------------------------------------------------------
# Running a sweep
# --------------------------------------------------------------------------

@dataclass
class SweepSummary:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    planned : int
        Runs in the sweep.
    skipped : int
        Already in the store.
    done, failed : int
        Finished in this session, and how many of them failed.
    wall : float
        Seconds from the first submission to the last result [s].
    workers : int
        Worker threads used.
    store : Path
        The result store.
    """

    planned: int
    skipped: int
    done: int = 0
    failed: int = 0
    wall: float = 0.0
    workers: int = 0
    store: Path | None = None
    batches: int = 0

    @property
    def rate(self) -> float:
        """Runs per second in this session."""
        return self.done / self.wall if self.wall > 0 else float("nan")


class _Progress:
    """One status line on stderr: done/total, failed, rate, ETA."""

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total, self.stream, self.enabled = total, stream or sys.stderr, enabled
        self.t0 = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last = 0.0

    def update(self, done: int, failed: int, final: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not final and not self.tty and now - self._last < 2.0:
            return
        self._last = now
        el = now - self.t0
        rate = done / el if el > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else float("nan")
        width = 30
        fill = int(width * done / self.total) if self.total else width
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {done}/{self.total} done, {failed} failed, "
                f"{rate:.1f} runs/s, {el:.0f} s" + ("" if final or math.isnan(eta) else f", ETA {eta:.0f} s"))
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        if final and self.tty:
            self.stream.write("\n")
        self.stream.flush()


def _fmu_payloads(spec: SweepSpec, runs_scen: Sequence[Scenario]) -> tuple[dict, list[str]]:
    """The FMU of each run as ``digest -> payload``, and each run's digest."""
    from .plant import reference_fmu
    paths: dict[str, Path] = {}
    if spec.fmu is not None:
        paths["user"] = spec.fmu
    keys = []
    for sc in runs_scen:
        if spec.fmu is not None:
            keys.append("user")
        else:
            name = "CompliantContact" if sc.compliant else "RigidContact"
            if name not in paths:
                paths[name] = reference_fmu(name)
            keys.append(name)
    payloads, digest_of = {}, {}
    for k, p in paths.items():
        data = Path(p).read_bytes()
        d = hashlib.sha256(data).hexdigest()
        digest_of[k] = d
        payloads[d] = {"digest": d, "name": Path(p).name, "data": data, "mapping": {}}
    return payloads, [digest_of[k] for k in keys]


def plan_runs(spec: SweepSpec) -> tuple[list[RunSpec], dict]:
    """Expand a sweep into :class:`RunSpec` (duplicates merged) and its FMU payloads.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.

    Returns
    -------
    (list of RunSpec, dict)
        The runs in order, and ``digest -> {"digest", "name", "data", "mapping"}``.
    """
    points = spec.points()
    scens = [spec.scenario_for(p) for p in points]
    payloads, digests = _fmu_payloads(spec, scens)
    runs, seen = [], set()
    for p, sc, d in zip(points, scens, digests):
        rid = run_id(sc, d, spec.switch_on)
        if rid in seen:
            continue
        seen.add(rid)
        runs.append(RunSpec(len(runs), rid, p, d))
    return runs, payloads


def _auto_batch(pending: int, threads: int) -> int:
    # ~4 tasks per worker thread keeps every worker busy to the end while the
    # per-task scheduling cost (~ms) stays small against runs of 20-200 ms.
    return max(1, min(20, math.ceil(pending / (4 * max(threads, 1)))))


def run_sweep(spec: SweepSpec | str | Path, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client=None, batch: int | None = None,
              retry_failed: bool = False, progress: bool = True, stream=None) -> SweepSummary:
    """Run a sweep on Dask, storing each batch of runs as it finishes.

    Parameters
    ----------
    spec : SweepSpec, str or Path
        The sweep, or its file.
    out : str or Path
        Output folder (the store is ``OUT/results.sqlite``).
    workers : int, optional
        Worker processes of the local cluster; default one per core.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``) instead
        of a local cluster. Workers need fmu_switch installed; the FMU is sent.
    client : distributed.Client, optional
        Use this client (tests, notebooks); neither cluster is started.
    batch : int, optional
        Runs per task; default the sweep file's ``batch`` or automatic.
    retry_failed : bool
        Run again the stored runs whose status is ``"error"`` (an exception).
    progress : bool
        Show the progress line on ``stream``.
    stream : file, optional
        Where the progress line goes; default stderr.

    Returns
    -------
    SweepSummary

    Raises
    ------
    SweepFileError, ParameterError
        Bad sweep file or arguments, before anything runs.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers or workers < 1):
        raise ParameterError("--workers", workers, "an integer >= 1")
    if batch is not None and (int(batch) != batch or batch < 1):
        raise ParameterError("--batch", batch, "an integer >= 1")
    if scheduler is not None and workers is not None:
        raise ParameterError("--workers", workers, "not given together with --scheduler "
                             "(the existing cluster has its own workers)")
    runs, payloads = plan_runs(spec)
    store = ResultStore(out)
    try:
        store.write_plan(spec, runs)
        done_ids = store.finished_ids(include_failed=not retry_failed)
        pending = [r for r in runs if r.run_id not in done_ids]
        summary = SweepSummary(planned=len(runs), skipped=len(runs) - len(pending), store=store.path)
        if not pending:
            return summary
        own = None
        try:
            if client is None:
                client, own = _start_client(workers, scheduler)
            summary.workers = sum(client.nthreads().values())
            n = batch or spec.batch or _auto_batch(len(pending), summary.workers)
            _execute(spec, pending, payloads, client, n, store, summary,
                     _Progress(len(pending), stream, progress))
        finally:
            if own is not None:
                for c in own:
                    try:
                        c.close()
                    except Exception:  # pragma: no cover - closing on the way out
                        pass
        return summary
    finally:
        store.close()


def _start_client(workers, scheduler):
    import logging
    from distributed import Client, LocalCluster
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ParameterError("--scheduler", scheduler,
                                 f"the address of a running Dask scheduler ({exc})") from None
        return client, [client]
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR,
                           local_directory=tempfile.gettempdir())
    client = Client(cluster)
    return client, [client, cluster]


def _warm() -> None:
    """Import the modules a run needs (on a worker, before the clock starts)."""
    from . import cosim, metrics, stability  # noqa: F401


def _execute(spec, pending, payloads, client, n, store, summary, bar) -> None:
    from distributed import as_completed
    client.run(_warm)
    fmu_futures = {d: client.scatter(p, broadcast=True, hash=False) for d, p in payloads.items()
                   if any(r.fmu == d for r in pending)}
    by_fmu: dict[str, list[RunSpec]] = {}
    for r in pending:
        by_fmu.setdefault(r.fmu, []).append(r)
    base = spec.scenario
    what = {}

    def submit(batch_runs):
        d = batch_runs[0].fmu
        fut = client.submit(run_batch, base, [(r.run_id, r.params) for r in batch_runs],
                            fmu_futures[d], spec.switch_on, pure=False)
        what[fut.key] = batch_runs
        summary.batches += 1
        return fut

    futures = [submit(rs[i:i + n]) for rs in by_fmu.values() for i in range(0, len(rs), n)]
    t0 = time.perf_counter()
    queue = as_completed(futures)
    for fut in queue:
        batch_runs = what.pop(fut.key)
        try:
            records = fut.result()
        except Exception as exc:  # the task itself died (e.g. a worker crashed in the FMU)
            if len(batch_runs) > 1:  # find the culprit: run the batch one by one
                for r in batch_runs:
                    queue.add(submit([r]))
                continue
            records = [{"run_id": batch_runs[0].run_id, "params": batch_runs[0].params,
                        "result": {"status": "error", "error": f"task failed: {type(exc).__name__}: {exc}"},
                        "elapsed": None, "worker": None}]
        store.add(records)
        summary.done += len(records)
        summary.failed += sum(r["result"]["status"] != "ok" for r in records)
        summary.wall = time.perf_counter() - t0
        bar.update(summary.done, summary.failed)
        fut.release()
    bar.update(summary.done, summary.failed, final=True)


# --------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------

def confusion_table(table):
    """Theorem 1 (certified / not) against the runs (bouncing / not).

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``status``, ``certified``, ``bouncing`` (:func:`load_table`).

    Counts over the runs with ``status == "ok"`` where both the verdict and
    the label are defined; rows ``certified``, ``not certified``, columns
    ``bouncing``, ``no bouncing``, with totals.
    """
    import pandas as pd
    ok = table[(table["status"] == "ok") & table["certified"].notna() & table["bouncing"].notna()]
    cert = ok["certified"].astype(bool).map({True: "certified", False: "not certified"})
    bnc = ok["bouncing"].astype(bool).map({True: "bouncing", False: "no bouncing"})
    ct = pd.crosstab(cert, bnc).reindex(index=["certified", "not certified"],
                                        columns=["bouncing", "no bouncing"], fill_value=0)
    ct = ct.fillna(0).astype(int)
    ct.index.name, ct.columns.name = "Theorem 1", "simulation"
    ct["total"] = ct.sum(axis=1)
    ct.loc["total"] = ct.sum(axis=0)
    return ct


@dataclass
class SweepReport:
    """What :func:`sweep_report` found and wrote.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per run (:func:`load_table`).
    confusion : pandas.DataFrame
        :func:`confusion_table`.
    status : pandas.Series
        Runs per status.
    aggregates : dict of pandas.DataFrame
        Per swept parameter: runs, bouncing and certified fractions, mean
        metrics per value (grid parameters) or per decile bin (random ones).
    files : dict
        Name -> Path of what was written.
    text : str
        The printed summary.
    """

    table: Any
    confusion: Any
    status: Any
    aggregates: dict
    files: dict = field(default_factory=dict)
    text: str = ""


def sweep_report(out: str | Path, *, x: str | None = None, y: str | None = None,
                 folder: str | Path | None = None, n_map: int = 121) -> SweepReport:
    """Report of a sweep: CSV table, aggregates, confusion table, stability map.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    x, y : str, optional
        Axes of the map; default the sweep file's ``[map]``, else the first
        two swept parameters.
    folder : str or Path, optional
        Where to write; default ``OUT/report``.
    n_map : int
        Grid points per axis of the Λ field behind the map.

    Returns
    -------
    SweepReport
        Files: ``runs.csv``, ``status.csv``, ``confusion.csv``,
        ``by_<name>.csv`` per swept parameter, ``summary.txt``, ``map.png``
        (when two swept parameters enter Theorem 1).

    Raises
    ------
    SweepFileError
        No store in ``out``, or a map axis that was not swept.
    """
    import pandas as pd
    out = Path(out)
    with ResultStore(out, create=False) as store:
        spec = json.loads(store.meta("spec") or "{}")
        base_doc = store.meta("base_scenario")
    table = load_table(out)
    folder = Path(folder) if folder is not None else out / "report"
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    swept = [*spec.get("grid", {}), *spec.get("random", {})]
    files["runs"] = folder / "runs.csv"
    table.to_csv(files["runs"], index=False)
    status = table["status"].value_counts().rename_axis("status").rename("runs")
    files["status"] = folder / "status.csv"
    status.to_csv(files["status"])
    if "certified" not in table:
        table["certified"] = None
    if "bouncing" not in table:
        table["bouncing"] = None
    ct = confusion_table(table)
    files["confusion"] = folder / "confusion.csv"
    ct.to_csv(files["confusion"])
    aggregates = {}
    ok = table[table["status"] == "ok"].copy()
    metrics = [c for c in ("peak_force", "contact_losses", "bounces", "force_rms_settled", "Lambda") if c in ok]
    for name in swept:
        if name not in ok:
            continue
        key = ok[name] if name in spec.get("grid", {}) else pd.qcut(ok[name], q=min(10, max(1, ok[name].nunique())),
                                                                      duplicates="drop")
        agg = ok.groupby(key, observed=True).agg(
            runs=(name, "size"),
            bouncing=("bouncing", lambda s: s.dropna().astype(float).mean()),
            certified=("certified", lambda s: s.dropna().astype(float).mean()),
            **{f"mean_{m}": (m, "mean") for m in metrics})
        aggregates[name] = agg
        files[f"by_{name}"] = folder / f"by_{name}.csv"
        agg.to_csv(files[f"by_{name}"])
    axes = (x, y) if x and y else tuple(spec.get("map") or swept[:2])
    if x or y:
        if not (x and y):
            raise SweepFileError("give both --x and --y for the map")
        for a in (x, y):
            if a not in swept:
                raise SweepFileError(f"map axis `{a}` is not allowed; expected one of the swept "
                                     f"parameters: {', '.join(swept) or '(none)'}")
    text = _summary_text(spec, table, status, ct)
    if len(axes) == 2 and base_doc:
        png = folder / "map.png"
        note = _plot_sweep_map(table, _scenario_from_doc(json.loads(base_doc)), axes, swept, png, n_map)
        files["map"] = png
        if note:
            text += f"\nmap: {note}\n"
    files["summary"] = folder / "summary.txt"
    text += "\nwrote " + ", ".join(str(p) for p in files.values()) + "\n"
    files["summary"].write_text(text, encoding="utf-8")
    return SweepReport(table, ct, status, aggregates, files, text)


def _summary_text(spec, table, status, ct) -> str:
    import pandas as pd
    n = len(table)
    lines = [f"sweep {spec.get('name', '?')}: {n} runs of {spec.get('scenario', '?')} "
             f"({', '.join(f'{k} {v}' for k, v in status.items())})"]
    fixed = spec.get("fixed") or {}
    if fixed:
        lines.append("  fixed: " + ", ".join(f"{k} = {v:g}" for k, v in fixed.items()))
    for k, v in (spec.get("grid") or {}).items():
        lines.append(f"  grid {k}: {len(v)} values in [{min(v):g}, {max(v):g}]")
    for k, (lo, hi, log) in (spec.get("random") or {}).items():
        lines.append(f"  random {k}: {'log-' if log else ''}uniform on [{lo:g}, {hi:g}], "
                     f"{spec.get('samples')} samples, seed {spec.get('seed')}")
    lines.append("")
    lines.append("Theorem 1 vs simulated persistent bouncing (runs with status ok):")
    lines.append(ct.to_string())
    cb, cn = ct.loc["certified", "bouncing"], ct.loc["certified", "no bouncing"]
    nb, nn = ct.loc["not certified", "bouncing"], ct.loc["not certified", "no bouncing"]
    lines.append(f"  certified but bouncing after the transient: {cb} (Theorem 1 ii lets bouncing "
                 f"occur and decay; only i.a, i.b.* promise none)")
    if nb + nn:
        lines.append(f"  not certified yet no bouncing (conservatism): {nn} of {nb + nn} "
                     f"({100.0 * nn / (nb + nn):.1f} %)")
    if cb + cn:
        lines.append(f"  certified and no bouncing: {cn} of {cb + cn}")
    ok = table[(table["status"] == "ok") & table["bouncing"].notna()]
    if len(ok) and "condition" in ok:
        by = pd.crosstab(ok["condition"].fillna("n/a").rename("condition"),
                         ok["bouncing"].astype(bool).map({True: "bouncing", False: "no bouncing"})
                         .rename("simulation"))
        lines.append("By Theorem 1 condition (i.a, i.b.*: a visible eigenvector, bounceless; "
                     "ii: Lambda < 1, bouncing decays; none: not certified):")
        lines.append(by.to_string())
    unlabeled = int(((table["status"] == "ok") & table["bouncing"].isna()).sum())
    if unlabeled:
        lines.append(f"  {unlabeled} ok runs without a label (no contact, or too late for a settled window)")
    failed = table[table["status"].isin(FAILED_STATUSES)]
    if len(failed):
        lines.append("")
        lines.append(f"failed runs: {len(failed)}; first errors:")
        for _, r in failed.head(5).iterrows():
            lines.append(f"  {r['run_id']} {r['status']}: {r.get('error')}")
    el = table["elapsed"].dropna() if "elapsed" in table else []
    if len(el):
        lines.append(f"\ntime per run: median {np.median(el) * 1e3:.1f} ms, "
                     f"total {np.sum(el):.1f} s of worker time")
    return "\n".join(lines) + "\n"


def _plot_sweep_map(table, scenario, axes, swept, png, n_map) -> str | None:
    """Runs on the (x, y) plane over the certified region and the Λ = 1 contour.

    Returns a note when the Λ field cannot be drawn (the runs are still plotted).
    """
    from .stability import DESIGN_PARAMETERS, UNITS, stability_map
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    xn, yn = axes
    xs, ys = table[xn].astype(float), table[yn].astype(float)
    fig, ax = plt.subplots(figsize=(7.0, 5.2), constrained_layout=True)
    log = [v.min() > 0 and v.max() / v.min() > 5 for v in (xs, ys)]
    lims = []
    for v, lg in zip((xs, ys), log):  # 4 % margin so that the edge runs show whole
        lo, hi = v.min(), v.max()
        if lg:
            f = (hi / lo) ** 0.04
            lims.append((lo / f, hi * f))
        else:
            d = 0.04 * (hi - lo) or 0.04 * abs(hi) or 1.0
            lims.append((lo - d, hi + d))
    note = None
    title = f"{scenario.name}: simulated bouncing vs Theorem 1"
    if xn in DESIGN_PARAMETERS and yn in DESIGN_PARAMETERS and lims[0][0] > 0 and lims[1][0] > 0:
        sm = stability_map(scenario, (xn, *lims[0]), (yn, *lims[1]), n=n_map)
        gx, gy = np.geomspace(*lims[0], n_map), np.geomspace(*lims[1], n_map)
        lam = sm.data["Lambda"].to_numpy(dtype=float).reshape(n_map, n_map)
        guas = sm.data["guas"].to_numpy(dtype=float).reshape(n_map, n_map)
        if guas.any():
            ax.contourf(gx, gy, guas, levels=[0.5, 1.5], colors=["#d9ead3"])
            ax.fill_between([], [], color="#d9ead3", label="certified by Theorem 1")
        with np.errstate(invalid="ignore", divide="ignore"):
            ll = np.log(lam)
        if np.isfinite(ll).any() and np.nanmin(ll) < 0 < np.nanmax(ll):
            ax.contour(gx, gy, ll, levels=[0.0], colors="k", linewidths=1.8)
            ax.plot([], [], "k-", label=r"$\Lambda = 1$ (Theorem 1 ii)")
        others = [n for n in swept if n not in (xn, yn)]
        if others:
            title += f"\n(Λ at the base values of {', '.join(others)})"
    else:
        note = f"no Λ contour: {xn} and {yn} must both be positive Theorem 1 parameters"
    st = table["status"]
    groups = [
        ((st == "ok") & (table["bouncing"] == False), dict(marker="o", s=14, c="tab:blue",  # noqa: E712
                                                            label="simulated: no bouncing")),
        ((st == "ok") & (table["bouncing"] == True), dict(marker="x", s=24, c="tab:red",  # noqa: E712
                                                           label="simulated: persistent bouncing")),
        (st.isin(FAILED_STATUSES), dict(marker="^", s=22, c="0.4", label="failed run")),
    ]
    for sel, kw in groups:
        if sel.any():
            ax.scatter(xs[sel], ys[sel], linewidths=1.0, **kw)
    for lg, setter in zip(log, (ax.set_xscale, ax.set_yscale)):
        if lg:
            setter("log")
    ax.set_xlim(*lims[0])
    ax.set_ylim(*lims[1])
    ax.set_xlabel(f"{xn} [{UNITS.get(xn, '-')}]")
    ax.set_ylabel(f"{yn} [{UNITS.get(yn, '-')}]")
    ax.set_title(title, fontsize="small")
    ax.legend(loc="best", fontsize="x-small", framealpha=0.9)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return note
