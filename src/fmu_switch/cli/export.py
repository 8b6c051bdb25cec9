"""``fmu-switch export-controller`` and ``fmu-switch export-loop``: FMUs for other tools.

``export-controller`` writes the switched controller of a scenario as a
Co-Simulation FMU (:mod:`fmu_switch.controller_fmu`: native C by default,
:mod:`fmu_switch.native_controller`; pythonfmu with ``--python``); ``export-loop`` joins it
with a plant FMU into one container FMU (:mod:`fmu_switch.container`) that
``fmpy simulate ClosedLoop.fmu --output-interval 1e-5`` runs as it is;
``export-ssp`` writes plant and controller as an SSP 1.0 archive (:mod:`fmu_switch.ssp`)
for SSP masters (libcosim, ``fmpy.ssp``).
``export-fmu`` exports a Modelica model as an FMU (:mod:`fmu_switch.modelica.exporter`).
"""

from __future__ import annotations

import argparse

from .options import add_set_option, mapping_from, overrides_from, scenario_help

__all__ = ["register"]


def _overrides(args) -> dict:
    extra = overrides_from(args)
    if args.rate is not None:
        extra["rate"] = args.rate
    if args.t_end is not None:
        extra["t_end"] = args.t_end
    return extra


def _law(args: argparse.Namespace):
    """The user's law of ``--controller``, or None for the paper's (3a)/(3b)."""
    if getattr(args, "controller", None) is None:
        return None
    from ..controller import load_law
    return load_law(args.controller)


def _kind(args: argparse.Namespace, fmi_version: int = 2) -> str:
    return "pythonfmu, FMI 2.0" if args.python else f"native C, FMI {fmi_version}.0"


def _export_controller(args: argparse.Namespace) -> int:
    from ..controller_fmu import build_controller_fmu
    path = build_controller_fmu(args.scenario, args.out, overrides=_overrides(args),
                                feedthrough=args.delay == 0, switch_on=args.switch_on, native=not args.python,
                                law=_law(args), fmi_version=args.fmi_version)
    print(f"wrote {path} ({_kind(args, args.fmi_version)}; inputs x, v, F_e; output F_c; "
          f"{_delay_text(args.delay)})")
    return 0


def _delay_text(delay: int) -> str:
    return "no measurement delay" if delay == 0 else f"measurement delay of {delay} sample{'s' * (delay != 1)}"


def _export_loop(args: argparse.Namespace) -> int:
    from ..container import build_loop
    from ..params import load_scenario
    sc = load_scenario(args.scenario, overrides=_overrides(args))
    path = build_loop(sc, args.out, plant_fmu=args.fmu, mapping=mapping_from(args),
                      feedthrough=args.delay == 0, switch_on=args.switch_on, native=not args.python,
                      law=_law(args))
    print(f"wrote {path}: {sc.name}, controller ({_kind(args)}) at {sc.rate:g} Hz, {sc.t0:g}..{sc.t_end:g} s, "
          f"{_delay_text(args.delay)}")
    print(f"  run it: fmpy simulate {path} --output-interval {1 / sc.rate:g}")
    return 0


def _export_ssp(args: argparse.Namespace) -> int:
    from ..params import load_scenario
    from ..ssp import export_ssp
    sc = load_scenario(args.scenario, overrides=_overrides(args))
    path = export_ssp(sc, args.out, plant_fmu=args.fmu, mapping=mapping_from(args), delay=args.delay,
                      switch_on=args.switch_on, native=not args.python, law=_law(args))
    print(f"wrote {path}: {sc.name}, components plant and controller ({_kind(args)}) at {sc.rate:g} Hz, "
          f"{sc.t0:g}..{sc.t_end:g} s, {_delay_text(args.delay)}")
    if args.delay == 0:
        print("  note: a Jacobi master (libcosim, fmpy.ssp) reads F_c before it sets the inputs of the same "
              "sample, so there the loop is one sample late all the same (fmu-switch simulate --delay 1); "
              "--delay 0 gives the run without delay only in a master that sets the inputs first")
    return 0


def _common(p, delay_default: int = 0, delay_help: str | None = None) -> None:
    p.add_argument("scenario", help=scenario_help(arms=False))
    p.add_argument("--rate", type=float, help="controller rate [Hz]")
    p.add_argument("--t-end", type=float, dest="t_end", help="end time [s]")
    add_set_option(p)
    p.add_argument("--delay", type=int, default=delay_default, choices=[0, 1],
                   help=delay_help or "measurement delay [samples]: 0 = F_c from the same sample (as "
                                      "`fmu-switch simulate`), 1 = from the previous one")
    p.add_argument("--switch-on", choices=["x", "F_e"], default="x", help="contact criterion")
    p.add_argument("--python", action="store_true",
                   help="the pythonfmu controller FMU (FMI 2.0; the host needs Python with numpy and scipy) "
                        "instead of the native one (C, no Python at run time; the default)")
    p.add_argument("--controller", metavar="MODULE:FUNCTION",
                   help="your own law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c instead of (3a)/(3b), as "
                        "module:function, file.py:function or module:factory(key=value); it must have a C "
                        "translation (one return of + - * / of its arguments and constants), native only")


def _export_modelica(args: argparse.Namespace) -> int:
    from ..modelica import modelica_modifier
    from ..params import load_scenario
    sc = load_scenario(args.scenario, overrides=_overrides(args))
    text = f"  FmuSwitch.Controllers.SwitchedController controller{modelica_modifier(sc, '    ')};\n"
    if args.out:
        from pathlib import Path
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    else:
        print(text, end="")
    return 0


def _export_fmu(args: argparse.Namespace) -> int:
    from ..modelica.exporter import export_fmu
    path = export_fmu(args.model, args.out, package=args.package, fmi_version=args.fmi_version)
    print(f"wrote {path} (FMI {args.fmi_version}.0 Model Exchange + Co-Simulation, from {args.model})")
    return 0


def _in_scratch(command):
    """``command`` with every temporary file it and its libraries make in one folder removed whole at the end
    (:func:`fmu_switch.scratch.scratch_folder`): an interrupt leaves no half-deleted build folder in /tmp."""
    def run(args: argparse.Namespace) -> int:
        from ..scratch import scratch_folder
        with scratch_folder("fmu_switch_export_"):
            return command(args)
    return run


def register(sub) -> None:
    """Add the ``export-controller``, ``export-loop``, ``export-ssp``, ``export-modelica`` and
    ``export-fmu`` sub-commands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``fmu-switch``.
    """
    p = sub.add_parser("export-controller", help="write the switched controller as a CS FMU",
                       description="Build the controller (3a)/(3b) of a scenario as a Co-Simulation FMU: "
                                   "native C (FMI 2.0 or 3.0, no Python at run time; the default) or "
                                   "pythonfmu (--python, FMI 2.0): inputs x, v, F_e, output F_c, "
                                   "the gains as parameters, the reference (4) embedded.")
    _common(p)
    p.add_argument("--fmi-version", type=int, choices=[2, 3], default=2, dest="fmi_version",
                   help="FMI version of the native FMU (default 2; the pythonfmu one is 2)")
    p.add_argument("--out", default="SwitchedController.fmu", help="FMU file or folder")
    p.set_defaults(func=_in_scratch(_export_controller))

    p = sub.add_parser("export-loop", help="write plant + controller as one container FMU",
                       description="Join a plant FMU and the scenario's controller FMU in fmpy's "
                                   "container: one FMI 2.0 CS FMU of the closed loop at the "
                                   "controller's rate.")
    _common(p)
    p.add_argument("--fmu", help="plant FMU, FMI 2.0 CS (default: the reference FMU)")
    p.add_argument("--map", action="append", default=[], metavar="OURS=THEIRS",
                   help="map a variable to the plant FMU's name, e.g. x=body.s (repeatable)")
    p.add_argument("--out", default="ClosedLoop.fmu", help="container FMU to write")
    p.set_defaults(func=_in_scratch(_export_loop))

    p = sub.add_parser("export-ssp", help="write plant + controller as an SSP 1.0 archive",
                       description="Write the closed loop of a scenario as an SSP 1.0 archive (.ssp): "
                                   "SystemStructure.ssd with components plant and controller, their "
                                   "connections and the default experiment; the two FMUs under resources/; "
                                   "the scenario's parameter values as parameter sets (.ssv) bound to the "
                                   "components. Runs in libcosim (CosimExecution.from_ssp_file) and "
                                   "fmpy.ssp.simulate_ssp.")
    _common(p, delay_default=1,
            delay_help="measurement delay of the controller FMU [samples]: 1 (default) = F_c from the "
                       "previous sample, which a Jacobi master (libcosim, fmpy.ssp) turns into exactly "
                       "`fmu-switch simulate --delay 1`; 0 = the feedthrough variant, the run without delay "
                       "only in a master that sets the controller's inputs before it reads F_c")
    p.add_argument("--fmu", help="plant FMU, FMI 2.0 CS (default: the reference FMU)")
    p.add_argument("--map", action="append", default=[], metavar="OURS=THEIRS",
                   help="map a variable to the plant FMU's name, e.g. x=body.s (repeatable)")
    p.add_argument("--out", default="Loop.ssp", help="SSP archive to write")
    p.set_defaults(func=_in_scratch(_export_ssp))

    p = sub.add_parser("export-modelica", help="write the controller of a scenario as a Modelica declaration",
                       description="Print (or write) a FmuSwitch.Controllers.SwitchedController "
                                   "declaration with the scenario's gains, period and reference tables.")
    p.add_argument("scenario", help="scenario name or TOML file")
    p.add_argument("--rate", type=float, help="controller rate [Hz]")
    p.add_argument("--t-end", type=float, dest="t_end", help="end time [s]")
    add_set_option(p)
    p.add_argument("--out", help="file to write (default: standard output)")
    p.set_defaults(func=_in_scratch(_export_modelica))

    p = sub.add_parser("export-fmu", help="export a Modelica model as an FMU (ME + CS)",
                       description="Export a class of the shipped Modelica package FmuSwitch (or of "
                                   "--package DIR) as an FMI 2.0 FMU (Model Exchange + Co-Simulation) "
                                   "through the PyPI `modelica` front end and the shared FMI C layer of "
                                   "the reference FMUs. The front end needs Python >= 3.12: this Python "
                                   "with the [modelica] extra, else (in a clone) .venv-modelica from "
                                   "`make modelica-venv`, else an environment made in the cache folder "
                                   "on first use from a python3.12 or later on the PATH.")
    p.add_argument("model", help="class, e.g. Plants.RigidContact (relative to the package) or qualified")
    p.add_argument("--out", required=True, help="FMU file to write (replaced only on success)")
    p.add_argument("--package", help="Modelica package directory (default: the shipped FmuSwitch, "
                                     "modelica/FmuSwitch in a clone)")
    p.add_argument("--fmi-version", type=int, choices=[2, 3], default=2, dest="fmi_version",
                   help="FMI version of the archive (default 2)")
    p.set_defaults(func=_in_scratch(_export_fmu))
