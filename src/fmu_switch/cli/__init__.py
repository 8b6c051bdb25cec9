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

__all__ = ["main", "run", "build_parser", "add_set_option", "mapping_from", "overrides_from"]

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
    interrupts = _Interrupts()        # first: an interrupt while the commands load is one line too
    command, args = "fmu-switch", None
    try:
        args = build_parser().parse_args(argv)
        command = f"fmu-switch {args.command}"
        status = int(args.func(args) or 0)
        sys.stdout.flush()                 # a closed pipe shows here, not at interpreter exit
        return status
    except FmuSwitchError as exc:
        print(f"{command}: error: {exc if args is None else _with_flag(exc, args)}", file=sys.stderr)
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
        print(f"{command}: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ImportError) as exc:
        # one line, whatever was running: what is kept (files are written whole or not at all); an
        # ImportError raised in place of the interrupt that struck an extension's loading is the interrupt
        interrupt = interrupts.behind(exc)
        if interrupt is None:
            raise
        interrupts.settle()
        exc = interrupt
        signum = getattr(exc, "signum", signal.SIGINT)
        kept = getattr(exc, "kept", "") or "the files written so far are whole (each is renamed into place complete)"
        print(f"{command}: interrupted by {signal.Signals(signum).name}; {kept}", file=sys.stderr)
        return 128 + int(signum)
    finally:
        interrupts.undo()


def run() -> None:
    """The ``fmu-switch`` program: :func:`main`, then exit with its status.

    An interrupt that comes once the command has ended (the interpreter
    shutting down) is ignored: the work is done and its files are written, so
    the exit status is the command's, not 130 or 143 with no line said.
    """
    status = main()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)
    _forget_unhandled_interrupt()
    sys.exit(status)


def _forget_unhandled_interrupt() -> None:
    """Clear CPython's "unhandled KeyboardInterrupt" mark before the interpreter exits.

    CPython marks an interrupt that ends a ``PyRun_*`` evaluation (C code of
    an extension running Python source, e.g. while numpy loads) as unhandled,
    and at exit kills the process with SIGINT when the mark is set, even when
    the interrupt was caught further up (here by :func:`main`, which has said
    its one line): the exit status would be -2 instead of 130. Every
    ``PyRun_*`` call clears the mark first; an empty one does just that.
    """
    if sys.implementation.name != "cpython":
        return
    try:
        import ctypes
        ctypes.pythonapi.PyRun_SimpleString(b"pass")
    except (ImportError, AttributeError, OSError):   # pragma: no cover - a Python without ctypes
        pass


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


class _Interrupts:
    """While a command runs: SIGTERM raises :class:`~fmu_switch.errors.Interrupted`, as Ctrl-C raises
    KeyboardInterrupt, and no interrupt is lost where Python cannot raise it.

    So that ``kill PID`` runs the same clean-up (a sweep's cluster shut down,
    temporary files removed) and ends with one line and exit status 143. Two
    places swallow an interrupt: a finalizer (a ``__del__``: Python prints
    "Exception ignored" and goes on), where it is sent again a moment later
    to be raised in ordinary code; and an extension's import (numpy's C API
    prints it through ``sys.excepthook`` and raises ImportError instead), where
    it is kept in :attr:`struck`, silently, for :func:`main` to report, and
    sent again in case the ImportError is caught on the way (an optional
    import). :meth:`settle` stops what is to come again once the command
    reports the interrupt. Off
    the main thread, where Python cannot set a handler, SIGTERM is left alone.
    """

    def __init__(self):
        from ..errors import Interrupted

        def handler(signum, frame):
            raise Interrupted(signum)
        self.struck: KeyboardInterrupt | None = None
        self._settled = False
        self._hooks = sys.unraisablehook, sys.excepthook
        sys.unraisablehook, sys.excepthook = self._unraisable, self._excepthook
        try:
            self._previous = signal.signal(signal.SIGTERM, handler)
        except ValueError:          # not the main thread (a test calling main() from a thread)
            self._previous = None

    def _send_again(self, value: KeyboardInterrupt) -> None:
        """Deliver a swallowed interrupt again in 50 ms, from a thread: raised in the hook, it would be
        swallowed too. :meth:`settle` calls it off once the command handles an interrupt."""
        import threading
        signum = getattr(value, "signum", signal.SIGINT)
        again = threading.Timer(0.05, lambda: None if self._settled else os.kill(os.getpid(), signum))
        again.daemon = True
        again.start()

    def _unraisable(self, info):
        if isinstance(info.exc_value, KeyboardInterrupt):
            self._send_again(info.exc_value)
            return
        self._hooks[0](info)

    def _excepthook(self, kind, value, tb):
        if isinstance(value, KeyboardInterrupt):
            # an ImportError follows; if the library catches it (an optional import), the interrupt
            # is not lost: it comes again
            self.struck = value
            self._send_again(value)
            return
        self._hooks[1](kind, value, tb)

    def settle(self) -> None:
        """The command handles an interrupt now: one that was to come again does not."""
        self._settled = True

    def behind(self, exc: BaseException) -> KeyboardInterrupt | None:
        """The interrupt ``exc`` is, or was raised in place of; None for an ordinary error."""
        seen = set()
        while exc is not None and id(exc) not in seen:
            if isinstance(exc, KeyboardInterrupt):
                return exc
            seen.add(id(exc))
            exc = exc.__cause__ or exc.__context__
        return self.struck

    def undo(self) -> None:
        """The hooks and the SIGTERM handler as they were; nothing sent again after the command."""
        self._settled = True
        sys.unraisablehook, sys.excepthook = self._hooks
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
