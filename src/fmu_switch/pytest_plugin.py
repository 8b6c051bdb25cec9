"""pytest plugin of fmu_switch: test a plant FMU against the paper's criteria.

Registered through the ``pytest11`` entry point, so it is active in every
pytest run once fmu_switch is installed. It imports nothing heavy at load
time (fmpy, pandas and the analysis are imported by the fixtures that need
them), and adds:

Command-line options
    ``--plant-fmu PATH``
        the plant FMU under test (FMI 2.0/3.0 Co-Simulation); default the
        reference FMU of the scenario (rigid or compliant).
    ``--plant-map OURS=THEIRS``
        repeatable: our variable name -> the FMU's (``--plant-map x=arm.pos``).

Fixtures
    ``rigid_plant_fmu``, ``compliant_plant_fmu``
        paths of the reference FMUs shipped with the package.
    ``plant_fmu``
        a :class:`PlantUnderTest` (path, mapping, label) from the options.
    ``cosim``
        ``cosim(scenario="paper-fig3", **kw) -> DataFrame``: runs
        :func:`fmu_switch.simulate` on the plant under test (keywords as
        ``simulate``); results are cached per session, and each carries a
        run name in ``df.attrs["run"]`` used by the assertions.

Assertions (importable: ``from fmu_switch.pytest_plugin import ...``)
    :func:`assert_certified`, :func:`assert_no_contact_loss`,
    :func:`assert_force_rms_below`, :func:`assert_free_position_rms_below`,
    :func:`assert_run_ok`. A failure names the run, the time, the measured
    value and the bound, e.g.::

        AssertionError: run 'paper-fig2 @ 10000 Hz on RigidContact.fmu': contact lost at
        t = 0.1232 s, 23.7 ms after the first contact (t = 0.0995 s); bound: no contact
        loss after the first 20 ms (2 losses in all)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import pytest

__all__ = [
    "PlantUnderTest",
    "assert_certified",
    "assert_no_contact_loss",
    "assert_force_rms_below",
    "assert_free_position_rms_below",
    "assert_run_ok",
    "run_name",
]


@dataclass(frozen=True)
class PlantUnderTest:
    """The plant FMU the options select.

    Attributes
    ----------
    path : Path or None
        The FMU; ``None``: the scenario's reference FMU.
    mapping : dict
        Our variable names -> the FMU's.
    """

    path: Path | None = None
    mapping: Mapping[str, str] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """File name of the FMU, or "reference FMU"."""
        return self.path.name if self.path is not None else "reference FMU"


# -- options -----------------------------------------------------------------

def pytest_addoption(parser):
    group = parser.getgroup("fmu_switch", "fmu_switch: plant FMU under test")
    group.addoption("--plant-fmu", dest="fmu_switch_plant", metavar="PATH", default=None,
                    help="plant FMU to test (default: the reference FMU of each scenario)")
    group.addoption("--plant-map", dest="fmu_switch_map", action="append", default=[],
                    metavar="OURS=THEIRS",
                    help="map one of our variables to the plant FMU's name, e.g. x=arm.pos "
                         "(repeatable)")


_PLANT_KEY = pytest.StashKey[PlantUnderTest]()


def pytest_configure(config):
    # bad options end the run at once with a usage error (exit status 4)
    config.stash[_PLANT_KEY] = _plant_from_config(config)


def pytest_report_header(config):
    path = config.getoption("fmu_switch_plant", None)
    if path:
        maps = config.getoption("fmu_switch_map") or []
        return f"fmu_switch: plant FMU {path}" + (f" ({', '.join(maps)})" if maps else "")
    return None


def _plant_from_config(config) -> PlantUnderTest:
    raw = config.getoption("fmu_switch_plant", None)
    items = config.getoption("fmu_switch_map", None) or []
    mapping = {}
    if items:
        from .errors import ParameterError
        from .interface import parse_mapping
        try:
            mapping = parse_mapping(items)
        except ParameterError as exc:
            raise pytest.UsageError(f"--plant-map: {exc}") from None
    if raw is None:
        return PlantUnderTest(None, mapping)
    path = Path(raw).expanduser()
    if not path.is_absolute():
        path = Path(config.invocation_params.dir) / path
    if not path.is_file():
        raise pytest.UsageError(f"--plant-fmu: {raw} does not exist")
    return PlantUnderTest(path.resolve(), mapping)


# -- fixtures ----------------------------------------------------------------

@pytest.fixture(scope="session")
def rigid_plant_fmu() -> Path:
    """Path of the reference FMU of the rigid plant (1)-(2) (FMI 2.0)."""
    from .interface import reference_fmu
    return reference_fmu("RigidContact")


@pytest.fixture(scope="session")
def compliant_plant_fmu() -> Path:
    """Path of the reference FMU of the compliant-wrist plant (15), (2) (FMI 2.0)."""
    from .interface import reference_fmu
    return reference_fmu("CompliantContact")


@pytest.fixture(scope="session")
def plant_fmu(pytestconfig) -> PlantUnderTest:
    """The plant under test: ``--plant-fmu`` and ``--plant-map``, or the reference FMU."""
    return pytestconfig.stash[_PLANT_KEY]


def run_name(df) -> str:
    """The name of a run, as the assertions print it.

    Parameters
    ----------
    df : pandas.DataFrame
        A co-simulation result; ``attrs["run"]`` when the ``cosim`` fixture made it.
    """
    a = getattr(df, "attrs", {}) or {}
    if "run" in a:
        return a["run"]
    fmu = Path(a["fmu"]).name if a.get("fmu") else "?"
    rate = f" @ {a['rate']:g} Hz" if a.get("rate") else ""
    return f"{a.get('scenario', '?')}{rate} on {fmu}"


@pytest.fixture(scope="session")
def cosim(plant_fmu):
    """``cosim(scenario="paper-fig3", **kw)``: co-simulate on the plant under test.

    Keywords are those of :func:`fmu_switch.simulate` (``rate``, ``t_end``,
    ``overrides``, ``measurement``, ...); ``fmu`` and ``mapping`` default to
    the plant under test. Results are cached for the session (treat them as
    read-only).
    """
    cache: dict = {}

    def run(scenario: str = "paper-fig3", **kw):
        from .arm.kinds import arm_kind
        from .simulation import simulate
        if arm_kind(scenario) is None:        # an arm scenario runs on its own arm FMU
            kw.setdefault("fmu", plant_fmu.path)
            kw.setdefault("mapping", plant_fmu.mapping)
        key = (str(scenario), repr(sorted((k, repr(v)) for k, v in kw.items())))
        if key not in cache:
            df = simulate(scenario, **kw)
            fmu = Path(df.attrs["fmu"]).name
            extra = ""
            if kw.get("overrides"):
                extra = " [" + ", ".join(f"{k}={v:g}" for k, v in dict(kw["overrides"]).items()) + "]"
            df.attrs["run"] = f"{df.attrs['scenario']}{extra} @ {df.attrs['rate']:g} Hz on {fmu}"
            cache[key] = df
        return cache[key]

    return run


# -- assertions --------------------------------------------------------------

def _window(df):
    windows = df.attrs.get("contact_windows") or []
    if not windows:
        raise AssertionError(f"run {run_name(df)!r}: the scenario has no intended contact window")
    return windows[0]


def assert_run_ok(df) -> None:
    """The run reached its end (no FMU error, no divergence).

    Parameters
    ----------
    df : pandas.DataFrame
        A co-simulation result (``cosim`` fixture or :func:`fmu_switch.simulate`).
    """
    __tracebackhide__ = True
    from .status import RunStatus
    a = df.attrs
    if a.get("status", RunStatus.OK) != RunStatus.OK:
        raise AssertionError(f"run {run_name(df)!r}: stopped ({a['status']}) at t = "
                             f"{a.get('stopped_at')} s: {a.get('error')}")


def assert_certified(scenario="paper-fig5", overrides: Mapping[str, Any] | None = None):
    """The design is certified by Theorem 1 (GUAS of the worst-case system (10)).

    Parameters
    ----------
    scenario : str, Scenario or DataFrame
        A scenario, its name, or a co-simulation result (its parameters are used);
        for an arm scenario (``"planar-press"``) Theorem 1 with ``M = Lambda_n``
        at the configuration where the profile meets the wall.
    overrides : mapping, optional
        Flat parameter overrides.

    Returns
    -------
    StabilityResult
        On success, for further checks.
    """
    __tracebackhide__ = True
    from .arm.kinds import arm_kind
    from .params import load_scenario
    from .stability import analyze
    name = None
    if hasattr(scenario, "attrs"):
        name = run_name(scenario)
        params = {k: v for k, v in scenario.attrs["parameters"].items() if v is not None}
        arm = arm_kind(scenario.attrs["scenario"])
        if arm is not None:
            scenario = arm.load(scenario.attrs["scenario"],
                                overrides={k: v for k, v in params.items() if k in arm.parameters()})
        else:
            base = load_scenario(scenario.attrs["scenario"])
            wrist = base.wrist is not None
            keep = {k: v for k, v in params.items() if wrist or k not in ("M_t", "k_t", "b_t", "x_t0", "v_t0")}
            scenario = base.with_overrides(keep)
    arm = arm_kind(scenario)
    if arm is not None:     # an arm: its 1-DOF model with M = Lambda_n where the profile meets the wall
        sc = arm.load(scenario, overrides=overrides).one_dof()
    else:
        sc = load_scenario(scenario, overrides=overrides)
    r = analyze(sc, check=False)
    if not r.guas:
        lam = "n/a" if r.Lambda is None else f"{r.Lambda:.4g}"
        label = name or sc.name + (f" [{', '.join(f'{k}={v:g}' for k, v in (overrides or {}).items())}]"
                                   if overrides else "")
        raise AssertionError(
            f"design {label!r} is not certified by Theorem 1: Lambda = {lam}, bound: Lambda < 1 "
            f"or a visible eigenvector (K1 = {r.K1:.4g}, B1 = {r.B1:.4g}, K2 = {r.K2:.4g}, "
            f"B2 = {r.B2:.4g}). {r.explanation}")
    return r


def assert_no_contact_loss(df, after_ms: float = 20.0) -> None:
    """No contact loss later than ``after_ms`` after the first contact, within the intended window.

    Contact is the plant's: ``x > 0`` (``x_t > 0`` with a wrist), as in
    :func:`fmu_switch.metrics.plant_contact`.

    Parameters
    ----------
    df : pandas.DataFrame
        A co-simulation result.
    after_ms : float
        Losses in the first ``after_ms`` milliseconds after the first contact
        (the impact transient) are allowed [ms].
    """
    __tracebackhide__ = True
    from .metrics import contact_losses, plant_contact
    assert_run_ok(df)
    a, b = _window(df)
    t = df["time"].to_numpy()
    c = plant_contact(df)
    if not c.any():
        raise AssertionError(f"run {run_name(df)!r}: never in contact (intended window "
                             f"{a:.4g}..{b:.4g} s); bound: no contact loss after the first "
                             f"{after_ms:g} ms of contact")
    first = float(t[c.argmax()])
    losses = contact_losses(t, c, first, b)
    late = losses[losses > first + after_ms * 1e-3]
    if late.size:
        t_loss = float(late[0])
        raise AssertionError(
            f"run {run_name(df)!r}: contact lost at t = {t_loss:.6g} s, "
            f"{(t_loss - first) * 1e3:.1f} ms after the first contact (t = {first:.6g} s); "
            f"bound: no contact loss after the first {after_ms:g} ms "
            f"({losses.size} loss{'es' if losses.size != 1 else ''} in all before t = {b:.4g} s)")


def assert_force_rms_below(df, bound: float, after_ms: float = 20.0) -> float:
    """RMS of ``F_e - F_d`` over the intended contact window, after ``after_ms``, below ``bound`` [N].

    Parameters
    ----------
    df : pandas.DataFrame
        A co-simulation result.
    bound : float
        Largest allowed RMS [N] (strict).
    after_ms : float
        Start of the evaluated part after the window opens [ms] (impact transient).

    Returns
    -------
    float
        The measured RMS [N].
    """
    __tracebackhide__ = True
    import numpy as np
    from .metrics import force_tracking_error
    assert_run_ok(df)
    a, b = _window(df)
    t, err = force_tracking_error(df, (a, b), after_ms * 1e-3)
    rms = float(np.sqrt(np.mean(err ** 2))) if err.size else float("nan")
    if not rms < bound:
        k = int(np.argmax(np.abs(err))) if err.size else 0
        worst = f"; largest |F_e - F_d| = {abs(err[k]):.4g} N at t = {t[k]:.6g} s" if err.size else ""
        raise AssertionError(
            f"run {run_name(df)!r}: force-tracking RMS = {rms:.4g} N over t = "
            f"{a + after_ms * 1e-3:.4g}..{b:.4g} s, bound: below {bound:g} N{worst}")
    return rms


def assert_free_position_rms_below(df, bound: float) -> float:
    """RMS of ``x - x_d`` in free motion (outside the intended contact window) below ``bound`` [m].

    Parameters
    ----------
    df : pandas.DataFrame
        A co-simulation result.
    bound : float
        Largest allowed RMS [m] (strict).

    Returns
    -------
    float
        The measured RMS [m].
    """
    __tracebackhide__ = True
    import numpy as np
    from .metrics import free_position_error
    assert_run_ok(df)
    t, err = free_position_error(df, _window(df))
    rms = float(np.sqrt(np.mean(err ** 2)))
    if not rms < bound:
        k = int(np.argmax(np.abs(err)))
        raise AssertionError(
            f"run {run_name(df)!r}: position tracking RMS in free motion = {rms:.4g} m, "
            f"bound: below {bound:g} m; largest |x - x_d| = {abs(err[k]):.4g} m at "
            f"t = {t[k]:.6g} s")
    return rms
