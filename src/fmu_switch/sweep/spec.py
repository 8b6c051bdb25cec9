"""Sweep files: a base scenario and the parameters to vary, expanded into runs.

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
"""

from __future__ import annotations

import itertools
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import numpy as np

from ..errors import ParameterError, SweepFileError
from ..params import PARAMETER_NAMES, Scenario, is_finite_number, load_scenario

__all__ = ["SweepSpec", "RunSpec", "SweepFileError", "load_sweep", "sweep_from_dict", "SWEEPABLE", "MAX_RUNS"]

#: the most runs a sweep may plan. The plan (every run's parameters, scenario and id)
#: is built in the submitting process before the first run, about 1.3 kB a run
#: (1.26 GB measured for 1e6 runs), so the limit keeps a client under ~3 GB; a
#: count beyond it is refused with the numbers before anything is built or written
MAX_RUNS = 2_000_000

#: names a sweep may vary or set: every scenario parameter and the run settings
SWEEPABLE = tuple(sorted([*PARAMETER_NAMES, "rate", "t_end", "t0"]))
_TOP_KEYS = ("name", "description", "scenario", "rate", "t_end", "fmu", "switch_on", "controller", "batch",
             "set", "grid", "random", "map")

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
    controller : str or None
        A user's law as ``"module:function"`` or ``"file.py:function"``
        (a ``.py`` path relative to the sweep file), loaded on each worker;
        ``None``: the paper's (3a)/(3b).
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
    controller: str | None = None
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
                "controller": self.controller,
                "batch": self.batch, "map": list(self.map_axes) if self.map_axes else None,
                "source": self.source, "runs": len(self)}


def _number(source, where, value) -> float:
    if not is_finite_number(value):
        raise SweepFileError(f"{source}: {where} must be a finite number; found {value!r}")
    return float(value)


def _name(source, table, name, allowed=SWEEPABLE) -> str:
    if name not in allowed:
        raise SweepFileError(f"{source}: unknown parameter `{name}` in [{table}]; allowed: "
                             + ", ".join(allowed))
    return name


def _arm_sweepable(kind) -> tuple[str, ...]:
    """What an arm sweep may vary: the arm scenario's flat parameters and the run's times."""
    return tuple(sorted({*kind.parameters(), "rate", "t_end", "t0"}))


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
    # the count first, from the tables' sizes as written: a plan too large is refused before
    # its values are read or the base scenario (and the arms' code) is loaded
    raw_grid, raw_random = doc.get("grid"), doc.get("random")
    if isinstance(raw_grid, dict) or isinstance(raw_random, dict):
        samples_raw = raw_random.get("samples", 0) if isinstance(raw_random, dict) else 0
        _check_count(source, {n: _grid_size(v) for n, v in (raw_grid or {}).items()}
                     if isinstance(raw_grid, dict) else {},
                     samples_raw if isinstance(samples_raw, int) and not isinstance(samples_raw, bool)
                     and samples_raw > 0 else 0)
    from ..arm.kinds import arm_kind
    from ..params import scenario_names
    if scen not in scenario_names() and not Path(scen).is_absolute():   # shipped names include the arms'
        scen = str(base_dir / scen)
    arm = arm_kind(scen)                 # planar-press, panda-press: their own parameters and master
    allowed = _arm_sweepable(arm) if arm else SWEEPABLE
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
        fixed[_name(source, "set", name, allowed)] = _number(source, f"[set] `{name}`", value)
    grid = {_name(source, "grid", n, allowed): _grid_values(source, n, v) for n, v in tables["grid"].items()}
    rand_tab = dict(tables["random"])
    samples = rand_tab.pop("samples", None)
    seed = rand_tab.pop("seed", 0)
    random = {_name(source, "random", n, allowed): _random_range(source, n, v) for n, v in rand_tab.items()}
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
    controller = doc.get("controller")
    if controller is not None:
        from ..controller import load_law
        if not isinstance(controller, str):
            raise SweepFileError(f"{source}: `controller` must be a string \"module:function\"; found {controller!r}")
        where, sep, rest = controller.rpartition(":")
        if sep and where.endswith(".py") and not Path(where).is_absolute():
            controller = f"{base_dir / where}:{rest}"
        try:
            load_law(controller)                 # importable here; the workers load it again
        except ParameterError as exc:
            raise SweepFileError(f"{source}: {exc}") from None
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
    if arm and (controller is not None or switch_on != "x"):
        key = "controller" if controller is not None else "switch_on"
        raise SweepFileError(f"{source}: `{key}` is not allowed in a sweep of an arm scenario (its master "
                             "runs the paper's law along the normal, switching on x_n)")
    try:
        if arm:
            base = arm.load(scen, overrides=fixed)
        else:
            base = load_scenario(scen, overrides=fixed)
    except ParameterError as exc:
        raise SweepFileError(f"{source}: {exc}") from None
    spec = SweepSpec(name=str(name), scenario=base, fixed=fixed, grid=grid, random=random,
                     samples=int(samples or 0), seed=int(seed), fmu=fmu, switch_on=switch_on,
                     controller=controller, batch=batch, map_axes=axes, source=source, text=text,
                     description=str(doc.get("description", "")))
    _check_runs(spec)
    return spec


def _grid_size(value) -> int:
    """Values of a [grid] entry as written (1 where the entry is malformed: its own check says why)."""
    if isinstance(value, list):
        return max(len(value), 1)
    if isinstance(value, dict):
        num = value.get("num")
        if isinstance(num, int) and not isinstance(num, bool) and num >= 1:
            return num
    return 1


def _check_count(source: str, sizes: Mapping[str, int], samples: int) -> None:
    """Refuse a sweep of more than :data:`MAX_RUNS` runs, with its count, before it is expanded."""
    count = math.prod(sizes.values()) * (samples or 1)
    if count > MAX_RUNS:
        parts = " x ".join(f"{n} {k:,}" for n, k in sizes.items())
        if samples:
            parts = f"{parts} x {samples:,} random samples" if parts else f"{samples:,} random samples"
        raise SweepFileError(f"{source}: {count:,} runs ({parts}) exceed the limit of {MAX_RUNS:,} runs a "
                             f"sweep may plan (its plan is built in memory, about 1.3 kB a run); "
                             f"coarsen the grid or split the sweep")


def _check_runs(spec: SweepSpec) -> None:
    from ..cosim import step_count
    seen = set()
    points = spec.points()
    for i, p in enumerate(points, start=1):          # runs are numbered from 1, as in the docs
        try:
            sc = spec.scenario_for(p)
            key = (sc.t0, sc.t_end, sc.rate)
            if key not in seen:
                step_count(*key)
                seen.add(key)
        except ParameterError as exc:
            vals = ", ".join(f"{k} = {v:g}" for k, v in p.items())
            raise SweepFileError(f"{spec.source}: run {i} of {len(points)} ({vals}): {exc}") from None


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
