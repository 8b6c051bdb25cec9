"""Modelica sources and C reference FMUs kept in step (issue 2, item 5).

What is checked, with rumoca (a Modelica compiler in Rust with a Python API,
``rumoca==0.10.2``; no OpenModelica needed):

1. every model of ``modelica/FmuSwitch`` compiles and is balanced
   (equations = unknowns, asserted against the counts below);
2. the plants' causal interface (names, causalities, units, quantities,
   defaults, lower bounds) is the
   one the project relies on, and equals the reference FMUs'
   ``modelDescription.xml``;
3. the closed test models ``FmuSwitch.Tests.RigidDrop`` / ``CompliantDrop``
   (plant driven by ``F_c(t) = F0 + F1*sin(2*pi*f*t)``, several makes and
   breaks of contact) simulated by rumoca agree with an independent
   event-located solution of eqs. (1), (2), (15) (scipy), and with the
   reference FMUs driven by the same force.

Accuracy. rumoca's default solver settings (``auto``: rtol = atol = 1e-6)
give errors of about 1 % of the peak velocity in the drop; with the RK45
solver (``solver="rk-like"``), rtol = 1e-10, atol = 1e-12 and its state-event
location the error at every output point is below 1e-7 of each signal's peak
(measured 3.6e-8 for v and F_e, 2.4e-9 for x, ~5e-11 for the compliant
plant). That bound, ``TOL_RUMOCA``, is what rumoca is held to against the
independent solution.

Against the FMU, three errors add up: rumoca's (< 1e-7 of the peak), the
FMU's (at most 1e-6 of the peak against an exact solution by its contract,
issue 2 item 4; measured ~1e-11 with a constant force), and the zero-order
hold of ``F_c`` over each communication step h on the FMU side. The held
value is the exact mean of ``F_c`` over the step, so the hold error is
O(h^2): measured 2.8e-5, 1.1e-6, 2.8e-7, 7e-8, 1.8e-8 of the peak velocity
at h = 1e-4, 2e-5, 1e-5, 5e-6, 2.5e-6 s. With h = 2.5e-6 s it stays below
rumoca's error; ``TOL_FMU = 1.2e-6`` is the sum of the three bounds
(1e-7 + 1e-6 + 1e-7). Measured rumoca vs FMU: <= 4e-8 (rigid) and
<= 2e-8 (compliant) of the peak.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

rumoca = pytest.importorskip("rumoca")

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "modelica" / "FmuSwitch"
PACKAGE = PACKAGE_DIR / "package.mo"
FMU_DIR = ROOT / "fmus"

#: rumoca's RK45 settings for the accuracy checks.
SIM_CONFIG = dict(solver="rk-like", rtol=1e-10, atol=1e-12)
#: output grid of the rumoca runs [s] and run length [s]
DT_OUT = 1e-4
T_END = 0.3
#: communication step of the FMU co-simulation [s]: small enough that the
#: zero-order hold of F_c costs less than rumoca's error (see above)
H_FMU = 2.5e-6
#: max error / peak of the signal, rumoca vs independent solution
TOL_RUMOCA = 1e-7
#: max error / peak of the signal, rumoca vs reference FMU:
#: TOL_RUMOCA + the FMU's own bound (1e-6) + the hold error bound (1e-7)
TOL_FMU = 1.2e-6

# Balance as rumoca 0.10.2 counts it: (equations, unknowns, states). rumoca
# keeps a connector alias of a differentiated position as an extra state
# (e.g. ``wall.flange.s`` beside ``arm.x``): 3 states in RigidContact for the
# 2 of eq. (1), 6 in CompliantContact for the 4 of eq. (15). The counts are
# pinned so that an added or lost equation shows up here.
STRUCTURE = {
    "FmuSwitch.Components.Manipulator": (4, 4, 2),
    "FmuSwitch.Components.KelvinVoigtWall": (3, 3, 1),
    "FmuSwitch.Components.CompliantWrist": (7, 7, 3),
    "FmuSwitch.Components.HuntCrossleyWall": (4, 4, 1),
    "FmuSwitch.Components.FrictionManipulator": (5, 5, 2),
    "FmuSwitch.Plants.HuntCrossleyContact": (12, 12, 3),
    "FmuSwitch.Plants.FrictionContact": (12, 12, 3),
    "FmuSwitch.Plants.CompliantHuntCrossleyContact": (22, 22, 6),
    "FmuSwitch.Plants.CompliantFrictionContact": (22, 22, 6),
    "FmuSwitch.Plants.RigidContact": (11, 11, 3),
    "FmuSwitch.Plants.CompliantContact": (21, 21, 6),
    "FmuSwitch.Tests.RigidDrop": (12, 12, 3),
    "FmuSwitch.Tests.CompliantDrop": (22, 22, 6),
    "FmuSwitch.Examples.PaperFig2": (16, 16, 3),
    "FmuSwitch.Examples.PaperFig3": (16, 16, 3),
    "FmuSwitch.Examples.PaperFig5": (26, 26, 6),
    # the planar arm (its own checks against scipy: tests/test_arm_modelica.py)
    "FmuSwitch.Arms.PlanarArm": (21, 21, 4),
    "FmuSwitch.Arms.PlanarArmPush": (23, 23, 4),
}

# The causal interface: name -> (causality, unit, default). Defaults are the
# paper's examples (Sec. II and the Fig. 5 wrist design).
RIGID_INTERFACE = {
    "F_c": ("input", "N", None),
    "x": ("output", "m", None),
    "v": ("output", "m/s", None),
    "F_e": ("output", "N", None),
    "M": ("parameter", "kg", 1.0),
    "b": ("parameter", "N.s/m", 0.0),
    "k_e": ("parameter", "N/m", 1e6),
    "b_e": ("parameter", "N.s/m", 10.0),
    "x0": ("parameter", "m", -0.01),
    "v0": ("parameter", "m/s", 0.0),
    "x_limit": ("parameter", "m", 1e4),
}
COMPLIANT_INTERFACE = {
    **RIGID_INTERFACE,
    "x_t": ("output", "m", None),
    "v_t": ("output", "m/s", None),
    "F_t": ("output", "N", None),
    "M_t": ("parameter", "kg", 0.05),
    "k_t": ("parameter", "N/m", 5e4),
    "b_t": ("parameter", "N.s/m", 171.0),
    "x_t0": ("parameter", "m", -0.01),
    "v_t0": ("parameter", "m/s", 0.0),
}
INTERFACES = {"RigidContact": RIGID_INTERFACE, "CompliantContact": COMPLIANT_INTERFACE}
#: parameters that must carry a lower bound min = 0 (physical range)
NONNEGATIVE = {"M", "b", "k_e", "b_e", "M_t", "k_t", "b_t", "x_limit"}


def load(model: str):
    """Compile ``model`` from the package with a fresh rumoca session.

    One session per model: rumoca 0.10.2 reports "Duplicate class" when a
    session that was given ``roots`` loads the package file again.
    """
    return rumoca.Session().load(str(PACKAGE), model=model)


def package_models() -> set[str]:
    """Every ``model`` declared in the package files, by full name."""
    found = set()
    for path in PACKAGE_DIR.glob("*.mo"):
        sub = "" if path.name == "package.mo" else "." + path.stem
        for m in re.finditer(r"^\s*(?:partial\s+)?model\s+(\w+)", path.read_text(), re.M):
            found.add(f"FmuSwitch{sub}.{m.group(1)}")
    return found


# --------------------------------------------------------------------------
# 1. parse, check, balance
# --------------------------------------------------------------------------

def test_package_validates_without_errors():
    diags = rumoca.validate(str(PACKAGE))
    errors = [d for d in diags if d.level == "error"]
    assert not errors, "\n".join(map(str, errors))


def test_package_order_lists_every_subpackage():
    order = (PACKAGE_DIR / "package.order").read_text().split()
    files = sorted(p.stem for p in PACKAGE_DIR.glob("*.mo") if p.name != "package.mo")
    assert sorted(order) == files


def test_every_model_is_checked():
    assert package_models() == set(STRUCTURE)


@pytest.mark.parametrize("model", sorted(STRUCTURE))
def test_model_is_balanced(model):
    st = load(model).structure()
    n_eq, n_unknowns, n_states = STRUCTURE[model]
    assert st.is_balanced and st.is_matched, st
    assert st.n_equations == st.n_unknowns, st
    assert (st.n_equations, st.n_unknowns, st.n_states) == (n_eq, n_unknowns, n_states), st
    assert st.n_algebraic_loops == 0, st


def test_no_modelica_standard_library():
    """Self-contained: no reference to the MSL outside strings and comments
    (a ``uses(Modelica(...))`` annotation or any ``Modelica.*`` name)."""
    for path in PACKAGE_DIR.glob("*.mo"):
        code = re.sub(r'"(?:[^"\\]|\\.)*"', '""', path.read_text())
        code = re.sub(r"//[^\n]*|/\*.*?\*/", "", code, flags=re.S)
        assert not re.search(r"\bModelica\s*[.(]", code), path


def equation_lines(text: str) -> list[str]:
    """The statement lines of every ``equation`` section (no asserts)."""
    lines, inside = [], False
    for line in text.splitlines():
        word = line.strip()
        if word == "equation":
            inside = True
        elif inside and (word.startswith(("end ", "annotation")) or not word):
            inside = False
        elif inside and not word.startswith(("assert(", "//")):
            lines.append(word)
    return lines


def test_every_equation_carries_its_paper_number():
    tags = set()
    for name in ("Components.mo", "Plants.mo", "Tests.mo"):
        lines = equation_lines((PACKAGE_DIR / name).read_text())
        assert lines, name
        for line in lines:
            tag = re.search(r"//\s*\((1|2|15[abc])\)", line)
            assert tag, f"{name}: untagged equation: {line}"
            tags.add(tag.group(1))
    assert tags == {"1", "2", "15a", "15b", "15c"}


def test_export_script_names_the_plants():
    mos = (ROOT / "modelica" / "export_fmus.mos").read_text()
    for plant in INTERFACES:
        call = re.search(rf"buildModelFMU\(FmuSwitch\.Plants\.{plant},(.*?)\)", mos, re.S)
        assert call, plant
        args = call.group(1)
        assert 'version="2.0"' in args and 'fmuType="me_cs"' in args
        assert f'fileNamePrefix="{plant}"' in args
    assert 'loadFile("modelica/FmuSwitch/package.mo")' in mos


# --------------------------------------------------------------------------
# 2. interface: Modelica == spec == FMU
# --------------------------------------------------------------------------

Interface = dict[str, tuple]


def modelica_interface(plant: str) -> Interface:
    """Top-level interface of a plant as rumoca sees it:
    name -> (causality, unit, default, quantity, min)."""
    m = load(f"FmuSwitch.Plants.{plant}")
    # rumoca 0.10.2 leaves VariableInfo.quantity empty; its flat Modelica has it
    quantity = dict(re.findall(r'Real (\w+)\(quantity = "([^"]+)"', m.render("flat-modelica")))
    out: Interface = {}
    for causality, view in (("input", m.inputs), ("output", m.outputs)):
        for v in view:
            out[v.name] = (causality, v.unit, None, quantity.get(v.name), v.min)
    for p in m.parameters:
        if "." not in p.name:
            out[p.name] = ("parameter", p.unit, p.value, quantity.get(p.name), p.min)
    return out


@pytest.mark.parametrize("plant", sorted(INTERFACES))
def test_modelica_interface(plant):
    got = modelica_interface(plant)
    assert {n: a[:3] for n, a in got.items()} == INTERFACES[plant]
    for name, (causality, _, _, quantity, lower) in got.items():
        assert quantity, name
        assert lower == (0.0 if name in NONNEGATIVE else None), name
    m = load(f"FmuSwitch.Plants.{plant}")
    for v in list(m.inputs) + list(m.outputs) + [p for p in m.parameters if "." not in p.name]:
        assert v.description, v.name


def fmu_path(plant: str) -> Path:
    path = FMU_DIR / f"{plant}.fmu"
    assert path.exists(), f"{path.relative_to(ROOT)} is missing: build it with `make fmus`"
    return path


def fmu_interface(path: Path) -> Interface:
    """Inputs, outputs and parameters of an FMU's modelDescription.xml:
    name -> (causality, unit, start of a parameter, quantity, min)."""
    from fmpy import read_model_description

    md = read_model_description(str(path))
    out: Interface = {}
    for v in md.modelVariables:
        if v.causality not in ("input", "output", "parameter"):
            continue
        t = v.declaredType

        def attr(name):
            value = getattr(v, name, None)
            return value if value is not None else getattr(t, name, None)

        start = float(v.start) if v.causality == "parameter" else None
        lower = attr("min")
        out[v.name] = (v.causality, attr("unit"), start, attr("quantity"),
                       None if lower is None else float(lower))
    return out


@pytest.mark.parametrize("plant", sorted(INTERFACES))
def test_fmu_interface_equals_modelica(plant):
    """Same names, causalities, units, quantities, defaults and lower bounds."""
    assert fmu_interface(fmu_path(plant)) == modelica_interface(plant)


# --------------------------------------------------------------------------
# 3. simulation: rumoca vs independent solution vs FMU
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Drop:
    """A closed test model and the force that drives it."""

    model: str
    plant: str
    F0: float = 10.0
    F1: float = 5.0
    f: float = 5.0

    def force(self, t):
        return self.F0 + self.F1 * np.sin(2 * np.pi * self.f * t)

    def mean_force(self, t0, t1):
        """Exact mean of ``force`` over [t0, t1] (the held value per step)."""
        w = 2 * np.pi * self.f
        return self.F0 + self.F1 * (np.cos(w * t0) - np.cos(w * t1)) / (w * (t1 - t0))


DROPS = {
    "rigid-sine": Drop("FmuSwitch.Tests.RigidDrop", "RigidContact"),
    "rigid-constant": Drop("FmuSwitch.Tests.RigidDrop", "RigidContact", F1=0.0),
    "compliant-sine": Drop("FmuSwitch.Tests.CompliantDrop", "CompliantContact"),
}


def signals(plant: str) -> list[str]:
    return [n for n, (c, _, _) in INTERFACES[plant].items() if c == "output"]


def run_rumoca(drop: Drop) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """Simulate with rumoca; return the output grid, signals, event times."""
    m = load(drop.model).with_params(F0=drop.F0, F1=drop.F1, f=drop.f)
    r = m.simulate(t=(0.0, T_END), dt=DT_OUT, config=rumoca.SimConfig(**SIM_CONFIG))
    t = np.asarray(r.time)
    k = np.round(t / DT_OUT)
    on_grid = np.abs(t - k * DT_OUT) < 1e-12
    # rumoca reports each state event twice (left and right limit) at times
    # that differ by an ulp; those points are not on the output grid.
    events = t[1:][np.diff(t) < 1e-12]
    data = {n: np.asarray(r[f"plant.{n}"])[on_grid] for n in signals(drop.plant)}
    return t[on_grid], data, events


def defaults(plant: str) -> dict[str, float]:
    return {n: d for n, (c, _, d) in INTERFACES[plant].items() if c == "parameter"}


def reference(drop: Drop, t_out: np.ndarray) -> tuple[dict[str, np.ndarray], list[float]]:
    """Independent solution of (1), (2) or (15), (2): solve_ivp (DOP853) per
    contact mode, crossings of the gap located as events, restarted there.
    Contact while the gap coordinate (x, or x_t) is > 0, as in (2)."""
    p = defaults(drop.plant)
    M, b, k_e, b_e = p["M"], p["b"], p["k_e"], p["b_e"]
    if drop.plant == "RigidContact":
        y0, gap = [p["x0"], p["v0"]], 0

        def rhs(t, y, contact):
            x, v = y
            F_e = k_e * x + b_e * v if contact else 0.0  # (2)
            return [v, (drop.force(t) - b * v - F_e) / M]  # (1)

        def outputs(y, contact):
            x, v = y
            return {"x": x, "v": v, "F_e": np.where(contact, k_e * x + b_e * v, 0.0)}
    else:
        M_t, k_t, b_t = p["M_t"], p["k_t"], p["b_t"]
        y0, gap = [p["x0"], p["v0"], p["x_t0"], p["v_t0"]], 2

        def rhs(t, y, contact):
            x, v, x_t, v_t = y
            F_t = k_t * (x - x_t) + b_t * (v - v_t)  # (15c)
            F_e = k_e * x_t + b_e * v_t if contact else 0.0  # (2)
            return [v, (drop.force(t) - b * v - F_t) / M,  # (15a)
                    v_t, (F_t - F_e) / M_t]  # (15b)

        def outputs(y, contact):
            x, v, x_t, v_t = y
            return {"x": x, "v": v, "x_t": x_t, "v_t": v_t,
                    "F_t": k_t * (x - x_t) + b_t * (v - v_t),
                    "F_e": np.where(contact, k_e * x_t + b_e * v_t, 0.0)}

    def crossing(t, y, contact):
        return y[gap]

    crossing.terminal = True
    out = {n: np.full(t_out.shape, np.nan) for n in signals(drop.plant)}
    t0, y, events = 0.0, np.array(y0, float), []
    while t0 < T_END:
        contact = y[gap] > 0 or (y[gap] == 0 and y[gap + 1] > 0)
        crossing.direction = -1 if contact else 1
        sol = solve_ivp(rhs, (t0, T_END), y, method="DOP853", rtol=1e-12, atol=1e-15,
                        events=crossing, dense_output=True, args=(contact,))
        assert sol.success, sol.message
        t1 = sol.t[-1]
        sel = (t_out >= t0) & (t_out <= t1)
        if sel.any():
            for n, val in outputs(sol.sol(t_out[sel]), contact).items():
                out[n][sel] = val
        y = sol.y[:, -1].copy()
        if sol.status == 1:
            y[gap] = 0.0
            events.append(t1)
        t0 = t1
    return out, events


def run_fmu(drop: Drop, t_out: np.ndarray) -> dict[str, np.ndarray]:
    """Co-simulate the reference FMU with the same force, held over each
    communication step at its exact mean over the step."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = fmu_path(drop.plant)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = signals(drop.plant)
    unzipdir = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="check")
    n_steps = int(round(T_END / H_FMU))
    stride = int(round(DT_OUT / H_FMU))
    rows = np.empty((n_steps // stride + 1, len(names)))
    vr_out = [vr[n] for n in names]
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0, stopTime=T_END)
        fmu.enterInitializationMode()
        fmu.setReal([vr["F_c"]], [drop.mean_force(0.0, H_FMU)])
        fmu.exitInitializationMode()
        rows[0] = fmu.getReal(vr_out)
        for k in range(n_steps):
            t0, t1 = k * H_FMU, (k + 1) * H_FMU
            fmu.setReal([vr["F_c"]], [drop.mean_force(t0, t1)])
            fmu.doStep(currentCommunicationPoint=t0, communicationStepSize=H_FMU)
            if (k + 1) % stride == 0:
                rows[(k + 1) // stride] = fmu.getReal(vr_out)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    t_fmu = np.arange(rows.shape[0]) * DT_OUT
    idx = np.round(t_out / DT_OUT).astype(int)
    assert np.allclose(t_fmu[idx], t_out, atol=1e-12)
    return {n: rows[idx, i] for i, n in enumerate(names)}


def relative_errors(a, b, t, events, *, guard):
    """max |a - b| / max |b| per signal, skipping output points within
    ``guard`` seconds of a contact event (F_e jumps there by b_e*v)."""
    keep = np.ones(t.shape, bool)
    for te in events:
        keep &= np.abs(t - te) > guard
    return {n: float(np.max(np.abs(a[n] - b[n])[keep]) / np.max(np.abs(b[n])))
            for n in b}


@pytest.fixture(scope="module", params=sorted(DROPS))
def drop_run(request):
    drop = DROPS[request.param]
    t, sim, events = run_rumoca(drop)
    return request.param, drop, t, sim, events


def test_rumoca_matches_independent_solution(drop_run):
    name, drop, t, sim, events = drop_run
    ref, ref_events = reference(drop, t)
    # same contact events (make and break), located to ~1e-10 s
    assert len(events) == len(ref_events) >= 3, (events, ref_events)
    assert np.max(np.abs(np.asarray(events) - ref_events)) < 1e-9
    err = relative_errors(sim, ref, t, events, guard=1e-9)
    assert max(err.values()) < TOL_RUMOCA, err


def test_rumoca_matches_fmu(drop_run):
    name, drop, t, sim, events = drop_run
    fmu = run_fmu(drop, t)
    err = relative_errors(sim, fmu, t, events, guard=1e-9)
    assert max(err.values()) < TOL_FMU, err
