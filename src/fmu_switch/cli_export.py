"""``fmu-switch export-controller`` and ``fmu-switch export-loop``: FMUs for other tools.

``export-controller`` writes the switched controller of a scenario as a
Co-Simulation FMU (:mod:`fmu_switch.controller_fmu`); ``export-loop`` joins it
with a plant FMU into one container FMU (:mod:`fmu_switch.container`) that
``fmpy simulate ClosedLoop.fmu --output-interval 1e-5`` runs as it is.
"""

from __future__ import annotations

import argparse

from .cli import add_set_option, overrides_from

__all__ = ["register", "modelica_reference", "modelica_modifier"]


def _overrides(args) -> dict:
    extra = overrides_from(args)
    if args.rate is not None:
        extra["rate"] = args.rate
    if args.t_end is not None:
        extra["t_end"] = args.t_end
    return extra


def _export_controller(args: argparse.Namespace) -> int:
    from .controller_fmu import build_controller_fmu
    path = build_controller_fmu(args.scenario, args.out, overrides=_overrides(args),
                                feedthrough=args.delay == 0, switch_on=args.switch_on)
    print(f"wrote {path} (inputs x, v, F_e; output F_c; delay {args.delay} sample)")
    return 0


def _export_loop(args: argparse.Namespace) -> int:
    from .cli_sim import parse_mapping
    from .container import build_loop
    from .params import load_scenario
    sc = load_scenario(args.scenario, _overrides(args))
    path = build_loop(sc, args.out, plant_fmu=args.fmu, mapping=parse_mapping(args.map),
                      feedthrough=args.delay == 0, switch_on=args.switch_on)
    print(f"wrote {path}: {sc.name}, controller at {sc.rate:g} Hz, {sc.t0:g}..{sc.t_end:g} s, "
          f"measurement delay {args.delay} sample")
    print(f"  run it: fmpy simulate {path} --output-interval {1 / sc.rate:g}")
    return 0


def _common(p) -> None:
    p.add_argument("scenario", help="scenario name (paper-fig2, paper-fig3, paper-fig5) or TOML file")
    p.add_argument("--rate", type=float, help="controller rate [Hz]")
    p.add_argument("--t-end", type=float, dest="t_end", help="end time [s]")
    add_set_option(p)
    p.add_argument("--delay", type=int, default=0, choices=[0, 1],
                   help="measurement delay [samples]: 0 = F_c from the same sample (as "
                        "`fmu-switch simulate`), 1 = from the previous one")
    p.add_argument("--switch-on", choices=["x", "F_e"], default="x", help="contact criterion")


def _export_modelica(args: argparse.Namespace) -> int:
    from .params import load_scenario
    sc = load_scenario(args.scenario, _overrides(args))
    text = f"  FmuSwitch.Controllers.SwitchedController controller{modelica_modifier(sc, '    ')};\n"
    if args.out:
        from pathlib import Path
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    else:
        print(text, end="")
    return 0


def register(sub) -> None:
    """Add the ``export-controller``, ``export-loop`` and ``export-modelica`` sub-commands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``fmu-switch``.
    """
    p = sub.add_parser("export-controller", help="write the switched controller as a CS FMU",
                       description="Build the controller (3a)/(3b) of a scenario as an FMI 2.0 "
                                   "Co-Simulation FMU with pythonfmu: inputs x, v, F_e, output F_c, "
                                   "the gains as parameters, the reference embedded.")
    _common(p)
    p.add_argument("--out", default="SwitchedController.fmu", help="FMU file or folder")
    p.set_defaults(func=_export_controller)

    p = sub.add_parser("export-loop", help="write plant + controller as one container FMU",
                       description="Join a plant FMU and the scenario's controller FMU in fmpy's "
                                   "container: one FMI 2.0 CS FMU of the closed loop at the "
                                   "controller's rate.")
    _common(p)
    p.add_argument("--fmu", help="plant FMU, FMI 2.0 CS (default: the reference FMU)")
    p.add_argument("--map", action="append", default=[], metavar="OURS=THEIRS",
                   help="map a variable to the plant FMU's name, e.g. x=body.s (repeatable)")
    p.add_argument("--out", default="ClosedLoop.fmu", help="container FMU to write")
    p.set_defaults(func=_export_loop)

    p = sub.add_parser("export-modelica", help="write the controller of a scenario as a Modelica declaration",
                       description="Print (or write) a FmuSwitch.Controllers.SwitchedController "
                                   "declaration with the scenario's gains, period and reference tables.")
    p.add_argument("scenario", help="scenario name or TOML file")
    p.add_argument("--rate", type=float, help="controller rate [Hz]")
    p.add_argument("--t-end", type=float, dest="t_end", help="end time [s]")
    add_set_option(p)
    p.add_argument("--out", help="file to write (default: standard output)")
    p.set_defaults(func=_export_modelica)


# -- the reference as Modelica tables (FmuSwitch.Controllers.reference) -------------

def modelica_reference(scenario) -> dict:
    """The trajectory of a scenario as the tables of ``FmuSwitch.Controllers.reference``.

    Each interval of the piecewise reference becomes one row: start time
    ``tk``, ``kind`` (0 free: ``a`` is x_d; 1 contact: ``a`` is F_d), the power
    coefficients ``a[i, j+1]`` of ``s**j`` with ``s = t - tk[i]`` (converted
    from scipy's Bernstein form), and for contact the homogeneous amplitude
    ``c`` of (4) at ``tk``.

    Parameters
    ----------
    scenario : str or Scenario
        Scenario name, TOML path or Scenario.

    Returns
    -------
    dict
        ``n, tk, kind, a, c, tStop, ke_hat, be_hat``.
    """
    from scipy.interpolate import PPoly
    from .params import load_scenario, wall_estimates
    from .trajectory import trajectory_for
    sc = load_scenario(scenario)
    traj = trajectory_for(sc)
    tk, kind, a, c = [], [], [], []
    for piece in traj.pieces:
        contact = hasattr(piece, "knots")
        pp = PPoly.from_bernstein_basis(piece.F if contact else piece.x)
        order = pp.c.shape[0]
        for i in range(pp.c.shape[1]):
            tk.append(float(pp.x[i]))
            kind.append(int(contact))
            coef = [0.0] * 6
            for j in range(order):
                coef[order - 1 - j] = float(pp.c[j, i])
            a.append(coef)
            c.append(float(piece.c[i]) if contact else 0.0)
    ke_hat, be_hat = wall_estimates(sc)
    return {"n": len(tk), "tk": tk, "kind": kind, "a": a, "c": c, "tStop": float(traj.t_stop),
            "ke_hat": float(ke_hat), "be_hat": float(be_hat)}


def modelica_modifier(scenario, indent: str = "      ") -> str:
    """The ``SwitchedController`` modifier of a scenario: gains, period, reference tables.

    Parameters
    ----------
    scenario : str or Scenario
        Scenario name, TOML path or Scenario.
    indent : str
        Indentation of the continuation lines.

    Returns
    -------
    str
        ``"(M_a=..., ..., a=[...])"``, as in ``FmuSwitch.Examples``.
    """
    from .params import load_scenario
    sc = load_scenario(scenario)
    ref = modelica_reference(sc)
    g = sc.controller
    num = repr
    rows = (";\n" + indent + "   ").join(", ".join(num(v) for v in row) for row in ref["a"])
    parts = [
        f"M_a={num(g.M_a)}, k_p={num(g.k_p)}, k_d={num(g.k_d)}, k_f={num(g.k_f)}, b_f={num(g.b_f)}",
        f"ke_hat={num(ref['ke_hat'])}, be_hat={num(ref['be_hat'])}, h={num(1 / sc.rate)}, t0={num(sc.t0)}",
        f"n={ref['n']}, tStop={num(ref['tStop'])}",
        "tk={" + ", ".join(num(v) for v in ref["tk"]) + "}",
        "kind={" + ", ".join(str(v) for v in ref["kind"]) + "}",
        "c={" + ", ".join(num(v) for v in ref["c"]) + "}",
        "a=[" + rows + "]",
    ]
    return "(\n" + indent + (",\n" + indent).join(parts) + ")"
