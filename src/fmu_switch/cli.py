"""Command line ``fmu-switch``: one sub-command per job.

Sub-commands live beside the module they drive; each ``cli_*`` module
exposes ``register(subparsers)``. Every :class:`~fmu_switch.errors.FmuSwitchError`
(bad parameter, bad file, FMU failure) ends with a one-line message on stderr
and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import FmuSwitchError
from .params import parse_assignment

__all__ = ["main", "build_parser", "add_set_option", "overrides_from"]

#: modules that add sub-commands, in the order shown by --help
_COMMAND_MODULES = ["cli_analysis", "cli_sim", "cli_reproduce", "cli_sweep", "cli_export"]


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--set name=value`` (repeatable) to a sub-command.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    """
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="NAME=VALUE", help="override a parameter (repeatable), e.g. b_f=9000")


def overrides_from(args: argparse.Namespace) -> dict[str, float]:
    """Parse the ``--set`` assignments of ``args`` into a dict.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments with an ``overrides`` list.

    Raises
    ------
    ParameterError
        For an unknown name or a value that is not a finite number.
    """
    return dict(parse_assignment(a) for a in getattr(args, "overrides", []) or [])


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available sub-command."""
    parser = argparse.ArgumentParser(prog="fmu-switch", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(f"{__package__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__package__}.{name}":
                continue  # not built yet
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 success, 1 a run that stopped early, 2 bad input or
        a failure reported by :class:`~fmu_switch.errors.FmuSwitchError`.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except FmuSwitchError as exc:
        print(f"fmu-switch {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        # an output path that cannot be written (missing folder, a file where a
        # folder should be, no permission): the user's input, not our bug
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"fmu-switch {args.command}: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"fmu-switch {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # output piped into `head` and closed early: not an error of ours
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
