"""Print the error table of docs/modelica.md (Events): the exported event models against
their closed forms / solve_ivp, CS at several steps (exact flow and adaptive), ME under
CVode.  `.venv/bin/python tests/modelica_events/measure_events.py` (about 1 min)."""

import sys
import tempfile
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_modelica_events as T  # noqa: E402

from fmu_switch.modelica.exporter import export_fmu  # noqa: E402


def main():
    out = Path(tempfile.mkdtemp())
    f = {}
    for m in ["BouncingBall", "Counter", "TwoWalls", "ContactFriction", "DragBall"]:
        f[m] = str(export_fmu(f"Events.{m}", out / f"{m}.fmu", package=T.PKG))
        if m != "DragBall":
            f[m + "_rk"] = str(export_fmu(f"Events.{m}", out / f"{m}_rk.fmu", package=T.PKG,
                                          integrator="rk"))

    def worst(rows):
        return " ".join(f"{k} {max(v):.2g}" for k, v in rows.items())

    for flow in ["", "_rk"]:
        rows = {"h": [], "v": []}
        for step in [1e-4, 1e-3, 1e-2, 1e-1]:
            r = simulate_fmu(f["BouncingBall" + flow], stop_time=3.5, output_interval=step,
                             fmi_type="CoSimulation", output=["h", "v"])
            h, v, _, _ = T.ball(r["time"])
            rows["h"].append(np.max(np.abs(r["h"] - h)) / T.H0)
            rows["v"].append(np.max(np.abs(r["v"] - v)) / np.sqrt(2 * T.G * T.H0))
        print(f"BouncingBall CS{flow or '_exact'}: {worst(rows)}")
        rows = {"x": [], "y": []}
        for step in [1e-3, 1e-2, 0.1, 0.25]:
            r = simulate_fmu(f["Counter" + flow], stop_time=4.0, output_interval=step,
                             fmi_type="CoSimulation", output=["x", "y"])
            _, y, _, _, _ = T.counter(r["time"])
            rows["x"].append(np.max(np.abs(r["x"] - T.A * np.cos(T.W0 * r["time"]))) / T.A)
            rows["y"].append(np.max(np.abs(r["y"] - y)))
        print(f"Counter CS{flow or '_exact'}: {worst(rows)}")
        for name, ref, start, stop in (("TwoWalls", T.two_walls, {"F": T.F}, T.TEND),
                                       ("ContactFriction", T.contact_friction, {"F_c": T.FPUSH}, T.TEND)):
            rows = {"x": [], "v": []}
            for step in [1e-5, 1e-4, 1e-3, 1e-2]:
                r = simulate_fmu(f[name + flow], stop_time=stop, output_interval=step,
                                 fmi_type="CoSimulation", start_values=start, output=["x", "v"])
                z, _ = ref(r["time"])
                rows["x"].append(np.max(np.abs(r["x"] - z[:, 0])) / np.max(np.abs(z[:, 0])))
                rows["v"].append(np.max(np.abs(r["v"] - z[:, 1])) / np.max(np.abs(z[:, 1])))
            print(f"{name} CS{flow or '_exact'}: {worst(rows)}")
    rows = {"h": [], "v": []}
    for step in [1e-4, 1e-3, 1e-2, 1e-1]:
        r = simulate_fmu(f["DragBall"], stop_time=3.0, output_interval=step,
                         fmi_type="CoSimulation", output=["h", "v"])
        z, _ = T.drag_ball(r["time"])
        rows["h"].append(np.max(np.abs(r["h"] - z[:, 0])) / T.H0)
        rows["v"].append(np.max(np.abs(r["v"] - z[:, 1])) / np.max(np.abs(z[:, 1])))
    print(f"DragBall CS_rk: {worst(rows)}")
    for rtol in [1e-8, 1e-10]:
        kw = dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol)
        r = simulate_fmu(f["BouncingBall"], stop_time=3.5, output_interval=1e-3, output=["h"], **kw)
        h, _, _, _ = T.ball(r["time"])
        line = [f"BouncingBall h {np.max(np.abs(r['h'] - h)):.2g}"]
        r = simulate_fmu(f["Counter"], stop_time=4.0, output_interval=1e-3, output=["y"], **kw)
        _, y, _, _, _ = T.counter(r["time"])
        line.append(f"Counter y {np.max(np.abs(r['y'] - y)):.2g}")
        for name, ref, start, stop in (("TwoWalls", T.two_walls, {"F": T.F}, T.TEND),
                                       ("ContactFriction", T.contact_friction, {"F_c": T.FPUSH}, T.TEND)):
            r = simulate_fmu(f[name], stop_time=stop, output_interval=1e-4, start_values=start,
                             output=["x"], **kw)
            z, _ = ref(r["time"])
            line.append(f"{name} x {np.max(np.abs(r['x'] - z[:, 0])) / np.max(np.abs(z[:, 0])):.2g}")
        r = simulate_fmu(f["DragBall"], stop_time=3.0, output_interval=1e-3, output=["h"], **kw)
        z, _ = T.drag_ball(r["time"])
        line.append(f"DragBall h {np.max(np.abs(r['h'] - z[:, 0])):.2g}")
        print(f"ME rtol {rtol:g}: " + ", ".join(line))


if __name__ == "__main__":
    main()
