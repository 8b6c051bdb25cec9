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

__all__ = ["SweepSpec", "RunSpec", "SweepFileError", "load_sweep", "sweep_from_dict", "SWEEPABLE", "MAX_RUNS",
           "EAGER_CHECK_RUNS"]

#: the most runs a sweep may plan. The plan streams (run i computed from i, a chunk at a
#: time), so the client's memory does not grow with the count; what does is the store, about
#: 1 kB a run (100 GB at the limit), and the submitting process's planning, 36 us a run
#: (an hour at the limit). A count beyond it is refused with the numbers before anything is
#: built or written
MAX_RUNS = 100_000_000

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
    description : str
        What the sweep is for.
    controller_provenance : dict or None
        Where the law comes from (:func:`fmu_switch.provenance.law_provenance`
        of ``controller``, loaded once here): its arguments and source hash.
    scenario_source : str
        The base scenario as the file names it: a shipped name or a resolved path.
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
    controller_provenance: dict | None = None
    scenario_source: str = ""

    @property
    def controller_sha256(self) -> str | None:
        """SHA-256 of the law's source file (None for the paper's law)."""
        return (self.controller_provenance or {}).get("source_sha256")

    @property
    def controller_identity(self) -> str | None:
        """The law as written and the SHA-256 of its source: part of every run id (an edited law is a new run)."""
        if self.controller is None:
            return None
        return f"{self.controller}#source-sha256={self.controller_sha256}"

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
        every grid point. Built from :meth:`points_range`, whole; a large sweep
        reads its runs in chunks instead (:meth:`iter_points`).
        """
        return self.points_range(0, len(self))

    def point(self, index: int) -> dict:
        """The swept values of run ``index`` (0-based), computed from the index alone.

        Parameters
        ----------
        index : int
            Position in the expansion, ``0 <= index < len(self)``.
        """
        return self.points_range(index, index + 1)[0]

    def iter_points(self, chunk: int = 4096):
        """``(start, points)`` for consecutive chunks of the expansion, in order.

        Parameters
        ----------
        chunk : int
            Runs per chunk; memory is that of one chunk whatever the run count.
        """
        n = len(self)
        for start in range(0, n, chunk):
            yield start, self.points_range(start, min(start + chunk, n))

    def points_range(self, start: int, stop: int) -> list[dict]:
        """The swept values of runs ``start .. stop - 1``, computed from their indices.

        Run ``i`` is grid point ``i // samples`` (the product in file order, the
        last entry fastest, as ``itertools.product``) crossed with draw
        ``i % samples``. Draw ``j`` of the ``k``-th random parameter is number
        ``k * samples + j`` of the seed's PCG64 stream (each uniform double takes
        one 64-bit output), reached by ``advance`` without drawing the ones
        before it, so any range costs its own size.

        Parameters
        ----------
        start, stop : int
            ``0 <= start <= stop <= len(self)``.

        Raises
        ------
        IndexError
            A range outside the expansion.
        """
        n = len(self)
        if not (0 <= start <= stop <= n):
            raise IndexError(f"runs {start}..{stop - 1} are outside this sweep's 0..{n - 1}")
        if start == stop:
            return []
        samples = self.samples if self.random else 1
        idx = np.arange(start, stop, dtype=np.int64)
        g, r = np.divmod(idx, samples)
        cols: list[list] = []
        if self.grid:
            subs = np.unravel_index(g, tuple(len(v) for v in self.grid.values()))
            cols += [[values[j] for j in k.tolist()] for values, k in zip(self.grid.values(), subs)]
        if self.random:
            if stop - start >= samples:                 # the range holds every draw
                spans = [(0, samples)]
            elif r[-1] >= r[0]:                         # one stretch of draws
                spans = [(int(r[0]), int(r[-1]) + 1)]
            else:                                       # the end of one grid point's draws, the start of the next's
                spans = [(int(r[0]), samples), (0, int(r[-1]) + 1)]
            for k in range(len(self.random)):
                u = np.concatenate([self._draws(k, a, b - a) for a, b in spans])
                pos = r - spans[0][0] if len(spans) == 1 else np.where(r >= spans[0][0], r - spans[0][0],
                                                                       r + (samples - spans[0][0]))
                cols.append(u[pos].tolist())
        if not cols:                                    # nothing swept: one run of the base scenario
            return [{} for _ in range(stop - start)]
        names = self.swept
        return [dict(zip(names, vals)) for vals in zip(*cols)]

    def _draws(self, k: int, first: int, count: int) -> np.ndarray:
        """Draws ``first .. first + count - 1`` of the ``k``-th random parameter, transformed."""
        lo, hi, log = self.random[list(self.random)[k]]
        bits = np.random.PCG64(self.seed)
        bits.advance(k * self.samples + first)
        u = np.random.Generator(bits).random(count)
        return np.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log else lo + u * (hi - lo)

    def scenario_for(self, params: Mapping[str, float]) -> Scenario:
        """The scenario of one run."""
        return self.scenario.with_overrides(params)

    def to_dict(self) -> dict:
        """JSON-ready description (kept in the store's meta table)."""
        return {"name": self.name, "scenario": self.scenario.name, "fixed": self.fixed,
                "grid": self.grid, "random": {k: list(v) for k, v in self.random.items()},
                "samples": self.samples, "seed": self.seed,
                "fmu": None if self.fmu is None else str(self.fmu), "switch_on": self.switch_on,
                "controller": self.controller, "controller_sha256": self.controller_sha256,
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
    controller, controller_provenance = doc.get("controller"), None
    if controller is not None:
        from ..controller import load_law
        if not isinstance(controller, str):
            raise SweepFileError(f"{source}: `controller` must be a string \"module:function\"; found {controller!r}")
        where, sep, rest = controller.rpartition(":")
        if sep and where.endswith(".py") and not Path(where).is_absolute():
            controller = f"{base_dir / where}:{rest}"
        try:
            law = load_law(controller)           # importable here; the workers load it again
        except ParameterError as exc:
            raise SweepFileError(f"{source}: {exc}") from None
        from ..provenance import law_provenance
        controller_provenance = law_provenance(law)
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
        if str(exc.where or "").startswith("overrides["):     # from this file: its [set] table or top key
            where = f"`{exc.name}`" if exc.name in ("rate", "t_end") and exc.name in doc else "[set]"
            exc = ParameterError(exc.name, exc.value, exc.allowed, where=where)
        raise SweepFileError(f"{source}: {exc}") from None
    spec = SweepSpec(name=str(name), scenario=base, fixed=fixed, grid=grid, random=random,
                     samples=int(samples or 0), seed=int(seed), fmu=fmu, switch_on=switch_on,
                     controller=controller, batch=batch, map_axes=axes, source=source, text=text,
                     description=str(doc.get("description", "")), controller_provenance=controller_provenance,
                     scenario_source=scen)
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
                             f"sweep may plan (its store takes about 1 kB a run); "
                             f"coarsen the grid or split the sweep")


#: sweeps up to this many runs have every run's scenario built and checked at load (80 us a run);
#: larger ones have each swept value checked once, which is exact for the 1-DOF scenarios, whose
#: bounds are each on one value (the run times' joint ones are checked per combination)
EAGER_CHECK_RUNS = 10_000
_RUN_NAMES = ("rate", "t_end", "t0")


def _check_runs(spec: SweepSpec) -> None:
    """Refuse a sweep with a run whose scenario is not valid, naming the first such run."""
    n = len(spec)
    if n <= EAGER_CHECK_RUNS or hasattr(spec.scenario, "one_dof") or set(spec.random) & set(_RUN_NAMES):
        families: set = set()
        for start, pts in spec.iter_points():
            for i, p in enumerate(pts, start=start):
                _check_run(spec, i, p, families)
        return
    first = _first_bad_run(spec)
    if first is not None:
        _check_run(spec, first, spec.point(first), set())


def _first_bad_run(spec: SweepSpec) -> int | None:
    """Index of the first run with a value out of range, from each swept value checked once.

    A run is bad when one of its values is (the bounds are each on one value),
    so the first bad run is the one that meets the earliest bad value of some
    axis with the other axes at their first values; a random range is good when
    both its ends are; the run times are checked per combination of their values.
    """
    from ..cosim import step_count
    samples = spec.samples if spec.random else 1
    sizes = [len(v) for v in spec.grid.values()]
    strides = [math.prod(sizes[k + 1:]) * samples for k in range(len(sizes))]
    base = spec.scenario

    def ok(overrides) -> bool:
        try:
            sc = base.with_overrides(overrides)
            step_count(sc.t0, sc.t_end, sc.rate)
        except ParameterError:
            return False
        return True

    bad = []
    for k, (name, values) in enumerate(spec.grid.items()):
        if name not in _RUN_NAMES:
            bad += [j * strides[k] for j, v in enumerate(values) if not ok({name: v})][:1]
    for k, (name, (lo, hi, _)) in enumerate(spec.random.items()):
        if ok({name: lo}) and ok({name: hi}):
            continue
        for first in range(0, samples, 4096):
            vals = spec._draws(k, first, min(4096, samples - first)).tolist()
            found = [first + j for j, v in enumerate(vals) if not ok({name: v})][:1]
            if found:
                bad += found
                break
    times = [(k, name) for k, name in enumerate(spec.grid) if name in _RUN_NAMES]
    for combo in itertools.product(*(range(sizes[k]) for k, _ in times)):
        if not ok({name: spec.grid[name][j] for (_, name), j in zip(times, combo)}):
            bad.append(sum(j * strides[k] for (k, _), j in zip(times, combo)))
    return min(bad) if bad else None


def _check_run(spec: SweepSpec, index: int, point: dict, families: set) -> None:
    from ..cosim import step_count
    try:
        sc = spec.scenario_for(point)
        key = (sc.t0, sc.t_end, sc.rate)
        if key not in families:
            step_count(*key)
            families.add(key)
    except ParameterError as exc:                    # runs are numbered from 1, as in the docs
        if not point:                                # nothing swept: the file's own values
            raise SweepFileError(f"{spec.source}: {exc}") from None
        vals = ", ".join(f"{k} = {v:g}" for k, v in point.items())
        raise SweepFileError(f"{spec.source}: run {index + 1} of {len(spec)} ({vals}): {exc}") from None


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
