"""``fmu_switch.simulate``: any shipped scenario by name, the paper's 1-DOF ones and the arms'.

The entry point above the masters: a 1-DOF scenario goes to
:func:`fmu_switch.cosim.simulate`, an arm scenario (``planar-press``,
``panda-press``, or a TOML file with an ``[arm]`` / ``[robot]`` table) to its
arm's master (:mod:`fmu_switch.arm.kinds`). It sits above both so that the
1-DOF master never imports the arms, whose masters build on it.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

from .errors import ParameterError

__all__ = ["simulate"]


def simulate(scenario="paper-fig2", *, fmu=None, rate: float | None = None, t_end: float | None = None,
             overrides: Mapping[str, Any] | None = None, mapping: Mapping[str, str] | None = None,
             measurement=None, switch_on: str = "x", start_values: Mapping[str, float] | None = None,
             native: bool = True, interface: str | None = None, rtol: float | None = None,
             atol: float | None = None, controller: Callable[..., float] | None = None,
             output_interval: float | None = None, stream=None):
    """Co-simulate a scenario, 1-DOF or arm, at the controller's fixed rate.

    Parameters
    ----------
    scenario : str, Path or scenario object
        A shipped scenario name (``"paper-fig2"``, ``"planar-press"``), a TOML
        path, or a scenario. An arm scenario runs on its arm's master with
        ``fmu``, ``rate``, ``t_end`` and ``overrides``; its result has the 1-DOF
        columns along the wall normal plus the arm's.
    fmu : str or Path, optional
        The plant FMU; default the scenario's reference FMU.
    rate, t_end : float, optional
        Controller rate [Hz] and end time [s]; default the scenario's.
    overrides : mapping, optional
        Flat parameter overrides, as ``--set``.
    interface : {"cs", "me"}, optional
        Co-Simulation or Model Exchange (integrated by the master, events
        located); 1-DOF scenarios and the planar arm (the 7-joint arm's FMU is
        Co-Simulation only: refused by name).
    mapping, measurement, switch_on, start_values, native, rtol, atol, controller
        1-DOF scenarios only, as in :func:`fmu_switch.cosim.simulate`; given
        for an arm scenario they are refused by name.
    output_interval, stream
        Record every m-th sample, or stream the rows to a CSV file, as in
        :func:`fmu_switch.cosim.simulate` (1-DOF scenarios; refused by name for an arm's).

    Returns
    -------
    pandas.DataFrame
        As :func:`fmu_switch.cosim.simulate` (an arm's: see :func:`fmu_switch.arm.run_arm`).

    Raises
    ------
    ParameterError
        An option an arm's master does not take, or a bad value.

    Examples
    --------
    >>> df = simulate("planar-press", t_end=0.05)          # doctest: +SKIP
    """
    from .arm.kinds import arm_kind
    arm = arm_kind(scenario)
    if arm is None:
        from .cosim import simulate as simulate_one_dof
        return simulate_one_dof(scenario, fmu=fmu, rate=rate, t_end=t_end, overrides=overrides, mapping=mapping,
                                measurement=measurement, switch_on=switch_on, start_values=start_values,
                                native=native, interface=interface, rtol=rtol, atol=atol, controller=controller,
                                output_interval=output_interval, stream=stream)
    # what the arm's master does not take, as given (None: left at its default; the command
    # line always builds an ideal measurement and empty mappings)
    given = {"mapping": mapping or None, "start_values": start_values or None,
             "measurement": None if measurement is None or measurement.ideal else measurement,
             "rtol": rtol, "atol": atol, "controller": controller,
             "switch_on": None if switch_on == "x" else switch_on, "native": None if native else native,
             "output_interval": output_interval, "stream": stream}
    for name, value in given.items():
        if value is not None:
            raise ParameterError(name, value, "left at its default for an arm scenario (its master takes "
                                 "fmu, rate, t_end, overrides and, for the planar arm, interface; see fmu_switch.arm)")
    return arm.simulate(scenario, overrides=overrides, rate=rate, t_end=t_end, fmu=fmu, interface=interface)
