"""Plant FMUs: load, map variables, run in co-simulation. The only fmpy user.

:class:`PlantFMU` opens an FMI 2.0 or 3.0 FMU through its Co-Simulation
interface, or through Model Exchange (integrated by
:mod:`fmu_switch.model_exchange`) when that is all it has or when asked,
checks before anything runs that it has the variables the controller needs
(input ``F_c``, outputs ``x``, ``v``, ``F_e``; ``x_t``, ``v_t``, ``F_t`` when
present) as scalar reals without a direct feedthrough from ``F_c``, maps them
to the FMU's own names when those differ (``mapping={"x": "body.s"}``), and
offers the calls the fixed-rate master needs, bound once to the FMU's C
functions so the stepping loop pays no per-call wrapping.

Start values go only where the FMI standard lets a master set them before
initialisation (:func:`settable_before_init`); during initialisation ``F_c``
holds the value the master passes to :meth:`PlantFMU.start` (the law at the
scenario's initial state, see :mod:`fmu_switch.cosim`), as fmpy and fmusim
hold the first value of an input file.

An FMU is native code and runs with the user's rights: open only FMUs you trust.
"""

from __future__ import annotations

import atexit
import contextlib
import copy
import ctypes
import itertools
import os
import shutil
import tempfile
import threading
import weakref
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Mapping

from .errors import FMI_STATUS, FmuCallError, FmuError, FmuSwitchWarning, ParameterError
from .interface import INPUT, REQUIRED_OUTPUTS, WRIST_OUTPUTS, parse_mapping, reference_fmu

__all__ = ["PlantFMU", "StepFunctions", "FmuCallError", "reference_fmu", "settable_before_init", "claim_fmi2_logging",
           "INTERFACES"]

#: the FMI interfaces a plant can be driven through
INTERFACES = ("cs", "me")
#: extraction folders shared by PlantFMU.instances: folder -> number of open instances
_SHARED_COUNT: dict = {}
_SHARED_LOCK = threading.Lock()
#: fmpy's FMU classes chdir into the binaries folder while they load the
#: library and chdir back to the folder they found: two threads doing it at
#: once can leave the process in one of their extraction folders, which is
#: removed later, and every later getcwd() fails (Errno 2); so one at a time
_FMPY_LOAD_LOCK = threading.Lock()
#: idle open plants of :meth:`PlantFMU.borrowed`, by file version and options, least recently used first
_POOL: dict = {}
_POOL_LOCK = threading.Lock()
#: most idle plants the pool keeps
POOL_SIZE = 8


def _close_pool() -> None:
    """Close the idle plants (their instances, their extraction folders) at exit."""
    with _POOL_LOCK:
        plants = [p for v in _POOL.values() for p in v]
        _POOL.clear()
    for p in plants:
        p.close()


def _forget_pool_in_child() -> None:
    """A forked child leaves its parent's plants alone: their folders are the parent's to remove."""
    for v in _POOL.values():
        for p in v:
            p._fmu = p._dir = None
    _POOL.clear()


atexit.register(_close_pool)
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool_in_child)


def pool_take(key):
    """An idle plant of ``key`` from the process's pool (the most recently used), or None.

    ``key`` is ``(path, version, ...)``: the plants of the same path at
    another version (the file changed) are closed. Shared by
    :meth:`PlantFMU.borrowed` and the arms' FMUs (``PlanarArmFMU.borrowed``).

    Parameters
    ----------
    key : tuple
        The resolved path, the file's version, then the plant's options.
    """
    plant, stale = None, []
    with _POOL_LOCK:
        for k in [k for k in _POOL if k[0] == key[0] and k[1] != key[1]]:
            stale += _POOL.pop(k)               # the file changed: its old plants go
        idle = _POOL.get(key)
        if idle:
            plant = idle.pop()
            _POOL[key] = _POOL.pop(key)         # most recently used last
    for old in stale:
        old.close()
    return plant


def pool_give(key, plant) -> None:
    """Hand an open plant back to the pool under ``key``; beyond :data:`POOL_SIZE` the least recently used are closed.

    Parameters
    ----------
    key : tuple
        As for :func:`pool_take`.
    plant : object
        An open plant, ready for its next run; ``close()`` frees it.
    """
    evicted = []
    with _POOL_LOCK:
        _POOL.setdefault(key, []).append(plant)
        while sum(len(v) for v in _POOL.values()) > POOL_SIZE:
            first = next(iter(_POOL))
            evicted.append(_POOL[first].pop(0))
            if not _POOL[first]:
                del _POOL[first]
    for old in evicted:
        old.close()


def fmpy_object(cls, **kwargs):
    """``cls(**kwargs)`` for one of fmpy's FMU classes, one thread at a time (see :data:`_FMPY_LOAD_LOCK`).

    Parameters
    ----------
    cls : type
        ``fmpy.fmi2.FMU2Slave``, ``FMU2Model``, ``fmpy.fmi3.FMU3Slave`` or ``FMU3Model``.
    **kwargs
        Its constructor's arguments.
    """
    with _FMPY_LOAD_LOCK:
        return cls(**kwargs)


_TYPE_NAMES = ("Real", "Float64")


def settable_before_init(var) -> bool:
    """Whether the FMI standard lets a master set ``var`` before initialisation.

    FMI 2.0 (section 2.2.7, table of ``initial``) and FMI 3.0 (section 2.4.7):
    inputs, and variables with ``initial = "exact"`` or ``"approx"`` (the
    default of a parameter is ``exact``); never constants, independents or
    calculated parameters (FMI 3 structural parameters only in configuration
    mode, not here).

    Parameters
    ----------
    var : fmpy.model_description.ModelVariable

    Returns
    -------
    bool
    """
    if var.variability == "constant" or var.causality in ("independent", "calculatedParameter",
                                                          "structuralParameter"):
        return False
    if var.causality == "input":
        return True
    initial = var.initial or ("exact" if var.causality == "parameter" else "calculated")
    return initial in ("exact", "approx")



def _safe_extract(path: Path, folder: Path) -> None:
    """Unzip ``path`` into ``folder``, refusing entries that would land outside it."""
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                name = info.filename
                parts = PurePosixPath(name.replace("\\", "/")).parts
                if name.startswith(("/", "\\")) or ":" in name or ".." in parts:
                    raise FmuError(f"{path}: zip entry {name!r} would be extracted outside the "
                                   "FMU folder; refusing to open this FMU")
            zf.extractall(folder)
    except zipfile.BadZipFile as exc:
        raise FmuError(f"{path}: not a valid FMU (zip archive): {exc}") from None
    except OSError as exc:
        raise FmuError(f"{path}: cannot extract: {exc}") from None


@dataclass(frozen=True)
class _Var:
    name: str          # our name
    fmu_name: str      # the FMU's name
    vr: int


#: the FMI calls of the compiled exchange (``_native/advance.c``), in its context's order: set, step, get
EXCHANGE_CALLS = {2: ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal"),
                  3: ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64")}


def exchange_addresses(lib, fmi_version: int) -> tuple[int, int, int]:
    """The C addresses of an FMU library's set, step and get calls, for the compiled exchange.

    Parameters
    ----------
    lib : ctypes.CDLL
        A handle on the FMU's loaded library.
    fmi_version : {2, 3}

    Returns
    -------
    tuple of int
    """
    return tuple(ctypes.cast(getattr(lib, n), ctypes.c_void_p).value for n in EXCHANGE_CALLS[fmi_version])


@dataclass(frozen=True)
class StepFunctions:
    """The calls of one plant instance that the stepping loop makes, bound once.

    Each function returns the FMI status. ``get(component, vr_out, n, out)``
    fills ``out`` (a ctypes array or pointer) with the outputs in
    ``PlantFMU.output_names`` order; ``set(component, vr_in, 1, inp)`` applies
    ``inp[0]`` as F_c; ``step(component, c_double(t), c_double(h), 1)``.

    Attributes
    ----------
    get, set, step : callable
        The FMU's get-real, set-real and do-step functions.
    component : ctypes.c_void_p
        The FMU instance.
    vr_out, vr_in : ctypes array of c_uint32
        Value references of the outputs and of F_c.
    out, inp : ctypes array of c_double
        Buffers for the outputs and the input.
    addresses : tuple of int
        C addresses of (set, step, get), for the compiled exchange.
    """

    get: object
    set: object
    step: object
    component: ctypes.c_void_p
    vr_out: object
    vr_in: object
    out: object
    inp: object
    addresses: tuple


# FMI 2 log messages: fmpy's logger proxy (which formats the variadic message
# in C) keeps ONE global pointer, to the Python logger registered last, and
# calls it for every FMU. So one logger for the process, never freed (a freed
# one crashed the process at the next message), which hands each message to
# the instance whose componentEnvironment it carries (else all of a batch's
# messages went to the instance opened last).
_LOG_TARGETS: "weakref.WeakValueDictionary[int, PlantFMU]" = weakref.WeakValueDictionary()
_LOG_IDS = itertools.count(1)
_FMI2_LOGGER = None


def _register_logging(plant) -> int:
    """A new componentEnvironment value that routes log messages to ``plant``."""
    key = next(_LOG_IDS)
    _LOG_TARGETS[key] = plant
    return key


_LOGGING_LOCK = threading.Lock()


def _fmi2_logger():
    """The process's one FMI 2 logger callback (see above), made once under a lock (never two)."""
    global _FMI2_LOGGER
    with _LOGGING_LOCK:
        if _FMI2_LOGGER is None:
            from fmpy import fmi2

            def log(env, *rest):
                plant = _LOG_TARGETS.get(env) if env is not None else None
                if plant is not None:
                    plant._logger(env, *rest)
            _FMI2_LOGGER = fmi2.fmi2CallbackLoggerTYPE(log)
        return _FMI2_LOGGER


def fmi2_callbacks(owner):
    """FMI 2 callbacks whose log messages reach ``owner._logger`` (and nobody else's).

    For every driver of an FMI 2 FMU in the package (:class:`PlantFMU`, the
    arms' FMUs): the process's one logger behind fmpy's proxy (which formats
    the variadic message in C), routed by the componentEnvironment that
    identifies ``owner``; fmpy's calloc/free. Keep the returned structure
    alive as long as the instance.

    Parameters
    ----------
    owner : object
        Has ``_logger(env, instanceName, status, category, message)``; held weakly.

    Returns
    -------
    fmpy.fmi2.fmi2CallbackFunctions
    """
    from fmpy import fmi2
    cb = fmi2.fmi2CallbackFunctions()
    cb.componentEnvironment = _register_logging(owner)
    cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
    cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
    proxy = _log_proxy()
    if proxy is not None:                 # ours: formats the variadic message in C, target never replaced
        cb.logger = fmi2.fmi2CallbackLoggerTYPE(proxy)
    else:
        cb.logger = _fmi2_logger()
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(ctypes.byref(cb))  # fmpy's proxy formats the message (see claim_fmi2_logging)
        except Exception:  # pragma: no cover - proxy missing on exotic platforms
            pass
    return cb


#: the package's FMI 2 logger proxy once looked up: [address or None, the callback its C target holds]
_PROXY: list = []
_PROXY_LOCK = threading.Lock()


def _log_proxy() -> "int | None":
    """The address of the package's FMI 2 logger proxy (``_native/advance.c``), its target set; None without a C compiler.

    The callback the C target points at is kept here for the process's life;
    at exit the target is cleared first, so that an FMU freed later in the
    shutdown logs into nothing rather than into a collected callback.
    """
    with _PROXY_LOCK:
        if not _PROXY:
            from .fastpath import load_log_proxy
            found = load_log_proxy()
            target = _fmi2_logger()
            if found is not None:
                address, set_target = found
                set_target(ctypes.cast(target, ctypes.c_void_p))
                atexit.register(set_target, None)       # runs before _close_pool (registered earlier)
            _PROXY.extend([None if found is None else found[0], target])
        return _PROXY[0]


def claim_fmi2_logging() -> None:
    """Point fmpy's logger proxy at the process's one logger again, where the package's own proxy is missing.

    fmpy's proxy keeps one target for the process, which every later fmpy
    instantiation with its own callbacks (``fmpy.simulate_fmu``, a user's
    ``FMU2Slave.instantiate()``) replaces with a callback freed with that FMU
    object; a plant started after such a call claims it back. Without a C
    compiler only (with one, the plants' logger is the package's own,
    ``fmi2_callbacks``, and nothing can take it). The claim is made at
    each start: a message between a foreign fmpy call and the next start
    (another thread's run, a ``close``) can still reach the freed callback,
    which only the package's own proxy rules out.
    """
    if _log_proxy() is not None:
        return
    try:
        from fmpy import fmi2
        from fmpy.logging import addLoggerProxy
    except Exception:  # pragma: no cover - proxy missing on exotic platforms
        return
    claim = fmi2.fmi2CallbackFunctions()
    claim.logger = _fmi2_logger()
    addLoggerProxy(ctypes.byref(claim))


class PlantFMU:
    """A plant FMU opened for fixed-rate co-simulation.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (FMI 2.0 or 3.0, Co-Simulation or Model Exchange).
    mapping : mapping, optional
        Our variable name -> the FMU's, for FMUs whose names differ:
        ``{"x": "body.s", "F_c": "force.f"}``. Parameters can be mapped too.
    interface : {"cs", "me"}, optional
        Drive the FMU through Co-Simulation (its own ``doStep``) or Model
        Exchange (integrated here); default Co-Simulation when the FMU has it.
    rtol : float, optional
        Relative tolerance of the Model Exchange integration (CVode), default 1e-8.
    atol : float, optional
        Its absolute tolerance per state; default ``rtol`` times the state's nominal.
    _shared_dir : Path, optional
        Internal (:meth:`instances`): an extraction folder shared with other
        instances, removed when the last of them closes.
    _like : PlantFMU, optional
        Internal (:meth:`instances`): an open instance of the same FMU whose
        model description and fmpy function table this one reuses.

    Raises
    ------
    FmuError
        When the file is missing or not an FMU, lacks the interface asked
        for (or has neither), has no binary for this platform, lacks a
        required variable (named) or has it with the wrong type, causality
        or dimension, or declares a direct feedthrough from F_c to an output.
    ParameterError
        For an unknown ``interface`` or a bad ``rtol``.

    Notes
    -----
    Use as a context manager, or call :meth:`close`: it frees the instance
    and removes the temporary folder the FMU was extracted into.
    """

    #: a position ``|x|`` beyond this [m] (or a nan) ends a run as diverged: the 1-DOF plant's rule,
    #: declared here as each arm's plant declares its own (the sample loop's kinds read it)
    DIVERGED = 1e3

    def __init__(self, path, mapping: Mapping[str, str] | None = None, *, interface: str | None = None,
                 rtol: float | None = None, atol: float | None = None, _shared_dir: Path | None = None,
                 _like: "PlantFMU | None" = None):
        import fmpy
        from fmpy.model_description import read_model_description

        from .model_exchange import DEFAULT_RTOL
        from .params import check_number

        self.path = Path(path)
        self.mapping = parse_mapping(mapping)
        self.log: list[str] = []
        self._fmu = None
        self._stepper = None
        self._initialized = False
        self._dir: Path | None = None
        if interface is not None and interface not in INTERFACES:
            raise ParameterError("interface", interface, "cs (Co-Simulation) or me (Model Exchange)")
        self.rtol = DEFAULT_RTOL if rtol is None else check_number("rtol", rtol, lo=0.0, hi=1.0, hi_open=True)
        self.atol = None if atol is None else check_number("atol", atol, lo=0.0)
        if not self.path.is_file():
            raise FmuError(f"FMU file {self.path} does not exist")
        if _like is not None:
            # another instance of the same extraction (PlantFMU.instances): its
            # description was read and checked once; reading it again per
            # instance cost 3 ms of a 128-run batch's 5 ms per run
            md = _like.model_description
            self.model_description, self.fmi_version, self.interface = md, _like.fmi_version, _like.interface
            self.model_name, self.guid, self._vars = _like.model_name, _like.guid, _like._vars
            self.input, self.outputs, self.wrist_outputs = _like.input, _like.outputs, _like.wrist_outputs
            self.output_names = list(_like.output_names)
        else:
            try:
                md = read_model_description(str(self.path), validate=True)
            except Exception as exc:  # fmpy raises bare Exceptions with a message
                raise FmuError(f"{self.path}: cannot read modelDescription.xml: {exc}") from None
            self.model_description = md
            self.fmi_version = int(md.fmiVersion.split(".")[0])
            self.interface = self._choose_interface(md, interface)
            self.model_name, self.guid = md.modelName, md.guid
            self._vars = {v.name: v for v in md.modelVariables}
            self.input = self._resolve(INPUT, causality=("input",))
            self.outputs = [self._resolve(n, causality=("output", "local")) for n in REQUIRED_OUTPUTS]
            self.wrist_outputs = [self._resolve(n, causality=("output", "local"))
                                  for n in WRIST_OUTPUTS if self._fmu_name(n) in self._vars]
            self.output_names = [v.name for v in self.outputs + self.wrist_outputs]
            self._check_feedthrough(md)
        self._shared = _shared_dir is not None
        if self._shared:
            with _SHARED_LOCK:
                _SHARED_COUNT[_shared_dir] = _SHARED_COUNT.get(_shared_dir, 0) + 1
        self._dir = Path(tempfile.mkdtemp(prefix="fmu_switch_")) if _shared_dir is None else _shared_dir
        try:
            if _shared_dir is None:
                _safe_extract(self.path, self._dir)
            if _like is None:
                self._check_binary(fmpy)
            self._instantiate(fmpy, _like)
        except BaseException:
            self.close()
            raise

    @property
    def _interface_md(self):
        md = self.model_description
        return md.coSimulation if self.interface == "cs" else md.modelExchange

    def _choose_interface(self, md, asked: str | None) -> str:
        have = [name for name, part in (("cs", md.coSimulation), ("me", md.modelExchange)) if part is not None]
        if not have:
            other = " (it has Scheduled Execution only)" if getattr(md, "scheduledExecution", None) else ""
            raise FmuError(f"{self.path}: the FMU has neither Co-Simulation nor Model Exchange{other}; "
                           "a fixed-rate co-simulation needs one of them")
        if asked is None:
            return have[0]
        if asked not in have:
            names = {"cs": "Co-Simulation", "me": "Model Exchange"}
            raise FmuError(f"{self.path}: interface = {asked!r} asked for, but the FMU has no "
                           f"{names[asked]} interface; it has {', '.join(names[h] for h in have)}")
        return asked

    # -- variables -------------------------------------------------------
    def _fmu_name(self, name: str) -> str:
        return self.mapping.get(name, name)

    def _resolve(self, name: str, causality: tuple[str, ...]) -> _Var:
        fmu_name = self._fmu_name(name)
        var = self._vars.get(fmu_name)
        mapped = f" (mapped from `{name}`)" if fmu_name != name else ""
        if var is None:
            raise FmuError(f"{self.path}: the FMU has no variable `{fmu_name}`{mapped}; "
                           f"map our `{name}` to the FMU's own variable ({name}=<FMU variable>)")
        if var.type not in _TYPE_NAMES:
            raise FmuError(f"{self.path}: variable `{fmu_name}`{mapped} has type {var.type}; "
                           "expected Real (FMI 2) or Float64 (FMI 3)"
                           + ("; Float32 signals are not exchanged, map a Float64 variable"
                              if var.type == "Float32" else ""))
        if getattr(var, "dimensions", None):
            shape = "x".join(str(d) for d in (var.shape or ())) or f"{len(var.dimensions)}-dimensional"
            raise FmuError(f"{self.path}: variable `{fmu_name}`{mapped} is an array ({shape}); "
                           f"our `{name}` must be a scalar: map it to one scalar variable")
        if var.causality not in causality:
            raise FmuError(f"{self.path}: variable `{fmu_name}`{mapped} has causality "
                           f"{var.causality}; expected {' or '.join(causality)}")
        return _Var(name, fmu_name, var.valueReference)

    def _check_feedthrough(self, md) -> None:
        """Refuse an output that the ModelStructure says F_c drives directly.

        With a direct feedthrough the sampled law and the plant form an
        algebraic loop at every sample (F_c(t_k) depends on outputs that
        depend on F_c(t_k)). An FMU that declares no dependencies is taken as
        having none (pythonfmu writes none; FMI 2 would read it as "all").
        """
        f_c = self._vars[self.input.fmu_name]
        for unknown in md.outputs:
            ours = next((v.name for v in self.outputs + self.wrist_outputs
                         if v.fmu_name == unknown.variable.name), None)
            if ours is not None and unknown.dependencies and f_c in unknown.dependencies:
                raise FmuError(f"{self.path}: output `{unknown.variable.name}` (our `{ours}`) depends "
                               f"directly on the input `{f_c.name}` (our `F_c`) in its ModelStructure: the "
                               "sampled controller and the plant would form an algebraic loop at every "
                               "sample; fmu_switch needs plants in which F_c acts through the states")

    def has(self, name: str) -> bool:
        """True when the FMU has a scalar Real/Float64 variable for our ``name`` (after mapping).

        Parameters
        ----------
        name : str
            Our name (or the FMU's, when not mapped).

        Returns
        -------
        bool
        """
        var = self._vars.get(self._fmu_name(name))
        return var is not None and var.type in _TYPE_NAMES and not getattr(var, "dimensions", None)

    def parameter_names(self) -> list[str]:
        """Our names of the FMU's tunable parameters and start values it accepts."""
        inverse = {v: k for k, v in self.mapping.items()}
        return [inverse.get(v.name, v.name) for v in self._vars.values()
                if v.causality == "parameter" and v.type in _TYPE_NAMES]

    def _check_binary(self, fmpy) -> None:
        """The shared library for this platform must be in the FMU."""
        from fmpy import sharedLibraryExtension
        folder = fmpy.platform if self.fmi_version == 2 else fmpy.platform_tuple
        lib = self._dir / "binaries" / folder / (self._interface_md.modelIdentifier + sharedLibraryExtension)
        if not lib.is_file():
            have = sorted(p.name for p in (self._dir / "binaries").glob("*")) if (self._dir / "binaries").is_dir() else []
            raise FmuError(f"{self.path}: no binary for this platform (expected binaries/{folder}/"
                           f"{lib.name}; the FMU has {', '.join(have) or 'no binaries'}); rebuild it "
                           "from its sources with `fmpy compile` if it ships them")

    # -- lifetime --------------------------------------------------------
    def _logger(self, *args):
        # FMI 2: (env, instanceName, status, category, message); FMI 3: (env, status, category, message)
        status, message = (args[2], args[4]) if self.fmi_version == 2 else (args[1], args[3])
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        label = FMI_STATUS[status] if 0 <= status < len(FMI_STATUS) else str(status)
        self.log.append(f"[{label}] {text}")

    def _new_fmpy_object(self, cls, kw, like):
        """fmpy's object for this instance; a copy of ``like``'s when it has one.

        fmpy binds the ~50 FMI functions by inspecting its own signatures on
        every construction (3 ms); a copy shares that table. The copy opens
        the library once more, so that its own ``freeLibrary`` on close
        balances the count and the code stays loaded for the others.
        """
        if like is None or like._fmu is None:
            return fmpy_object(cls, **kw)
        fmu = copy.copy(like._fmu)
        fmu.dll = ctypes.cdll.LoadLibrary(like._fmu.dll._name)
        fmu.component = None
        return fmu

    def _instantiate(self, fmpy, like: "PlantFMU | None" = None) -> None:
        md = self.model_description
        kw = dict(guid=md.guid, modelIdentifier=self._interface_md.modelIdentifier,
                  unzipDirectory=str(self._dir), instanceName="plant")
        me = self.interface == "me"
        try:
            if self.fmi_version == 2:
                from fmpy import fmi2
                self._fmu = self._new_fmpy_object(fmi2.FMU2Model if me else fmi2.FMU2Slave, kw, like)
                cb = fmi2_callbacks(self)
                self._callbacks = cb
                self._fmu.instantiate(callbacks=cb, loggingOn=True)
            elif self.fmi_version == 3:
                from fmpy import fmi3
                self._fmu = self._new_fmpy_object(fmi3.FMU3Model if me else fmi3.FMU3Slave, kw, like)
                self._fmu.instantiate(loggingOn=True, logMessage=self._logger)
            else:
                raise FmuError(f"{self.path}: FMI version {md.fmiVersion} is not supported; expected 2.0 or 3.0")
        except FmuError:
            raise
        except Exception as exc:
            detail = f"; FMU log: {' | '.join(self.log[-5:])}" if self.log else ""
            raise FmuError(f"{self.path}: cannot load or instantiate the FMU: {exc}{detail}") from None
        self._bind()

    def _bind(self) -> None:
        """Fetch the C functions once, for the stepping loop.

        They come from a handle of our own on the FMU's library (the same
        loaded code) with ``argtypes`` left unset: ctypes then passes the
        pointer and c_double objects as they are, which costs about half of
        a call through fmpy's typed wrappers. fmpy's own functions stay as they are.
        """
        lib = ctypes.CDLL(self._fmu.dll._name)
        n_out = len(self.outputs + self.wrist_outputs)
        self._vr_out = (ctypes.c_uint32 * n_out)(*[v.vr for v in self.outputs + self.wrist_outputs])
        self._vr_in = (ctypes.c_uint32 * 1)(self.input.vr)
        self._out = (ctypes.c_double * n_out)()
        self._in = (ctypes.c_double * 1)()
        # addresses of (set, step, get) for the compiled exchange (fastpath); a
        # Model Exchange plant has no doStep: its step is the Python integration
        self._addresses = None if self.interface == "me" else exchange_addresses(lib, self.fmi_version)
        if self.fmi_version == 2:
            get, put = lib.fmi2GetReal, lib.fmi2SetReal
            step = None if self.interface == "me" else lib.fmi2DoStep
            for f in (get, put, step):
                if f is not None:
                    f.argtypes, f.restype = None, ctypes.c_int
            self._get, self._set, self._step = get, put, step
            # the 4th name: the FMU asked to stop (fmi2Terminated after a Discard)
            self.function_names = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep", "fmi2DoStep (fmi2Terminated)")
        else:
            get3, set3 = lib.fmi3GetFloat64, lib.fmi3SetFloat64
            step3 = None if self.interface == "me" else lib.fmi3DoStep
            for f in (get3, set3, step3):
                if f is not None:
                    f.argtypes, f.restype = None, ctypes.c_int
            size = ctypes.c_size_t
            self._get = lambda c, vr, n, val: get3(c, vr, size(n), val, size(n))
            self._set = lambda c, vr, n, val: set3(c, vr, size(n), val, size(n))
            flags = (ctypes.c_bool * 3)()
            last = ctypes.c_double()
            refs = [ctypes.byref(flags, i * ctypes.sizeof(ctypes.c_bool)) for i in range(3)]
            last_ref = ctypes.byref(last)
            self._fmi3_flags = (flags, last)   # keep alive
            self._step = lambda c, t, h, no_set: step3(c, t, h, ctypes.c_bool(no_set), *refs, last_ref)
            # the 4th name: fmi3DoStep returned OK but asked the master to stop
            self.function_names = ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep",
                                   "fmi3DoStep (terminateSimulation)")
            self._fmi3_terminate = lambda: bool(flags[1])
        if self.interface == "me":
            name = "fmi2" if self.fmi_version == 2 else "fmi3"
            self.function_names = (*self.function_names[:2], f"{name} Model Exchange integration",
                                   f"{name} Model Exchange (terminateSimulation)")

    @property
    def stop_request_status(self) -> int:
        """The FMI status of the call that carries a stop request.

        FMI 2 Co-Simulation doStep returns Discard with it; FMI 3 doStep and
        Model Exchange's event updates return OK.
        """
        return 2 if (self.fmi_version == 2 and self.interface == "cs") else 0

    def stop_request(self, t_k: float) -> FmuCallError:
        """The stop request of the step from ``t_k``, as the masters record it.

        Parameters
        ----------
        t_k : float
            Start of the step [s].

        Returns
        -------
        FmuCallError
            Named ``function_names[3]``.
        """
        return FmuCallError(self.function_names[3], self.stop_request_status, t_k, self.log)

    def exchange_error(self, failed: int, status: int, t_k: float, t_next: float) -> FmuCallError:
        """What a compiled exchange that returned ``status > 1`` means.

        Parameters
        ----------
        failed : int
            The context's ``failed``: 0 get, 1 set, 2 step, 3 a stop request (FMI 3).
        status : int
            The status it returned.
        t_k, t_next : float
            Start and end of the step [s] (a failed get is of the row at ``t_next``).

        Returns
        -------
        FmuCallError
            A stop request (FMI 3 terminateSimulation, or FMI 2 Discard with
            fmi2Terminated) or the failed call.
        """
        if failed == 3 or (failed == 2 and self.terminate_requested(status)):
            return self.stop_request(t_k)
        return FmuCallError(self.function_names[failed], status, t_next if failed == 0 else t_k, self.log)

    def _me_step(self, component, t, h, no_set_prior=1) -> int:
        # the integration of the current initialisation (start() makes a new one)
        if self._stepper is None:
            self.log.append("[Error] Model Exchange plant stepped before start()")
            return 3
        return self._stepper.step(component, t, h, no_set_prior)

    def terminate_requested(self, status: int) -> bool:
        """Whether the FMU asked the master to stop in the step just made.

        FMI 2 Co-Simulation: the step returned Discard and
        ``fmi2GetBooleanStatus(fmi2Terminated)`` is true; FMI 3
        Co-Simulation: ``terminateSimulation`` of ``fmi3DoStep``; Model
        Exchange: ``terminateSimulation`` from the event update or
        ``completedIntegratorStep``.

        Parameters
        ----------
        status : int
            The FMI status the step returned.

        Returns
        -------
        bool
        """
        if self.interface == "me":
            return self._stepper is not None and self._stepper.terminated
        if self.fmi_version == 3:              # the flags are defined only when doStep succeeded
            return status <= 1 and self._fmi3_terminate()
        if status != 2:
            return False
        try:
            from fmpy.fmi2 import fmi2Terminated
            return self._fmu.getBooleanStatus(fmi2Terminated)
        except Exception:                # an FMU that cannot say: an ordinary Discard
            return False

    def start(self, t0: float, start_values: Mapping[str, float], t_end: float | None = None, *,
              user_values: Mapping[str, float] | None = None, initial_input: float | None = None) -> list[str]:
        """(Re)initialise the FMU at ``t0`` with parameter and start values.

        Parameters
        ----------
        t0 : float
            Start time [s].
        start_values : mapping
            Our name -> value, the scenario's. A name the FMU does not have is
            skipped and returned; one it has but that may not be set before
            initialisation (an output, a calculated parameter, a constant:
            :func:`settable_before_init`) is skipped with a
            :class:`~fmu_switch.errors.FmuSwitchWarning` naming our name,
            the FMU's and its causality.
        t_end : float, optional
            Stop time passed to the FMU.
        user_values : mapping, optional
            The user's own start values (FMU or mapped names), set after the
            scenario's; each must exist and be settable before initialisation.
        initial_input : float, optional
            F_c during initialisation (set in initialisation mode, as fmpy
            and fmusim set an input's first value); default the FMU's start.

        Returns
        -------
        list of str
            The names in ``start_values`` that the FMU does not have.

        Raises
        ------
        ParameterError
            A user value that the FMU lacks or that may not be set.
        FmuCallError
            When the FMU refuses a value or its initialisation.
        """
        import warnings

        from .params import check_number
        values, skipped = {}, []
        for name, value in start_values.items():
            var = self._vars.get(self._fmu_name(name))
            if var is None or var.type not in _TYPE_NAMES:
                skipped.append(name)
            elif not self.has(name):
                warnings.warn(f"{self.path.name}: our `{name}` is the FMU's `{var.name}`, an array "
                              f"{var.shape}: the scenario's scalar value {value!r} is not applied",
                              FmuSwitchWarning, stacklevel=3)
            elif not settable_before_init(var):
                warnings.warn(f"{self.path.name}: our `{name}` is the FMU's `{var.name}` with causality "
                              f"{var.causality} (variability {var.variability}, initial {var.initial}), "
                              "which may not be set before initialisation: the scenario's value "
                              f"{value!r} is not applied", FmuSwitchWarning, stacklevel=3)
            else:
                values[var.valueReference] = float(value)
        for name, value in (user_values or {}).items():
            var = self._vars.get(self._fmu_name(name))
            if var is None or not self.has(name):
                raise ParameterError(f"start_values[{name!r}]", value,
                                     f"a scalar Real/Float64 variable of {self.path.name}")
            if not settable_before_init(var):
                raise ParameterError(f"start_values[{name!r}]", value,
                                     f"a variable settable before initialisation; `{var.name}` has causality "
                                     f"{var.causality}, variability {var.variability}, initial {var.initial}")
            values[var.valueReference] = check_number(f"start_values[{name!r}]", value)
        fmu = self._fmu
        me = self.interface == "me"
        set_real = fmu.setReal if self.fmi_version == 2 else fmu.setFloat64
        if self.fmi_version == 2:
            claim_fmi2_logging()
        try:
            if self._initialized:          # any earlier start(), finished or failed half-way
                fmu.reset()
            self._initialized = True
            self._stepper = None
            self.log.clear()
            if self.fmi_version == 2:
                fmu.setupExperiment(startTime=t0, stopTime=t_end)
            for vr, value in values.items():
                set_real([vr], [value])
            if self.fmi_version == 2:
                fmu.enterInitializationMode()
            else:
                fmu.enterInitializationMode(startTime=t0, stopTime=t_end)
            if initial_input is not None:
                set_real([self.input.vr], [float(initial_input)])
            fmu.exitInitializationMode()
            if me:
                from .model_exchange import ModelExchangeStepper
                md = self.model_description
                self._stepper = ModelExchangeStepper(fmu, self.fmi_version, md.numberOfContinuousStates,
                                                     md.numberOfEventIndicators, t0, self.rtol, self.log,
                                                     self.atol)
        except Exception as exc:
            function = getattr(exc, "function", "initialisation")
            status = getattr(exc, "status", 3)
            raise FmuCallError(function, status, t0, self.log) from None
        return skipped

    @property
    def step_functions(self) -> "StepFunctions":
        """The bound C calls and buffers of the stepping loop, as a :class:`StepFunctions`."""
        step = self._me_step if self.interface == "me" else self._step
        return StepFunctions(get=self._get, set=self._set, step=step,
                             component=ctypes.c_void_p(self._fmu.component), vr_out=self._vr_out,
                             vr_in=self._vr_in, out=self._out, inp=self._in,
                             addresses=self._addresses)

    def close(self) -> None:
        """Terminate and free the instance, and remove the extracted files."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            try:
                if self._initialized:
                    fmu.terminate()
            except Exception:
                pass
            try:
                fmu.freeInstance()
            except Exception:
                pass
            try:
                fmu.dll and getattr(fmu, "freeLibrary", lambda: None)()
            except Exception:
                pass
        if self._dir is not None:
            remove = True
            if self._shared:                   # the last instance of a shared extraction removes it
                with _SHARED_LOCK:
                    left = _SHARED_COUNT.get(self._dir, 1) - 1
                    if left > 0:
                        _SHARED_COUNT[self._dir] = left
                        remove = False
                    else:
                        _SHARED_COUNT.pop(self._dir, None)
            if remove:
                shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None

    @classmethod
    def instances(cls, path, n: int, mapping: Mapping[str, str] | None = None, **kwargs) -> list["PlantFMU"]:
        """``n`` instances of one FMU, extracted once and sharing its loaded library.

        For batches (:mod:`fmu_switch.lockstep`): one copy of the FMU's code
        serves every instance (n extractions would load n copies of the same
        library and spread its code over the caches). The folder is removed
        when the last of them is closed, in any order.

        Parameters
        ----------
        path : str or Path
            The ``.fmu`` file.
        n : int
            Number of instances.
        mapping : mapping, optional
            As for :class:`PlantFMU`.
        **kwargs
            ``interface``, ``rtol``, ``atol``, as for :class:`PlantFMU`.

        Returns
        -------
        list of PlantFMU
        """
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ParameterError("n", n, "an integer >= 1 (instances to open)")
        if not Path(path).is_file():
            raise FmuError(f"FMU file {path} does not exist")
        folder = Path(tempfile.mkdtemp(prefix="fmu_switch_"))
        try:
            _safe_extract(Path(path), folder)
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise
        plants = []
        try:
            for _ in range(n):
                plants.append(cls(path, mapping, _shared_dir=folder, _like=plants[0] if plants else None,
                                  **kwargs))
        except BaseException:
            for p in plants:
                p.close()
            if not plants:
                shutil.rmtree(folder, ignore_errors=True)
            raise
        return plants

    @classmethod
    @contextlib.contextmanager
    def borrowed(cls, path, mapping: Mapping[str, str] | None = None, **kwargs):
        """An open plant of ``path`` from the process's pool, handed back after the block.

        Extracting an FMU, reading its description and loading its library
        cost more than a short run (12 of 16 ms of a 500-sample
        ``simulate`` here); calls that follow one another reuse the plant.
        Safe: a plant serves one block at a time (a second thread opens its
        own); a file changed on disk (its size, mtime or inode) is opened
        anew and its old plants closed; a plant closed in the block (after
        an FMU error) is not handed back; at most ``POOL_SIZE`` idle
        plants are kept, the least recently used closed first; a forked
        child does not touch its parent's.

        Parameters
        ----------
        path : str or Path
            The ``.fmu`` file.
        mapping : mapping, optional
            As for :class:`PlantFMU`.
        **kwargs
            ``interface``, ``rtol``, ``atol``, as for :class:`PlantFMU`.

        Yields
        ------
        PlantFMU
            To be (re)started by the run (:meth:`start`).
        """
        path = Path(path)
        try:
            st = path.stat()
            version = (st.st_size, st.st_mtime_ns, st.st_ino)
        except OSError:
            version = None                          # PlantFMU names the missing file
        key = (str(path.resolve()), version, tuple(sorted(parse_mapping(mapping).items())),
               tuple(sorted(kwargs.items())))
        plant = pool_take(key)
        if plant is None:
            plant = cls(path, mapping, **kwargs)
        try:
            yield plant
        except BaseException:
            plant.close()
            raise
        if plant._fmu is None or version is None:
            return
        pool_give(key, plant)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):  # pragma: no cover - safety net
        try:
            self.close()
        except Exception:
            pass
