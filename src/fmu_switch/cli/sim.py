"""``fmu-switch simulate``: co-simulate a scenario against a plant FMU.

With ``--ssp Their.ssp --component NAME`` the plant FMU, the name mapping and the
parameter values come from someone else's SSP archive (:func:`fmu_switch.ssp.plant_from_ssp`),
checked before anything runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import add_set_option, mapping_from, overrides_from, scenario_help, starts_from
from ..errors import ParameterError

__all__ = ["register"]


#: figure formats accepted by --plot
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _from_ssp(args: argparse.Namespace) -> tuple:
    """``(fmu, mapping, overrides, start_values)`` of the run: from the SSP when ``--ssp`` is given.

    A parameter of the SSP that is one of the scenario's plant parameters (under our name or
    mapped) becomes an override of the scenario, so that the run's record and the controller's
    exact wall estimates follow the SSP's plant; the others are start values of the FMU's own
    variables. ``--set``, ``--start`` and ``--map`` win over the SSP.
    """
    overrides, starts, mapping = overrides_from(args), starts_from(args), mapping_from(args)
    if args.ssp is None:
        if args.component is not None:
            raise ParameterError("--component", args.component, "to come with --ssp FILE.ssp")
        return args.fmu, mapping, overrides, starts
    if args.fmu is not None:
        raise ParameterError("--fmu", args.fmu, "no --fmu with --ssp (the plant FMU is the SSP component's)")
    from ..arm.kinds import arm_kind
    from ..interface import plant_start_values
    from ..params import load_scenario
    from ..ssp import plant_from_ssp
    if arm_kind(args.scenario) is not None:
        raise ParameterError("--ssp", args.ssp, f"a 1-DOF scenario with it: {args.scenario} is an arm, whose "
                                                 "plant runs on its own master, not from an SSP")
    fmu, full, values = plant_from_ssp(args.ssp, args.component, mapping=mapping)
    ours_of = {theirs: ours for ours, theirs in full.items()}
    plant_names = set(plant_start_values(load_scenario(args.scenario, overrides=overrides)))
    from_ssp, ssp_starts = {}, {}
    for name, value in values.items():
        ours = ours_of.get(name, name)
        if ours in plant_names:
            from_ssp[ours] = value
        else:
            ssp_starts[name] = value
    return str(fmu), full, {**from_ssp, **overrides}, {**ssp_starts, **starts}


def _simulate(args: argparse.Namespace) -> int:
    if args.ssp is None:
        return _simulate_in(args)
    from ..scratch import scratch_folder
    with scratch_folder("fmu_switch_ssp_"):            # the FMU extracted from the SSP goes with it
        return _simulate_in(args)


def _simulate_in(args: argparse.Namespace) -> int:
    import warnings
    from ..controller import load_law
    from ..simulation import simulate
    from ..errors import FmuSwitchWarning
    from ..measurement import MeasurementModel
    from ..results import save_result
    if args.plot and Path(args.plot).suffix.lower() not in PLOT_SUFFIXES:
        raise ParameterError("--plot", args.plot, "a file name ending in " + ", ".join(PLOT_SUFFIXES))
    if args.plot and args.stream:
        raise ParameterError("--plot", args.plot, "no --plot with --stream: the streamed rows are in the file, "
                             "not in memory (plot a run kept with --output-interval instead)")
    meas = MeasurementModel(encoder_resolution=args.encoder_resolution, force_noise=args.force_noise,
                            delay=args.delay, seed=args.seed)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FmuSwitchWarning)
        fmu, mapping, overrides, starts = _from_ssp(args)
        df = simulate(args.scenario, fmu=fmu, rate=args.rate, t_end=args.t_end,
                      overrides=overrides, mapping=mapping,
                      measurement=meas, switch_on=args.switch_on, start_values=starts,
                      interface=args.interface, rtol=args.rtol, atol=args.atol,
                      controller=None if args.controller is None else load_law(args.controller),
                      output_interval=args.output_interval, stream=args.out if args.stream else None)
    for w in caught:
        print(f"fmu-switch simulate: warning: {w.message}", file=sys.stderr)
    if args.ssp is not None and not args.stream:
        # the FMU ran from a scratch folder removed at the end: the sidecar says where it came from
        df.attrs["ssp"] = {"file": str(Path(args.ssp).resolve()), "component": args.component or "plant"}
    path = Path(args.out) if args.stream else save_result(df, args.out)
    a = df.attrs
    kind = {"cs": "Co-Simulation", "me": "Model Exchange"}[a["interface"]]
    if a.get("metrics") is None:
        contact = df["mode"] == "contact"
        print(f"{a['scenario']}: {len(df)} samples at {a['rate']:g} Hz on {a['model_name']} "
              f"(FMI {a['fmi_version']} {kind}), status {a['status']}")
        print(f"  peak F_e {df['F_e'].max():.4g} N, contact in {contact.mean() * 100:.1f} % of samples")
    else:                        # recorded every m-th sample or streamed: the metrics are of every sample
        m, bounce = a["metrics"], a["bounce"]
        kept = "streamed" if args.stream else "kept"
        print(f"{a['scenario']}: {kept} one row every {a['output_interval']:g} s at {a['rate']:g} Hz on "
              f"{a['model_name']} (FMI {a['fmi_version']} {kind}), status {a['status']}")
        label = {True: "bouncing", False: "not bouncing", None: "no bounce label"}[bounce["bouncing"]]
        print(f"  from every sample: peak F_e {m['peak_force']:.4g} N, {m['contact_losses']} contact losses, "
              f"force RMS {m['force_rms']:.4g} N, {label}")
    print(f"  wrote {path} and {path.with_suffix('.json')}")
    if args.plot:
        from ..plots import plot_run
        plot_run(df, args.plot)
        print(f"  wrote {args.plot}")
    if a["status"] != "ok":
        print(f"fmu-switch simulate: run stopped: {a['error']}", file=sys.stderr)
        return 1
    return 0


def register(sub) -> None:
    """Add the ``simulate`` sub-command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``fmu-switch``.
    """
    p = sub.add_parser("simulate", help="co-simulate a scenario against a plant FMU",
                       description="Run the switched controller at a fixed rate against a plant FMU "
                                   "and write the result as CSV (+ JSON sidecar).")
    p.add_argument("scenario", help=scenario_help(what="an arm on its own master"))
    p.add_argument("--fmu", help="plant FMU (default: the reference FMU)")
    p.add_argument("--map", action="append", default=[], metavar="OURS=THEIRS",
                   help="map a variable to the FMU's name, e.g. x=body.s (repeatable)")
    p.add_argument("--ssp", metavar="FILE.ssp",
                   help="take the plant FMU, the name mapping (from the connections to a controller "
                        "component whose connectors are named F_c, x, v, F_e) and the parameter values "
                        "from an SSP 1.0 archive; checked before the run")
    p.add_argument("--component", metavar="NAME",
                   help="the SSP component that is the plant (default: the one named plant)")
    p.add_argument("--interface", choices=["cs", "me"],
                   help="drive the FMU through Co-Simulation or Model Exchange (default: CS when it has it)")
    p.add_argument("--rtol", type=float, help="relative tolerance of the Model Exchange integration "
                                              "(default 1e-8)")
    p.add_argument("--atol", type=float, help="absolute tolerance per state of the Model Exchange "
                                              "integration (default rtol x the state's nominal)")
    p.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                   help="start value of one of the FMU's own variables, set before initialisation "
                        "(repeatable; the variable must be settable then)")
    p.add_argument("--rate", type=float, help="controller rate [Hz]")
    p.add_argument("--t-end", type=float, dest="t_end", help="end time [s]")
    add_set_option(p)
    p.add_argument("--encoder-resolution", type=float, default=0.0, metavar="M",
                   help="position quantum [m]; velocity then from backward differences")
    p.add_argument("--force-noise", type=float, default=0.0, metavar="N", help="force noise std [N]")
    p.add_argument("--delay", type=int, default=0, choices=[0, 1], help="measurement delay [samples]")
    p.add_argument("--seed", type=int, default=0, help="seed of the force noise")
    p.add_argument("--switch-on", choices=["x", "F_e"], default="x", help="contact criterion")
    p.add_argument("--controller", metavar="MODULE:FUNCTION",
                   help="your own law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c instead of (3a)/(3b), "
                        "as module:function, file.py:function or module:factory(key=value)")
    p.add_argument("--output-interval", type=float, dest="output_interval", metavar="SECONDS",
                   help="record one row every SECONDS (a multiple of 1/rate), and the last; the controller "
                        "still runs at its rate and the metrics in the JSON sidecar are of every sample")
    p.add_argument("--stream", action="store_true",
                   help="write the rows to --out as the run goes instead of holding them in memory "
                        "(runs of any length; the file is in place when the run ends)")
    p.add_argument("--out", required=True, help="result CSV file")
    p.add_argument("--plot", help="also write a figure (PNG)")
    p.set_defaults(func=_simulate)
