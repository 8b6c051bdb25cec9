"""Beyond the linear wall: where does Theorem 1 still predict bouncing?

Theorem 1 is derived for the Kelvin-Voigt wall (2) and a viscous joint (1). This study runs
the paper's three scenarios and a sweep of the switched controller's force damping b_f on
plants exported from their Modelica sources (``fmu-switch export-fmu``):

* ``HuntCrossleyContact`` (and the compliant ``CompliantHuntCrossleyContact`` for
  paper-fig5): ``F_e = k_h x^n_h (1 + lambda_h dx/dt)`` for x > 0.  For each exponent n_h,
  k_h and lambda_h are set so that at the contact force of the profile, 7 N, the tangent
  stiffness ``n_h F / x`` and damping ``lambda_h F`` are the scenario's k_e and b_e: the
  linear wall Theorem 1 is evaluated on is the Hunt-Crossley wall linearised at 7 N.
* ``FrictionContact`` (``CompliantFrictionContact``): Coulomb friction F_C (regularised,
  ``F_C tanh(v / 1e-4 m/s)``) in the joint besides the viscous b; Theorem 1 sees only b.

Each run's verdict (persistent bouncing, :func:`fmu_switch.metrics.bounce_label`) is set
against Theorem 1's certificate on the linear model (:func:`fmu_switch.stability.analyze`).
Run from the repository root (exports the FMUs first, about 10 s):

    .venv/bin/python examples/nonlinear_walls/study.py --out build/nonlinear_walls \
        --figure docs/figures/nonlinear_walls.png

Prints two markdown tables (the paper scenarios; the sweep) and writes ``sweep.csv``,
``scenarios.csv`` and the figure.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import pandas as pd

from fmu_switch import load_scenario, simulate
from fmu_switch.errors import FmuSwitchWarning
from fmu_switch.metrics import bounce_label, run_metrics
from fmu_switch.modelica.exporter import export_fmu
from fmu_switch.plant import reference_fmu
from fmu_switch.stability import analyze

F_OP = 7.0                      # N: the contact force of the profile (Sec. IV)
N_H = [1.0, 1.25, 1.5, 2.0]
F_C = [0.0, 0.02, 0.05, 0.1]    # N
B_F = [5.0, 25.0, 50.0, 100.0, 200.0, 400.0, 700.0, 1000.0, 2000.0, 6000.0, 9000.0, 10000.0, 20000.0]   # N s/m
MODELS = ["HuntCrossleyContact", "FrictionContact", "CompliantHuntCrossleyContact",
          "CompliantFrictionContact"]


def hunt_crossley(n_h: float, k_lin: float, b_lin: float, force: float = F_OP) -> dict:
    """k_h, lambda_h whose wall, linearised at ``force``, is (k_lin, b_lin)."""
    x_op = n_h * force / k_lin                  # n_h k_h x^(n_h-1) = k_lin and k_h x^n_h = force
    return {"n_h": n_h, "k_h": force / x_op ** n_h, "lambda_h": b_lin / force}


def verdict(df) -> str:
    b = bounce_label(df)["bouncing"]
    return "no contact" if b is None else ("bouncing" if b else "no bouncing")


def run(sc, fmu, start=None) -> dict:
    with warnings.catch_warnings():
        # the scenario's k_e, b_e (the linear wall of Theorem 1) are not parameters of a
        # Hunt-Crossley FMU; its own are given as start values
        warnings.simplefilter("ignore", FmuSwitchWarning)
        df = simulate(sc, fmu=fmu, start_values=start or None)
    m = run_metrics(df)
    return {"status": df.attrs["status"], "contact_losses": m.contact_losses, "verdict": verdict(df),
            "peak_F_e": float(df["F_e"].max())}


def theorem(sc_name, overrides=None) -> dict:
    r = analyze(sc_name, overrides=overrides, check=False)
    return {"certified": bool(r.guas), "Lambda": r.Lambda}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="build/nonlinear_walls", type=Path)
    ap.add_argument("--figure", type=Path, help="PNG to write (default OUT/nonlinear_walls.png)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    fmus = {m: export_fmu(f"Plants.{m}", args.out / f"{m}.fmu") for m in MODELS}

    # 1. the three paper scenarios on each plant
    rows = []
    for name in ("paper-fig2", "paper-fig3", "paper-fig5"):
        sc = load_scenario(name)
        th = theorem(name)
        k_lin, b_lin = sc.environment.k_e, sc.environment.b_e
        wrist = "Compliant" if sc.compliant else ""
        plants = {"linear (reference FMU)": (reference_fmu(f"{wrist or 'Rigid'}Contact", 2), None),
                  "Hunt-Crossley n = 1.5": (fmus[f"{wrist}HuntCrossleyContact"], hunt_crossley(1.5, k_lin, b_lin)),
                  "Coulomb F_C = 0.05 N": (fmus[f"{wrist}FrictionContact"], {"F_C": 0.05})}
        for plant, (fmu, start) in plants.items():
            rows.append({"scenario": name, "plant": plant, **th, **run(sc, fmu, start)})
    scen = pd.DataFrame(rows)
    scen.to_csv(args.out / "scenarios.csv", index=False)

    # 2. the sweep: b_f x (n_h | F_C) on the rigid paper-fig2 family
    base = load_scenario("paper-fig2")
    k_lin, b_lin = base.environment.k_e, base.environment.b_e
    rows = []
    for b_f in B_F:
        sc = load_scenario("paper-fig2", overrides={"b_f": b_f})
        th = theorem("paper-fig2", {"b_f": b_f})
        rows.append({"b_f": b_f, "family": "linear", "value": 0.0, **th,
                     **run(sc, reference_fmu("RigidContact", 2))})
        for n_h in N_H:
            rows.append({"b_f": b_f, "family": "Hunt-Crossley n_h", "value": n_h, **th,
                         **run(sc, fmus["HuntCrossleyContact"], hunt_crossley(n_h, k_lin, b_lin))})
        for f_c in F_C:
            rows.append({"b_f": b_f, "family": "Coulomb F_C [N]", "value": f_c, **th,
                         **run(sc, fmus["FrictionContact"], {"F_C": f_c})})
    sweep = pd.DataFrame(rows)

    def agreement(r):
        if r["verdict"] == "no contact":
            return "no contact"
        if r["certified"]:
            return "holds" if r["verdict"] == "no bouncing" else "VIOLATED"
        return "bouncing as predicted" if r["verdict"] == "bouncing" else "conservative"

    sweep["theorem_1"] = sweep.apply(agreement, axis=1)
    sweep.to_csv(args.out / "sweep.csv", index=False)

    print("## paper scenarios\n")
    print("| scenario | plant | Theorem 1 (linear) | Lambda | simulated | contact losses | peak F_e [N] |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for _, r in scen.iterrows():
        print(f"| {r.scenario} | {r.plant} | {'certified' if r.certified else 'not certified'} | "
              f"{r.Lambda:.3f} | {r.verdict} | {r.contact_losses} | {r.peak_F_e:.3f} |")
    print("\n## sweep on paper-fig2: b_f x wall / friction\n")
    fams = [("linear", 0.0)] + [("Hunt-Crossley n_h", n) for n in N_H] + [("Coulomb F_C [N]", f) for f in F_C]
    head = ["b_f [N s/m]", "Lambda", "Theorem 1"] + [f"{'KV' if f == 'linear' else ('HC n=' if f.startswith('Hunt') else 'F_C=')}{'' if f == 'linear' else f'{v:g}'}"
                                                  for f, v in fams]
    print("| " + " | ".join(head) + " |")
    print("|" + " --- |" * len(head))
    short = {"bouncing": "B", "no bouncing": "-", "no contact": "nc"}
    for b_f in B_F:
        sub = sweep[sweep.b_f == b_f]
        first = sub.iloc[0]
        cells = [f"{b_f:g}", f"{first.Lambda:.3f}", "certified" if first.certified else "not certified"]
        for f, v in fams:
            r = sub[(sub.family == f) & (sub.value == v)].iloc[0]
            mark = short[r.verdict] + (" (!)" if r.theorem_1 == "VIOLATED" else "")
            cells.append(mark)
        print("| " + " | ".join(cells) + " |")
    print("\nB: persistent bouncing, -: none, nc: no contact; (!): certified by Theorem 1 yet bouncing")
    counts = sweep[sweep.family != "linear"].groupby(["family", "theorem_1"]).size()
    print("\n" + counts.to_string())

    _figure(sweep, args.figure or args.out / "nonlinear_walls.png")


def _figure(sweep, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from fmu_switch.results import save_figure
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharex=True)
    colours = {"bouncing": "tab:red", "no bouncing": "tab:blue", "no contact": "0.6"}
    for ax, fam, label in ((axes[0], "Hunt-Crossley n_h", "Hunt-Crossley exponent n_h"),
                           (axes[1], "Coulomb F_C [N]", "Coulomb friction F_C [N]")):
        sub = sweep[sweep.family == fam]
        for v, grp in sub.groupby("verdict"):
            filled = grp[grp.certified]
            hollow = grp[~grp.certified]
            ax.scatter(filled.b_f, filled.value, s=70, c=colours[v], label=f"{v}, certified")
            ax.scatter(hollow.b_f, hollow.value, s=70, facecolors="none", edgecolors=colours[v],
                       linewidths=1.8, label=f"{v}, not certified")
        bad = sub[sub.theorem_1 == "VIOLATED"]
        ax.scatter(bad.b_f, bad.value, s=220, marker="s", facecolors="none", edgecolors="k",
                   label="certified yet bouncing")
        lin = sweep[sweep.family == "linear"]
        thr = lin[lin.certified].b_f.min() if lin.certified.any() else None
        if thr is not None:
            ax.axvline(thr, color="k", ls=":", lw=1)
            ax.text(thr, 1.01, "Λ < 1 (linear wall) →", transform=ax.get_xaxis_transform(),
                    ha="right", va="bottom", fontsize=8)
        ax.set_xscale("log")
        ax.set_xlabel("force damping b_f [N s/m]")
        ax.set_ylabel(label)
    uniq = {}
    for ax in axes:
        for handle, lab in zip(*ax.get_legend_handles_labels()):
            uniq.setdefault(lab, handle)
    fig.legend(list(uniq.values()), list(uniq.keys()), loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("paper-fig2 family on nonlinear plants: simulated bouncing vs Theorem 1 on the linear wall",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    save_figure(fig, path)
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
