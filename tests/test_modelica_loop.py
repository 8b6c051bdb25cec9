"""The Modelica closed loops (Controllers, Examples) against fmu_switch's co-simulation.

``FmuSwitch.Controllers.SwitchedController`` samples ``x, v, F_e`` with
``when sample(t0, h)`` and holds ``F_c`` (zero-order hold): the sampling of
:func:`fmu_switch.simulate`. ``FmuSwitch.Examples.PaperFig2/3/5`` connect it
to the plants with the scenario's gains and reference tables. rumoca 0.10.2
simulates them as they are (RK45 with event location, rtol 1e-10, atol
1e-12: 0.7-0.9 s for the 0.4 s run with its 40000 sample events).

Agreement, max |rumoca - simulate| / peak of the signal at every sample t_k
(right limit), measured: x 4e-13 .. 7e-12, v 7e-13 .. 9e-12, F_e 1e-11 ..
1.2e-10, F_c 4e-13 .. 8e-11, x_d and F_d 4e-15 .. 5e-15 (the reference
function against scipy's Bernstein form). The bound ``TOL = 1e-8`` leaves
two decades for rumoca's integration error (rtol 1e-10, the reference FMUs'
1e-6 contract is not involved: both sides integrate each held step to
better than 1e-10 here) while still catching any change of sampling: one
sample of delay changes F_e by ~50 % of its peak (see test_export_loop).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from fmu_switch import run_metrics, simulate
from fmu_switch.modelica import modelica_modifier, modelica_reference
from fmu_switch.metrics import plant_contact

rumoca = pytest.importorskip("rumoca")

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "modelica" / "FmuSwitch"
PACKAGE = PACKAGE_DIR / "package.mo"
SIM_CONFIG = dict(solver="rk-like", rtol=1e-10, atol=1e-12)
TOL = 1e-8
EXAMPLES = {"paper-fig2": "PaperFig2", "paper-fig3": "PaperFig3", "paper-fig5": "PaperFig5"}
#: (equations, unknowns, states) as rumoca 0.10.2 counts them (see test_modelica.STRUCTURE)
STRUCTURE = {
    "FmuSwitch.Examples.PaperFig2": (16, 16, 3),
    "FmuSwitch.Examples.PaperFig3": (16, 16, 3),
    "FmuSwitch.Examples.PaperFig5": (26, 26, 6),
}
SIGNALS = {"x": "plant.x", "v": "plant.v", "F_e": "plant.F_e", "F_c": "controller.F_c",
           "x_d": "controller.x_d", "dx_d": "controller.dx_d", "ddx_d": "controller.ddx_d",
           "F_d": "controller.F_d"}


def load(model: str):
    return rumoca.Session().load(str(PACKAGE), model=model)


@pytest.mark.parametrize("scenario", sorted(EXAMPLES))
def test_examples_carry_the_scenario(scenario):
    """The committed tables are the scenario's (regenerated, textually equal)."""
    text = (PACKAGE_DIR / "Examples.mo").read_text()
    assert f"Controllers.SwitchedController controller{modelica_modifier(scenario, '      ')}" in text
    ref = modelica_reference(scenario)
    assert ref["kind"][0] == 0 and 1 in ref["kind"] and ref["tStop"] == 0.34


@pytest.mark.parametrize("model", sorted(STRUCTURE))
def test_examples_are_balanced(model):
    st = load(model).structure()
    assert st.is_balanced and st.is_matched and st.n_algebraic_loops == 0, st
    assert (st.n_equations, st.n_unknowns, st.n_states) == STRUCTURE[model], st


def test_new_equations_carry_paper_numbers():
    """Every line of an ``equation`` section in Controllers.mo and Examples.mo is tagged."""
    for name in ("Controllers.mo", "Examples.mo"):
        inside, seen = False, 0
        for line in (PACKAGE_DIR / name).read_text().splitlines():
            word = line.strip()
            if word == "equation":
                inside = True
            elif inside and (word.startswith(("end ", "annotation")) or not word):
                inside = word.startswith("end when")
            elif inside and not word.startswith(("when ", "//")):
                seen += 1
                assert re.search(r"//\s*\((1|3|3a|3b|4)\)", word), f"{name}: untagged equation: {word}"
        assert seen >= 4, name
    text = (PACKAGE_DIR / "Controllers.mo").read_text()
    assert "// (3b) force control in contact" in text and "// (3a) motion control in free motion" in text


WRIST = {"x_t": "plant.x_t", "v_t": "plant.v_t", "F_t": "plant.F_t"}


def signals(scenario: str) -> dict[str, str]:
    return {**SIGNALS, **(WRIST if scenario == "paper-fig5" else {})}


def run_rumoca(scenario: str, t_end: float):
    m = load(f"FmuSwitch.Examples.{EXAMPLES[scenario]}")
    r = m.simulate(t=(0.0, t_end), dt=1e-5, config=rumoca.SimConfig(**SIM_CONFIG))
    return np.asarray(r.time), {ours: np.asarray(r[theirs]) for ours, theirs in signals(scenario).items()}


@pytest.fixture(scope="module", params=sorted(EXAMPLES))
def loop(request):
    scenario = request.param
    t, sim = run_rumoca(scenario, 0.4)
    df = simulate(scenario)
    tk = df["time"].to_numpy()
    # each sample event is reported twice (left and right limit): take the right one
    idx = np.searchsorted(t, tk + 1e-12, side="right") - 1
    assert np.abs(t[idx] - tk).max() < 1e-12
    return scenario, {n: v[idx] for n, v in sim.items()}, df


def test_rumoca_loop_matches_cosimulation(loop):
    scenario, sim, df = loop
    err = {n: float(np.abs(sim[n] - df[n].to_numpy()).max() / np.abs(df[n].to_numpy()).max())
           for n in signals(scenario)}
    assert max(err.values()) < TOL, err


def test_rumoca_loop_has_the_same_contacts(loop):
    """Same contact at every sample, same losses, peak force and force RMS."""
    scenario, sim, df = loop
    ours = df.copy()
    for n in signals(scenario):
        ours[n] = sim[n]
    assert np.array_equal(plant_contact(ours), plant_contact(df))
    a, b = run_metrics(ours), run_metrics(df)
    assert a.contact_losses == b.contact_losses
    assert a.peak_force == pytest.approx(b.peak_force, rel=1e-8)
    assert a.force_rms == pytest.approx(b.force_rms, rel=1e-8)
