"""The package's one fixed-rate sample loop, in Python: every plant and every law goes through it.

Row ``k`` is the sample at ``t_k = t0 + k h`` (an integer counter, never
accumulated; :func:`fmu_switch.pipeline.sample_times`). Per row the loop asks
the run's *kind* (the 1-DOF master's, :mod:`fmu_switch.cosim`; an arm's,
:mod:`fmu_switch.arm.loop`) to

1. ``command(k)``: measure row k, check it by the plant's own divergence rule,
   compute the law ((3a)/(3b), a user's, an arm's operational-space law) and
   record the row; a return value other than None stops the run there (a
   divergence, a law that failed);
2. ``step(k)``: hold the inputs over ``[t_k, t_k + h)`` and step the plant
   (the compiled exchange or three FMI calls, a Model Exchange integration,
   a reference integration); an exception stops the run there;

and, where the law has a compiled form, lets ``stretch(k)`` run rows ``k ..``
in C (law and exchange, :mod:`fmu_switch.fastpath`, ``_native/``) up to the
row it hands back to be checked in full. The last row (``k = n``) is
measured and commanded but not stepped; a window of a long run that is not
its last stops before row ``n`` (the next window's first). What the run's
result is made of (columns, faults, attrs) stays with its kind; the loop
only orders the calls, so that sampling, the hold and where a run stops are
written once. N runs in lockstep (:mod:`fmu_switch.lockstep`, and the arms'
families) advance in C between the rows their masters check.
"""

from __future__ import annotations

from typing import Callable

__all__ = ["run_samples"]


def run_samples(n: int, command: Callable[[int], object], step: Callable[[int], None], *,
                final: bool = True, stretch: Callable[[int], tuple] | None = None) -> tuple[int, object]:
    """Run the rows of a run, 0 to n: command each, then step each but the last.

    Parameters
    ----------
    n : int
        The last row (``n`` periods).
    command : callable
        ``command(k) -> None | stop``: row k measured, checked, commanded and
        recorded; anything but None ends the run at row k.
    step : callable
        ``step(k)``: the plant stepped from ``t_k`` with the inputs of row k
        held; raises to end the run.
    final : bool
        The run's last window (or a whole run): row ``n`` is commanded;
        otherwise the loop stops before it.
    stretch : callable, optional
        ``stretch(k) -> (k_next, stop)``: rows ``k .. k_next - 1`` done in C;
        the loop goes on at ``k_next`` (a row to check in full, or the last),
        or ends with ``stop`` when it is not None.

    Returns
    -------
    (int, object)
        The row the run stopped at (``n`` when it ran to its end, ``n - 1``
        for a window) and the stop (None when it ran to its end).

    Raises
    ------
    Exception
        Whatever ``step`` raised: the kind reports it as the run's fault at
        the row its ``command`` saw last.
    """
    k = 0
    while True:
        if stretch is not None and k < n:
            k, stop = stretch(k)
            if stop is not None:
                return k, stop
        if k == n and not final:
            return n - 1, None              # a window's last row: the next window's first
        stop = command(k)
        if stop is not None:
            return k, stop
        if k == n:
            return n, None
        step(k)
        k += 1
