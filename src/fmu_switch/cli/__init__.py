"""Command line ``fmu-switch``: one sub-command per job.

One module per command group in this package (``analysis``, ``sim``,
``reproduce``, ``sweep``, ``export``), each with ``register(subparsers)``;
shared options in :mod:`fmu_switch.cli.options`. Every :class:`~fmu_switch.errors.FmuSwitchError`
(bad parameter, bad file, FMU failure) ends with a one-line message on stderr
and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from ..errors import FmuSwitchError
from .options import add_set_option, mapping_from, overrides_from

__all__ = ["main", "build_parser", "add_set_option", "mapping_from", "overrides_from"]

#: modules that add sub-commands, in the order shown by --help
_COMMAND_MODULES = ["analysis", "sim", "reproduce", "sweep", "export"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available sub-command."""
    from .. import __version__
    parser = argparse.ArgumentParser(prog="fmu-switch", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"fmu-switch {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{name}").register(sub)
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
    previous = _terminate_as_interrupt()
    try:
        status = int(args.func(args) or 0)
        sys.stdout.flush()                 # a closed pipe shows here, not at interpreter exit
        return status
    except FmuSwitchError as exc:
        print(f"fmu-switch {args.command}: error: {_with_flag(exc, args)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # output piped into `head` and closed early: not an error of ours; point
        # stdout at devnull so that the interpreter's final flush is silent too
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:
        # an output path that cannot be written (missing folder, a file where a
        # folder should be, no permission): the user's input, not our bug
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"fmu-switch {args.command}: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        # one line, whatever was running: what is kept (files are written whole or not at all)
        signum = getattr(exc, "signum", signal.SIGINT)
        kept = getattr(exc, "kept", "") or "the files written so far are whole (each is renamed into place complete)"
        print(f"fmu-switch {args.command}: interrupted by {signal.Signals(signum).name}; {kept}", file=sys.stderr)
        return 128 + int(signum)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _with_flag(exc, args: argparse.Namespace):
    """A parameter error that names no source, named by the flag the value came from (``--rate``, ``--set b_f``)."""
    from ..errors import ParameterError
    if not isinstance(exc, ParameterError):
        return exc
    python_side = str(exc.where or "").startswith(("keyword ", "overrides["))   # how the CLI passed it on
    if exc.where and not python_side:
        return exc
    name = str(exc.name)
    given = [a.partition("=")[0].strip() for a in getattr(args, "overrides", None) or []]
    if name in given:
        where = f"--set {name}"
    elif getattr(args, name, None) is not None and name not in ("command", "func", "overrides"):
        where = f"--{name.replace('_', '-')}"
    else:
        return exc
    return ParameterError(exc.name, exc.value, exc.allowed, where=where)


def _terminate_as_interrupt():
    """SIGTERM raises :class:`~fmu_switch.errors.Interrupted`, as Ctrl-C raises KeyboardInterrupt.

    So that ``kill PID`` runs the same clean-up (a sweep's cluster shut down,
    temporary files removed) and ends with one line and exit status 143.
    Returns the handler it replaced (None off the main thread, where Python
    cannot set one).
    """
    from ..errors import Interrupted

    def handler(signum, frame):
        raise Interrupted(signum)
    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:          # not the main thread (a test calling main() from a thread)
        return None

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
