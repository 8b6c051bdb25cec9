"""The compiled exchange of the stepping loop, with its pure-Python fallback.

From Python every ctypes call costs about 0.25 µs, several times the
reference FMU's own step. :func:`load_advance` compiles ``_native/advance.c``
once (with the system's C compiler, into a per-user cache) and returns its
``fmu_switch_advance``: set F_c of sample k, step, and get the outputs of
sample k + 1 in one call. The law stays Python here; where no compiler is
found, or ``FMU_SWITCH_PURE_PYTHON=1`` is set, :func:`load_advance` returns
``None`` and the master makes the three FMI calls itself (same results, bit
for bit; :data:`fallback_reason` says why).

For a lockstep batch on the paper's law with ideal measurements,
:func:`load_run_law` also gives the law and the exchange sample after
sample in C; the law's C is generated from the Python of
:func:`fmu_switch.controller.motion_control` and
:func:`~fmu_switch.controller.force_control` (:func:`law_c_source`), so
(3a)/(3b) are written once.
"""

from __future__ import annotations

import ast
import ctypes
import functools
import hashlib
import inspect
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import textwrap
from importlib import resources
from pathlib import Path

__all__ = ["load_advance", "load_advance_many", "load_run_law", "AdvanceContext", "fallback_reason",
           "make_context", "address", "c_expression", "law_c_source"]

#: why the pure-Python exchange is used ("" while the compiled one is)
fallback_reason = ""
#: no fused multiply-add: t0 + k h must round as the Python master's time column does
_CFLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")


class AdvanceContext(ctypes.Structure):
    """Mirror of ``fmu_switch_ctx`` in ``_native/advance.c``."""

    _fields_ = [("component", ctypes.c_void_p), ("set", ctypes.c_void_p), ("step", ctypes.c_void_p),
                ("get", ctypes.c_void_p), ("vr_in", ctypes.c_void_p), ("vr_out", ctypes.c_void_p),
                ("n_out", ctypes.c_size_t), ("F_c", ctypes.c_void_p), ("Y", ctypes.c_void_p),
                ("t0", ctypes.c_double), ("h", ctypes.c_double), ("fmi_version", ctypes.c_int),
                ("failed", ctypes.c_int), ("row_stride", ctypes.c_size_t), ("fc_stride", ctypes.c_size_t)]


def _cache_dir() -> Path:
    base = os.environ.get("FMU_SWITCH_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "fmu_switch")
    return Path(base)


def load_advance():
    """The compiled ``fmu_switch_advance``, or ``None`` for the Python fallback.

    Returns
    -------
    ctypes function or None
        Called as ``advance(byref(context), k)``; returns the FMI status of
        the first call that failed (``context.failed``: 0 get, 1 set, 2 step)
        or of the last one.
    """
    lib = _library()
    return None if lib is None else lib.fmu_switch_advance


def load_advance_many():
    """The compiled ``fmu_switch_advance_many`` (sample k of n runs), or ``None``.

    Returns
    -------
    ctypes function or None
        Called as ``advance_many(contexts, n, k, active, status, flag, bound,
        flagged)`` with an array of :class:`AdvanceContext`, a ``uint8`` mask
        of the runs still going, an ``int32`` array that receives each run's
        FMI status, a ``uint8`` array of screening flags (2: F_c[k] not
        finite, not stepped; 1: the new row has ``|x| >= bound`` or a
        non-finite ``v``/``F_e``), ``bound`` as a ``c_double`` and an
        ``int32`` counter of the flags set.
    """
    lib = _library()
    return None if lib is None else lib.fmu_switch_advance_many


@functools.lru_cache(maxsize=None)
def _library():
    global fallback_reason
    if os.environ.get("FMU_SWITCH_PURE_PYTHON"):
        fallback_reason = "FMU_SWITCH_PURE_PYTHON is set"
        return None
    try:
        law = law_c_source()
    except (ValueError, OSError, TypeError):     # a law without a C translation: the exchange alone
        law = "#define FMU_SWITCH_NO_LAW 1\n"
    source = law.encode() + (resources.files("fmu_switch") / "_native" / "advance.c").read_bytes()
    key = hashlib.sha256(source + " ".join(_CFLAGS).encode() + sysconfig.get_platform().encode()
                         + sys.version.encode()).hexdigest()[:16]
    suffix = ".dll" if sys.platform == "win32" else ".so"
    for folder in (_cache_dir(), Path(tempfile.gettempdir()) / f"fmu_switch-{os.getuid() if hasattr(os, 'getuid') else 'u'}"):
        lib = folder / f"advance-{key}{suffix}"
        if not lib.exists():
            try:
                _compile(source, lib)
            except OSError:
                continue            # folder not writable: try the next
            except RuntimeError as exc:
                fallback_reason = str(exc)
                return None
        try:
            dll = ctypes.CDLL(str(lib))
        except OSError as exc:
            fallback_reason = f"cannot load {lib}: {exc}"
            return None
        for fn in (dll.fmu_switch_advance, dll.fmu_switch_advance_many,
                   *([dll.fmu_switch_run_law] if hasattr(dll, "fmu_switch_run_law") else [])):
            fn.argtypes, fn.restype = None, ctypes.c_int
        fallback_reason = ""
        return dll
    fallback_reason = "no writable cache folder for the compiled exchange"
    return None


_C_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}


def c_expression(fn) -> tuple[list[str], str]:
    """The parameters and the returned expression of a Python function, as C.

    For the laws of :mod:`fmu_switch.controller`, whose body is one
    ``return`` of sums, differences, products and quotients of their
    arguments and constants: each operation becomes one parenthesised C
    operation in the same tree, so that C (without fused multiply-adds)
    rounds as numpy does, element for element. Written by hand: no library
    translates a Python expression to C operation for operation.

    Parameters
    ----------
    fn : callable
        The function.

    Returns
    -------
    (list of str, str)
        Its parameter names and the C expression.

    Raises
    ------
    ValueError
        For anything else in the body.
    """
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    func = tree.body[0]
    body = [node for node in func.body if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant))]
    if len(body) != 1 or not isinstance(body[0], ast.Return):
        raise ValueError(f"{fn.__name__}: the body is not one return statement")
    names = [a.arg for a in func.args.args]

    def emit(node) -> str:
        if isinstance(node, ast.BinOp) and type(node.op) in _C_OPERATORS:
            return f"({emit(node.left)} {_C_OPERATORS[type(node.op)]} {emit(node.right)})"
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return f"(-{emit(node.operand)})"
        if isinstance(node, ast.Name) and node.id in names:
            return node.id
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            return repr(float(node.value))
        raise ValueError(f"{fn.__name__}: {ast.dump(node)[:80]} has no C translation here")
    return names, emit(body[0].value)


def law_c_source() -> str:
    """``fmu_switch_motion`` and ``fmu_switch_force`` in C, from :func:`~fmu_switch.controller.motion_control`
    and :func:`~fmu_switch.controller.force_control` (3a)/(3b) (see ``fmu_switch_run_law`` in ``advance.c``)."""
    from .controller import force_control, motion_control
    out = []
    for c_name, fn, expected in (("fmu_switch_motion", motion_control,
                                  ["x", "v", "x_d", "dx_d", "ddx_d", "M_a", "k_p", "k_d"]),
                                 ("fmu_switch_force", force_control, ["v", "F_e", "F_d", "k_f", "b_f"])):
        names, expr = c_expression(fn)
        if names != expected:       # the call in advance.c passes them in this order
            raise ValueError(f"{fn.__name__}{tuple(names)}: expected the arguments {tuple(expected)}")
        args = ", ".join(f"double {a}" for a in names)
        out.append(f"static double {c_name}({args})\n{{\n    return {expr};\n}}\n")
    return "/* generated by fmu_switch.fastpath.law_c_source from fmu_switch/controller.py */\n" + "\n".join(out)


def load_run_law():
    """The compiled ``fmu_switch_run_law`` (the paper's law and the exchange, sample after sample), or ``None``.

    Returns
    -------
    ctypes function or None
        See ``fmu_switch_run_law`` in ``_native/advance.c``.
    """
    lib = _library()
    return getattr(lib, "fmu_switch_run_law", None) if lib is not None else None


def _compile(source: bytes, lib: Path) -> None:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        raise RuntimeError("no C compiler found (cc, gcc, clang)")
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        src = Path(tmp) / "advance.c"
        src.write_bytes(source)
        out = Path(tmp) / lib.name
        proc = subprocess.run([cc, *_CFLAGS, "-o", str(out), str(src)],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the exchange failed: {proc.stderr.strip()[:500]}")
        os.replace(out, lib)        # atomic: concurrent workers see a whole library or none


def make_context(plant, F_c, Y, t0: float, h: float, row_stride: int | None = None,
                 fc_stride: int = 1) -> AdvanceContext:
    """The context of one run: the plant's C functions, its value references, the result arrays.

    Parameters
    ----------
    plant : fmu_switch.plant.PlantFMU
        An initialised plant.
    F_c : numpy.ndarray
        The control forces, one per sample (read by the exchange).
    Y : numpy.ndarray
        The plant outputs, ``(n + 1, n_out)`` C-contiguous (written by the exchange).
    t0, h : float
        Start time and sample period [s]: the exchange steps from ``t0 + k h``.
    row_stride : int, optional
        Doubles from one row of ``Y`` to the next; default ``n_out`` (a run's
        own array). A lockstep batch keeps the rows of all runs time-major.
    fc_stride : int
        Doubles from one sample's F_c to the next.

    Returns
    -------
    AdvanceContext
    """
    fns = plant.step_functions
    n_out = len(plant.output_names)
    set_fn, step_fn, get_fn = fns.addresses
    return AdvanceContext(fns.component.value, set_fn, step_fn, get_fn, ctypes.addressof(fns.vr_in),
                          ctypes.addressof(fns.vr_out), n_out, address(F_c), address(Y), t0, h,
                          plant.fmi_version, -1, n_out if row_stride is None else row_stride, fc_stride)


def address(a) -> int:
    """Address of the first element of a numpy array or view.

    Parameters
    ----------
    a : numpy.ndarray

    Returns
    -------
    int
    """
    return a.__array_interface__["data"][0]
