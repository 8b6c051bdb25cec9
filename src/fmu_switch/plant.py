"""Plant FMUs: load, map variables, run in co-simulation. The only fmpy user.

:class:`PlantFMU` opens an FMI 2.0 or 3.0 Co-Simulation FMU, checks before
anything runs that it has the variables the controller needs (input ``F_c``,
outputs ``x``, ``v``, ``F_e``; ``x_t``, ``v_t``, ``F_t`` when present), maps
them to the FMU's own names when those differ (``mapping={"x": "body.s"}``),
and offers the calls the fixed-rate master needs, bound once to the FMU's
C functions so the stepping loop pays no per-call wrapping.

An FMU is native code and runs with the user's rights: open only FMUs you trust.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Mapping

from .errors import FMI_STATUS, FmuCallError, FmuError
from .interface import INPUT, REQUIRED_OUTPUTS, WRIST_OUTPUTS, parse_mapping, reference_fmu

__all__ = ["PlantFMU", "StepFunctions", "FmuCallError", "reference_fmu"]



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


class PlantFMU:
    """A plant FMU opened for fixed-rate co-simulation.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (FMI 2.0 or 3.0 with Co-Simulation).
    mapping : mapping, optional
        Our variable name -> the FMU's, for FMUs whose names differ:
        ``{"x": "body.s", "F_c": "force.f"}``. Parameters can be mapped too.

    Raises
    ------
    FmuError
        When the file is missing or not an FMU, has no Co-Simulation
        interface or no binary for this platform, or lacks a required
        variable (named) or has it with the wrong type or causality.

    Notes
    -----
    Use as a context manager, or call :meth:`close`: it frees the instance
    and removes the temporary folder the FMU was extracted into.
    """

    def __init__(self, path, mapping: Mapping[str, str] | None = None):
        import fmpy
        from fmpy.model_description import read_model_description

        self.path = Path(path)
        self.mapping = parse_mapping(mapping)
        self.log: list[str] = []
        self._fmu = None
        self._initialized = False
        self._dir: Path | None = None
        if not self.path.is_file():
            raise FmuError(f"FMU file {self.path} does not exist")
        try:
            md = read_model_description(str(self.path), validate=True)
        except Exception as exc:  # fmpy raises bare Exceptions with a message
            raise FmuError(f"{self.path}: cannot read modelDescription.xml: {exc}") from None
        self.model_description = md
        self.fmi_version = int(md.fmiVersion.split(".")[0])
        if md.coSimulation is None:
            raise FmuError(f"{self.path}: the FMU has no Co-Simulation interface "
                           "(Model Exchange only); a co-simulation needs one")
        self.model_name, self.guid = md.modelName, md.guid
        self._vars = {v.name: v for v in md.modelVariables}
        self.input = self._resolve(INPUT, causality=("input",))
        self.outputs = [self._resolve(n, causality=("output", "local")) for n in REQUIRED_OUTPUTS]
        self.wrist_outputs = [self._resolve(n, causality=("output", "local"))
                              for n in WRIST_OUTPUTS if self._fmu_name(n) in self._vars]
        self.output_names = [v.name for v in self.outputs + self.wrist_outputs]
        self._dir = Path(tempfile.mkdtemp(prefix="fmu_switch_"))
        try:
            _safe_extract(self.path, self._dir)
            self._check_binary(fmpy)
            self._instantiate(fmpy)
        except BaseException:
            self.close()
            raise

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
        if var.type not in ("Real", "Float64"):
            raise FmuError(f"{self.path}: variable `{fmu_name}`{mapped} has type {var.type}; "
                           "expected Real (FMI 2) or Float64 (FMI 3)")
        if var.causality not in causality:
            raise FmuError(f"{self.path}: variable `{fmu_name}`{mapped} has causality "
                           f"{var.causality}; expected {' or '.join(causality)}")
        return _Var(name, fmu_name, var.valueReference)

    def has(self, name: str) -> bool:
        """True when the FMU has a Real variable for our ``name`` (after mapping)."""
        var = self._vars.get(self._fmu_name(name))
        return var is not None and var.type in ("Real", "Float64")

    def parameter_names(self) -> list[str]:
        """Our names of the FMU's tunable parameters and start values it accepts."""
        inverse = {v: k for k, v in self.mapping.items()}
        return [inverse.get(v.name, v.name) for v in self._vars.values()
                if v.causality == "parameter" and v.type in ("Real", "Float64")]

    def _check_binary(self, fmpy) -> None:
        """The shared library for this platform must be in the FMU."""
        from fmpy import sharedLibraryExtension
        folder = fmpy.platform if self.fmi_version == 2 else fmpy.platform_tuple
        lib = self._dir / "binaries" / folder / (self.model_description.coSimulation.modelIdentifier
                                                  + sharedLibraryExtension)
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

    def _instantiate(self, fmpy) -> None:
        md = self.model_description
        kw = dict(guid=md.guid, modelIdentifier=md.coSimulation.modelIdentifier,
                  unzipDirectory=str(self._dir), instanceName="plant")
        try:
            if self.fmi_version == 2:
                from fmpy import fmi2
                self._fmu = fmi2.FMU2Slave(**kw)
                cb = fmi2.fmi2CallbackFunctions()
                cb.logger = fmi2.fmi2CallbackLoggerTYPE(self._logger)
                cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
                cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
                try:
                    from fmpy.logging import addLoggerProxy
                    addLoggerProxy(ctypes.byref(cb))  # formats the variadic message in C
                except Exception:  # pragma: no cover - proxy missing on exotic platforms
                    pass
                self._callbacks = cb
                self._fmu.instantiate(callbacks=cb, loggingOn=True)
            elif self.fmi_version == 3:
                from fmpy import fmi3
                self._fmu = fmi3.FMU3Slave(**kw)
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
        names = (("fmi2SetReal", "fmi2DoStep", "fmi2GetReal") if self.fmi_version == 2
                 else ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64"))
        # addresses of (set, step, get) for the compiled exchange (fastpath)
        self._addresses = tuple(ctypes.cast(getattr(lib, n), ctypes.c_void_p).value for n in names)
        if self.fmi_version == 2:
            get, put, step = lib.fmi2GetReal, lib.fmi2SetReal, lib.fmi2DoStep
            for f in (get, put, step):
                f.argtypes, f.restype = None, ctypes.c_int
            self._get, self._set, self._step = get, put, step
            # the 4th name is FMI 3's terminateSimulation request, which FMI 2 CS has not
            self.function_names = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep", "(terminateSimulation)")
            self.terminate_requested = lambda: False
        else:
            get3, set3, step3 = lib.fmi3GetFloat64, lib.fmi3SetFloat64, lib.fmi3DoStep
            for f in (get3, set3, step3):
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
            self.terminate_requested = lambda: bool(flags[1])

    def start(self, t0: float, start_values: Mapping[str, float], t_end: float | None = None) -> list[str]:
        """(Re)initialise the FMU at ``t0`` with parameter and start values.

        Parameters
        ----------
        t0 : float
            Start time [s].
        start_values : mapping
            Our name -> value; names the FMU does not have are skipped and returned.
        t_end : float, optional
            Stop time passed to the FMU.

        Returns
        -------
        list of str
            The names in ``start_values`` that the FMU does not have.

        Raises
        ------
        FmuCallError
            When the FMU refuses a value or its initialisation.
        """
        fmu = self._fmu
        skipped = []
        try:
            if self._initialized:
                fmu.reset()
            self.log.clear()
            if self.fmi_version == 2:
                fmu.setupExperiment(startTime=t0, stopTime=t_end)
            for name, value in start_values.items():
                if not self.has(name):
                    skipped.append(name)
                    continue
                vr = self._vars[self._fmu_name(name)].valueReference
                if self.fmi_version == 2:
                    fmu.setReal([vr], [float(value)])
                else:
                    fmu.setFloat64([vr], [float(value)])
            if self.fmi_version == 2:
                fmu.enterInitializationMode()
            else:
                fmu.enterInitializationMode(startTime=t0, stopTime=t_end)
            fmu.exitInitializationMode()
        except Exception as exc:
            function = getattr(exc, "function", "initialisation")
            status = getattr(exc, "status", 3)
            raise FmuCallError(function, status, t0, self.log) from None
        self._initialized = True
        return skipped

    @property
    def step_functions(self) -> "StepFunctions":
        """The bound C calls and buffers of the stepping loop, as a :class:`StepFunctions`."""
        return StepFunctions(get=self._get, set=self._set, step=self._step,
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
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):  # pragma: no cover - safety net
        try:
            self.close()
        except Exception:
            pass
