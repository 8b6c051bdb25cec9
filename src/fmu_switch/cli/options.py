"""Options that several sub-commands share: ``--set``, ``--map``."""

from __future__ import annotations

import argparse

from ..errors import ParameterError
from ..interface import parse_mapping
from ..params import parse_assignment

__all__ = ["add_set_option", "overrides_from", "mapping_from", "starts_from"]


def scenario_help(*, arms: bool = True, what: str = "") -> str:
    """The help of a ``scenario`` argument: every shipped name (read from the package), or a TOML path.

    Parameters
    ----------
    arms : bool
        List the arms' scenarios too (the command takes them).
    what : str
        Said of the arms after their names (e.g. how the command reads them).
    """
    from ..arm.kinds import names_an_arm
    from ..params import scenario_names
    names = scenario_names()
    one_dof = [n for n in names if not names_an_arm(n)]
    listed = ", ".join(names if arms else one_dof) + (f": {what}" if arms and what else "")
    return f"scenario name ({listed}) or TOML path"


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
    from ..arm.kinds import arm_kind
    arm = arm_kind(getattr(args, "scenario", None))      # an arm scenario has parameters of its own
    names = arm.parameters() if arm is not None else None
    return dict(parse_assignment(a, names) for a in getattr(args, "overrides", []) or [])


def mapping_from(args: argparse.Namespace) -> dict[str, str]:
    """Parse the ``--map ours=theirs`` items of ``args`` into a name mapping.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments with a ``map`` list.

    Returns
    -------
    dict
        Our name -> the FMU's name.

    Raises
    ------
    ParameterError
        Naming ``--map``: an item without ``=`` or an unknown name of ours.
    """
    try:
        return parse_mapping(getattr(args, "map", None) or [])
    except ParameterError as exc:
        raise ParameterError("--map", exc.value, exc.allowed) from None


def starts_from(args: argparse.Namespace) -> dict[str, float]:
    """Parse the ``--start NAME=VALUE`` items of ``args`` (the FMU's own variables).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments with a ``start`` list.

    Returns
    -------
    dict
        The FMU's variable name -> value.

    Raises
    ------
    ParameterError
        Naming ``--start``: an item without ``=`` or a value that is not a finite number.
    """
    from ..params import parse_number
    out = {}
    for item in getattr(args, "start", None) or []:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ParameterError("--start", item, "the form NAME=VALUE, e.g. --start spring.c=1e4")
        out[name.strip()] = parse_number(f"--start {name.strip()}", text.strip())
    return out
