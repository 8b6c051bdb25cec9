"""The errors behind docs/modelica.md's table of timed models (tests/test_modelica_timed.py
asserts bounds above them): ``.venv/bin/python tests/modelica_timed/measure_timed.py``."""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_modelica_timed as T  # noqa: E402

from fmu_switch.modelica.exporter import export_fmu  # noqa: E402


def worst(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def main():
    start = time.perf_counter()
    out = Path(tempfile.mkdtemp())
    fmu = {}
    for name in T.MODELS:
        fmu[name] = out / f"{name}.fmu"
        export_fmu(name, fmu[name], package=T.PKG)
    rows = []
    for h in (1e-3, 1e-4):
        r = T.cs(fmu["Kick"], 0.05, h, ["pos", "vel"])
        pos, vel = T.kick_closed_form(r["time"])
        rows.append(("Kick", f"CS {h:g}", f"pos {worst(r['pos'], pos):.2g}, vel {worst(r['vel'], vel):.2g}"))
    r = T.me(fmu["Kick"], 0.05, 1e-3, ["vel"])
    rows.append(("Kick", "ME 1e-10", f"event rows at t = {sorted(set(r['time'][r['time'] == 0.0125]))}"))
    for h in (1e-3, 0.0137):
        r = T.cs(fmu["KickedBall"], 2.0, h, ["h", "v"])
        ref = T.kicked_ball_reference(r["time"])
        rows.append(("KickedBall", f"CS {h:g}", f"h {worst(r['h'], ref[:, 0]):.2g}, v {worst(r['v'], ref[:, 1]):.2g}"))
    for h in (1e-3, 0.0035):
        r = T.cs(fmu["SampledPI"], 0.2, h, ["x", "u", "n"])
        x, _, u, n = T.sampled_pi_closed_form(r["time"])
        rows.append(("SampledPI", f"CS {h:g}", f"x {worst(r['x'], x):.2g}, u {worst(r['u'], u):.2g}, n exact {np.array_equal(r['n'], n)}"))
    for h in (1e-3, 0.0333):
        r = T.cs(fmu["Relay"], 6.0, h, ["x"])
        rows.append(("Relay", f"CS {h:g}", f"x {worst(r['x'], T.triangle(r['time'])):.2g}"))
    for h in (1e-3, 1e-4):
        r = T.cs(fmu["StepResponse"], 0.06, h, ["x"])
        rows.append(("StepResponse", f"CS {h:g}", f"x {worst(r['x'], T.step_response_closed_form(r['time'])):.2g}"))
    for h in (1e-3, 0.07):
        r = T.cs(fmu["CoulombSlide"], 1.5, h, ["x", "v"])
        x, _ = T.coulomb_slide_closed_form(r["time"])
        rows.append(("CoulombSlide", f"CS {h:g}", f"x {worst(r['x'], x):.2g}"))
    for row in rows:
        print(" | ".join(row))
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
