"""What a run keeps of its samples: all, every m-th, or none in memory (streamed to a CSV file).

A run of 6e6 samples (60 s at 100 kHz) holds about 1 GB when every sample
is kept: its time grid, the four references, the plant outputs, F_c and the
result frame that copies them. fmpy users thin a record with
``output_interval``; here the controller still runs at its own rate and the
run goes *window after window* (:data:`WINDOW` samples, one plant going on
from window to window, :func:`fmu_switch.pipeline.next_window`), and this
module keeps what each window leaves:

* :func:`record_every` checks ``output_interval`` (a multiple of the period);
* :class:`Recorder` keeps every m-th row of each window (and the last), or
  writes them to a CSV as they come (``stream``), and feeds every row to
  :class:`fmu_switch.metrics.OnlineMetrics`, so that the run's metrics and
  bounce label are those of its full-rate samples;
* :func:`full_record_bytes` and :func:`check_memory`: a full record is
  refused before anything is allocated when it would not fit in the memory
  the process can have, with the options that fit.
"""

from __future__ import annotations

import contextlib
import json
import os
import resource
from pathlib import Path

import numpy as np

from .errors import FmuSwitchError, ParameterError
from .metrics import OnlineMetrics
from .pipeline import RunArrays, _read_only, step_count, whole_periods
from .results import _jsonable, atomic_write, sidecar_path, write_rows, write_text

__all__ = ["WINDOW", "record_every", "Recorder", "full_record_bytes", "record_bytes", "available_memory",
           "check_memory"]

#: samples per window of a thinned or streamed run: 2**16 rows of about 15 columns, 8 MB
WINDOW = 65_536
#: bytes a full record holds at its peak per sample and column: the loop's arrays, then the
#: result frame's copy of them (measured here, peak RSS of 2e6-sample runs: 187 B a sample
#: for paper-fig2's 9 columns, 237 B for paper-fig5's 12; bench/bench_long_run.py prints it)
_BYTES_PER_VALUE = 21


def record_every(scenario, output_interval) -> int:
    """Samples from one recorded row to the next: ``output_interval * rate``, an integer >= 1.

    Parameters
    ----------
    scenario : Scenario
        Its ``rate``.
    output_interval : float or None
        Seconds between recorded rows; None: every sample.

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        Not a positive multiple of the period ``1 / rate`` (to 1e-9 relative).
    """
    if output_interval is None:
        return 1
    try:
        m = whole_periods(float(output_interval) * scenario.rate)
    except (TypeError, ValueError):
        m = 0
    if m == 0:
        raise ParameterError("output_interval", output_interval,
                             f"a positive multiple of the controller period 1/rate = {1 / scenario.rate:g} s "
                             f"(rate {scenario.rate:g} Hz)")
    return m


def full_record_bytes(n: int, n_out: int, runs: int = 1, measured: bool = False) -> int:
    """Memory a run that keeps every sample needs at its peak [bytes].

    Parameters
    ----------
    n : int
        Steps of the run (rows ``0 .. n``).
    n_out : int
        Plant outputs (3, or 6 with a wrist).
    runs : int
        Runs held at once (a lockstep batch).
    measured : bool
        Whether the measured x, v, F_e are kept too.

    Returns
    -------
    int
    """
    # time, 4 references, outputs, F_c, mode (1 byte), the measured columns
    return record_bytes(n, 1 + 4 + n_out + 1 + (3 if measured else 0), runs)


def record_bytes(n: int, columns: int, runs: int = 1) -> int:
    """Memory of ``runs`` records of ``n + 1`` rows of ``columns`` float columns and a mode byte [bytes].

    Parameters
    ----------
    n : int
        Steps of the run.
    columns : int
        Float columns held per sample, the sampled references included.
    runs : int
        Runs held at once.

    Returns
    -------
    int
    """
    return int((n + 1) * runs * (columns * _BYTES_PER_VALUE + 2))


def available_memory() -> tuple[int | None, str]:
    """What more this process may allocate [bytes], and what bounds it.

    The least of the machine's available memory (``MemAvailable``), the
    room under the address-space limit (``RLIMIT_AS``, where one is set) and
    under the cgroup's memory limit (``memory.max``, where one is set).

    Returns
    -------
    (int or None, str)
        None where nothing can be read (not Linux).
    """
    bounds = []
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                bounds.append((int(line.split()[1]) * 1024, "available memory"))
    with contextlib.suppress(OSError, ValueError):
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            size = int(Path("/proc/self/statm").read_text().split()[0]) * os.sysconf("SC_PAGE_SIZE")
            bounds.append((max(soft - size, 0), "the address-space limit (ulimit -v)"))
    with contextlib.suppress(OSError, ValueError):
        cg = Path("/sys/fs/cgroup")
        limit = (cg / "memory.max").read_text().strip()
        if limit != "max":
            used = int((cg / "memory.current").read_text())
            bounds.append((max(int(limit) - used, 0), "the cgroup's memory limit"))
    if not bounds:
        return None, ""
    return min(bounds)


def check_memory(need: int, scenario) -> None:
    """Refuse a full record that would not fit, before anything is allocated.

    Parameters
    ----------
    need : int
        Its estimate (:func:`full_record_bytes`) [bytes].
    scenario : Scenario
        The run (its ``t_end`` and ``rate`` are named in the message).

    Raises
    ------
    ParameterError
        (``t_end``) naming the estimate, the memory available, an
        ``output_interval`` that fits, and ``stream`` (options of the 1-DOF
        master; an arm's run is refused with the same estimate).
    """
    if need < 2 ** 26:                # 64 MB: not worth reading /proc for
        return
    free, bound = available_memory()
    if free is None or need <= 0.8 * free:
        return
    # the first of 1, 2, 5 x 10^j samples whose record fits in half of what is free
    least = need / (0.5 * free)
    m = next(f * 10 ** j for j in range(12) for f in (1, 2, 5) if f * 10 ** j >= least)
    n = step_count(scenario.t0, scenario.t_end, scenario.rate)
    raise ParameterError("t_end", scenario.t_end,
                         f"a run that fits in memory: keeping all {n:.3g} samples at {scenario.rate:g} Hz needs "
                         f"about {need / 1e9:.3g} GB, {bound} leaves {free / 1e9:.3g} GB; record one row every "
                         f"{m / scenario.rate:g} s or more (--output-interval, output_interval=) or stream "
                         f"the rows to the file (--stream, stream=): then the memory does not grow with the run")


class Recorder:
    """The rows a run keeps, window after window, and its metrics from every sample.

    Parameters
    ----------
    h : float
        The run's sample period [s].
    windows : list of (float, float)
        Its intended contact windows (for the metrics).
    every : int
        Keep every ``every``-th sample (``t0 + k h`` with k a multiple), and the last row.
    stream : str or Path, optional
        Write the kept rows to this CSV as they come, not into memory (the
        format of :func:`fmu_switch.results.save_result`; the file and its
        JSON sidecar are in place when the run ends, no half file before).

    Notes
    -----
    Use as a context manager: an exception (an interrupt) inside it removes
    the half-written stream.
    """

    def __init__(self, h: float, windows, every: int, stream=None):
        self.every = every
        self.h = h
        self.online = OnlineMetrics(windows)
        self.stream = None if stream is None else Path(stream)
        self._parts: list = []
        self._columns: list | None = None
        self._stack = contextlib.ExitStack()
        self._file = None

    def __enter__(self) -> "Recorder":
        if self.stream is not None:
            tmp = self._stack.enter_context(atomic_write(self.stream))
            try:
                self._file = self._stack.enter_context(open(tmp, "wb"))
            except OSError as exc:
                self._stack.close()
                raise FmuSwitchError(f"cannot write result {self.stream}: {exc.strerror}") from None
        return self

    def __exit__(self, kind, exc, tb):
        self._stack.__exit__(kind, exc, tb)
        return False

    def add(self, part: RunArrays, k0: int, final: bool) -> None:
        """Keep what ``part`` (a window's rows, from the run's sample ``k0``) leaves.

        Parameters
        ----------
        part : RunArrays
            The window's result (its rows up to its last, or where the run stopped).
        k0 : int
            The run's sample of its first row.
        final : bool
            Whether the run's last row is its last (then kept whatever ``every``).
        """
        self.online.add(part)
        rows = len(part)
        keep = (k0 + np.arange(rows)) % self.every == 0
        if rows and (final or part.attrs["status"] != "ok"):
            keep[-1] = True                          # the run's last row, where it ended
        kept = {c: part[c][keep] for c in part.columns}
        if self._columns is None:
            self._columns = list(part.columns)
            if self._file is not None:
                self._file.write((",".join(self._columns) + "\n").encode())
        if self._file is not None:
            table = np.column_stack([kept[c].astype(float) for c in self._columns]) if rows else None
            if table is not None and len(table):
                try:
                    write_rows(self._file, table)
                except OSError as exc:
                    raise FmuSwitchError(f"cannot write result {self.stream}: {exc.strerror}") from None
        else:
            self._parts.append(kept)

    def finish(self, attrs: dict):
        """The run's result: its kept rows (none with ``stream``) and ``attrs`` with the metrics.

        Parameters
        ----------
        attrs : dict
            The last window's ``attrs`` (status, fault, stopped_at of the run).

        Returns
        -------
        pandas.DataFrame
            With ``attrs["output_interval"]`` [s], ``attrs["metrics"]`` (the
            :class:`~fmu_switch.metrics.RunMetrics` of every sample) and
            ``attrs["bounce"]`` (its :func:`~fmu_switch.metrics.bounce_label`);
            with ``stream``, ``attrs["stream"]`` the file.
        """
        out = dict(attrs)
        out.update(output_interval=self.every * self.h, metrics=_read_only(self.online.metrics().to_dict()),
                   bounce=_read_only(self.online.label()))
        columns = self._columns or ["time"]
        if self._file is not None:
            out["stream"] = str(self.stream)
            data = {c: np.zeros(0, dtype=np.int8 if c == "mode" else float) for c in columns}
            try:
                write_text(sidecar_path(self.stream), json.dumps(_jsonable(out), indent=1))
            except OSError as exc:
                raise FmuSwitchError(f"cannot write result {self.stream}: {exc.strerror}") from None
            self._file.flush()
            self._stack.close()                      # the CSV in place, beside its sidecar
        else:
            data = {c: np.concatenate([p[c] for p in self._parts]) for c in columns}
        return RunArrays(data, out).to_frame()
