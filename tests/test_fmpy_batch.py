"""The `fmpy simulate` batch example (examples/fmpy_batch) against fmu_switch's own
stepping of the same plant FMU with the same held F_c."""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fmu_switch.plant import PlantFMU, reference_fmu

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "fmpy_batch"
H = 1e-5        # --output-interval of the script: the communication step
T_END = 0.05    # --stop-time


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fmpy_batch")
    fmpy = Path(sys.executable).with_name("fmpy")
    env = dict(os.environ, FMPY=str(fmpy))
    subprocess.run(["sh", str(EXAMPLE / "run_batch.sh"), str(out)], check=True, env=env,
                   capture_output=True, cwd=ROOT)
    return out


def held_force(time: np.ndarray) -> np.ndarray:
    """F_c of F_c.csv at each time, the value after a jump (a time listed twice)."""
    tab = pd.read_csv(EXAMPLE / "F_c.csv")
    t, f = tab["time"].to_numpy(), tab["F_c"].to_numpy()
    idx = np.searchsorted(t, time + 1e-12, side="right") - 1
    return f[np.clip(idx, 0, len(f) - 1)]


def step_held(fmu: Path, start: dict, outputs: list[str], fmpy_steps: bool = False) -> pd.DataFrame:
    """fmu_switch's stepping of the plant: F_c held over [t_k, t_k + h), t_k = k h.

    With ``fmpy_steps`` each step is ``t_{k+1} - t_k`` in floating point, as
    fmpy computes it, instead of the constant ``h`` that cosim passes.
    """
    n = int(round(T_END / H))
    t = np.arange(n + 1) * H
    F = held_force(t)
    with PlantFMU(fmu) as plant:
        plant.start(0.0, start, T_END)
        fn = plant.step_functions
        Y = np.zeros((n + 1, len(plant.output_names)))
        for k in range(n + 1):
            fn.get(fn.component, fn.vr_out, len(plant.output_names), fn.out)
            Y[k] = fn.out[:]
            if k == n:
                break
            fn.inp[0] = F[k]
            fn.set(fn.component, fn.vr_in, 1, fn.inp)
            h = t[k + 1] - t[k] if fmpy_steps else H
            fn.step(fn.component, ctypes.c_double(t[k]), ctypes.c_double(h), 1)
        names = plant.output_names
    df = pd.DataFrame(Y, columns=names)
    df.insert(0, "time", t)
    return df[["time", *outputs]]


CASES = [
    ("wrist_bt171_kt5e4.csv", "CompliantContact",
     {"b_t": 171.0, "k_t": 5e4, "x0": -0.0005, "x_t0": -0.0005}, ["x", "v", "F_e", "x_t", "v_t", "F_t"]),
    ("wrist_bt20_kt2e4.csv", "CompliantContact",
     {"b_t": 20.0, "k_t": 2e4, "x0": -0.0005, "x_t0": -0.0005}, ["x", "v", "F_e", "x_t", "v_t", "F_t"]),
    ("rigid.csv", "RigidContact", {"x0": -0.0005, "b_e": 10.0}, ["x", "v", "F_e"]),
]


def test_script_writes_every_case(batch):
    names = sorted(p.name for p in batch.glob("*.csv"))
    assert names == sorted([f"wrist_bt{b}_kt{k}.csv" for b in (20, 171, 500) for k in ("2e4", "5e4")]
                           + ["rigid.csv"])


@pytest.mark.parametrize("name, model, start, cols", CASES)
def test_fmpy_simulate_matches_fmu_switch_stepping(batch, name, model, start, cols):
    got = pd.read_csv(batch / name)
    assert list(got.columns) == ["time", *cols]
    ref = step_held(reference_fmu(model), start, cols)
    assert len(got) == len(ref) == int(round(T_END / H)) + 1
    np.testing.assert_allclose(got["time"], ref["time"], rtol=0, atol=1e-12)
    # the run makes contact (F_e > 0), so the comparison covers make and break of contact
    assert got["F_e"].max() > 1.0
    same_steps = step_held(reference_fmu(model), start, cols, fmpy_steps=True)
    for c in cols:
        scale = np.abs(ref[c]).max()
        # with fmpy's own step sizes the runs are the same computation (bit for bit
        # here for the wrist plant, 6e-12 N on F_e for the rigid one)
        np.testing.assert_allclose(got[c], same_steps[c], rtol=0, atol=1e-11 * scale, err_msg=c)
        # with cosim's constant h the ~1 ulp step differences grow through the
        # located contact events to ~2.5e-10 of the signal's peak
        np.testing.assert_allclose(got[c], ref[c], rtol=0, atol=2e-9 * scale, err_msg=c)


def test_held_force_is_the_staircase():
    t = np.array([0.0, 0.00499, 0.005, 0.01, 0.02999, 0.03, 0.05])
    np.testing.assert_array_equal(held_force(t), [0.0, 0.0, 3.0, 3.0, 3.0, 0.5, 0.5])


def test_contact_force_follows_the_wall_law(batch):
    """F_e of (2) from the recorded tip state: k_e x_t + b_e v_t in contact (it may pull), 0 outside."""
    df = pd.read_csv(batch / "wrist_bt171_kt5e4.csv")
    k_e, b_e = 1e6, 10.0
    inside = df["x_t"] > 0
    np.testing.assert_allclose(df.loc[inside, "F_e"], (k_e * df.loc[inside, "x_t"]
                               + b_e * df.loc[inside, "v_t"]), rtol=1e-9, atol=1e-9)
    assert (df.loc[~inside, "F_e"] == 0).all()
