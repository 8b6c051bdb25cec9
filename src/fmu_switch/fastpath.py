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
import math
import os
import subprocess
import sys
import sysconfig
import tempfile
import textwrap
from importlib import resources
from pathlib import Path

from .resources import cache_dir
from .toolchain import c_compiler

__all__ = ["load_advance", "load_advance_many", "load_run_law", "load_user_law", "load_native", "load_log_proxy", "AdvanceContext",
           "fallback_reason", "make_context", "address", "c_expression", "law_c_source", "user_law_c"]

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
                ("failed", ctypes.c_int), ("row_stride", ctypes.c_size_t), ("fc_stride", ctypes.c_size_t),
                ("n_in", ctypes.c_size_t), ("k0", ctypes.c_int64)]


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


def load_log_proxy():
    """The FMI 2 logger of ``advance.c`` (``fmu_switch_log_proxy``) and its target's setter, or None.

    Returns
    -------
    (int, ctypes function) or None
        The proxy's address, to put in an ``fmi2CallbackFunctions.logger``,
        and ``fmu_switch_set_logger(callback)``; None when nothing compiles or
        ``FMU_SWITCH_PURE_PYTHON`` is set.
    """
    lib = _library()
    if lib is None:
        return None
    setter = lib.fmu_switch_set_logger
    setter.argtypes, setter.restype = [ctypes.c_void_p], None
    return ctypes.cast(lib.fmu_switch_log_proxy, ctypes.c_void_p).value, setter


def load_native(prefix: str | None, tail: str):
    """``advance.c`` compiled after ``prefix`` and before ``_native/<tail>``, loaded; or None.

    For an arm's law and loop in C (``planar_arm.c``, ``panda_law.c``): they
    build on the exchange (``fmu_switch_ctx``, ``fmu_switch_advance``) and on
    the paper's law as generated from Python (``prefix``, default
    :func:`law_c_source`). Compiled once per source into the user's cache.

    Parameters
    ----------
    prefix : str or None
        C placed before ``advance.c`` (an arm's model constants, the law); None: the paper's law.
    tail : str
        A file of the package's ``_native`` folder.

    Returns
    -------
    ctypes.CDLL or None
        None when nothing compiles or ``FMU_SWITCH_PURE_PYTHON`` is set.
    """
    return _library(prefix, tail)


@functools.lru_cache(maxsize=None)
def _library(law: str | None = None, tail: str | None = None):
    """advance.c compiled with the paper's law, or with the C of a user's law (:func:`user_law_c`),
    and ``tail`` (a file of ``_native/`` compiled after it: an arm's law and loop).

    Only the paper's library, whose exchange every run uses, sets :data:`fallback_reason`.
    """
    global fallback_reason
    dll, reason = _compiled(law, tail)
    if law is None and tail is None:
        fallback_reason = reason
    return dll


class PlanarLawParameters(ctypes.Structure):
    """Mirror of ``fmu_switch_planar_law`` in ``_native/planar_arm.c``."""

    _fields_ = [(name, ctypes.c_double) for name in
                ("m1", "m2", "l1", "l2", "lc1", "lc2", "I1", "I2", "g", "nx", "ny", "tx", "ty",
                 "k_p", "k_d", "k_f", "b_f", "k_p_t", "k_d_t", "x_tan0", "v_tan_d", "t0", "h")] + \
               [("compensate", ctypes.c_int), ("decouple", ctypes.c_int)]


def load_planar_arm():
    """The compiled ``fmu_switch_planar_run_many`` (the planar arm's law and exchange, N runs sample after sample), or ``None``.

    Returns
    -------
    ctypes function or None
        See ``_native/planar_arm.c``; ``None`` when nothing compiles or
        ``FMU_SWITCH_PURE_PYTHON`` is set (the arm loop then runs in Python,
        with the same numbers).
    """
    lib = load_native(None, "planar_arm.c")
    return getattr(lib, "fmu_switch_planar_run_many", None) if lib is not None else None


def load_format_rows():
    """The compiled ``fmu_switch_format_rows`` (``_native/format_rows.c``), or ``None``.

    Returns
    -------
    ctypes function or None
        Called as ``format_rows(values, rows, cols, buffer, capacity) -> bytes written``
        (0: the buffer is too small); see :func:`fmu_switch.results.write_rows`.
    """
    lib = _library(None, "format_rows.c")
    fn = getattr(lib, "fmu_switch_format_rows", None) if lib is not None else None
    if fn is not None:
        fn.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
        fn.restype = ctypes.c_size_t
    return fn


def _compiled(law: str | None, tail: str | None = None):
    if os.environ.get("FMU_SWITCH_PURE_PYTHON"):
        return None, "FMU_SWITCH_PURE_PYTHON is set"
    if law is None:
        try:
            law = law_c_source()
        except (ValueError, OSError, TypeError):     # a law without a C translation: the exchange alone
            law = "#define FMU_SWITCH_NO_LAW 1\n"
    native = resources.files("fmu_switch") / "_native"
    source = law.encode() + (native / "advance.c").read_bytes() + (b"" if tail is None else (native / tail).read_bytes())
    key = hashlib.sha256(source + " ".join(_CFLAGS).encode() + sysconfig.get_platform().encode()
                         + sys.version.encode()).hexdigest()[:16]
    suffix = ".dll" if sys.platform == "win32" else ".so"
    for folder in (cache_dir(), Path(tempfile.gettempdir()) / f"fmu_switch-{os.getuid() if hasattr(os, 'getuid') else 'u'}"):
        lib = folder / f"advance-{key}{suffix}"
        if not lib.exists():
            try:
                _compile(source, lib)
            except OSError:
                continue            # folder not writable: try the next
            except RuntimeError as exc:
                return None, str(exc)
        try:
            dll = ctypes.CDLL(str(lib))
        except OSError as exc:
            return None, f"cannot load {lib}: {exc}"
        for fn in (dll.fmu_switch_advance, dll.fmu_switch_advance_many,
                   *(getattr(dll, name) for name in ("fmu_switch_run_law", "fmu_switch_planar_run_many")
                     if hasattr(dll, name))):
            fn.argtypes, fn.restype = None, ctypes.c_int
        return dll, ""
    return None, "no writable cache folder for the compiled exchange"


_C_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
#: the arguments of a law, in the order ``fmu_switch_user`` receives them
LAW_ARGUMENTS = ("x", "v", "F_e", "x_d", "dx_d", "ddx_d", "F_d")
#: integers up to this magnitude convert to double exactly, in Python and in C
_EXACT_INT = 2 ** 53


def _function_node(fn) -> tuple[ast.FunctionDef, bool]:
    """The def statement of ``fn``, and whether that source compiles to ``fn``'s own bytecode."""
    code = getattr(fn, "__code__", None)
    # code objects of two files compare equal when their bytecode does: the file is part of the key
    found = _parsed(code, code.co_filename) if code is not None else f"{fn!r}: not a Python function"
    if isinstance(found, str):
        raise ValueError(found)
    return found


@functools.lru_cache(maxsize=256)
def _parsed(code, filename: str) -> "tuple[ast.FunctionDef, bool] | str":
    """The def statement of a code object and whether it compiles to it, or why there is none.

    Cached: reading, parsing and recompiling cost 0.3 ms. The source is what
    the file holds now: :func:`c_expression` uses it only if it compiles to the
    function's own bytecode (a file edited since the import, or code made by
    exec under another file's name, is not translated).
    """
    if code.co_name == "<lambda>":
        return "a lambda: not a plain def statement"
    try:
        text = textwrap.dedent(inspect.getsource(code))
        tree = ast.parse(text)
    except (OSError, TypeError, SyntaxError) as exc:
        return f"{code.co_name}: no source to translate ({exc})"
    func = tree.body[0] if tree.body else None
    if not isinstance(func, ast.FunctionDef) or func.decorator_list or func.name != code.co_name:
        return f"{code.co_name}: not a plain def statement"
    return func, _compiles_to(text, code)


def _compiles_to(text: str, code) -> bool:
    """Whether the def in ``text`` compiles to ``code`` (its closure's names declared around it)."""
    free = code.co_freevars
    if free:            # a closure: compile it inside a function that has its free variables
        text = "def _outer():\n" + "".join(f"    {v} = None\n" for v in free) + textwrap.indent(text, "    ")
    try:
        module = compile(text, code.co_filename, "exec", dont_inherit=True)
    except (SyntaxError, ValueError):
        return False
    consts = [c for c in module.co_consts if inspect.iscode(c)]
    if free:
        consts = [c for c in consts[0].co_consts if inspect.iscode(c)] if consts else []
    mine = next((c for c in consts if c.co_name == code.co_name), None)
    return mine is not None and all(
        repr(getattr(mine, a)) == repr(getattr(code, a))
        for a in ("co_code", "co_consts", "co_names", "co_varnames", "co_freevars"))


def c_expression(fn, constants=None) -> tuple[list[str], str]:
    """The parameters and the returned expression of a Python function, as C.

    For a law whose body is one ``return`` of sums, differences, products and
    quotients of its arguments and constants: each operation becomes one
    parenthesised C operation in the same tree, so that C (without fused
    multiply-adds) rounds as Python floats and numpy do, element for element.
    Written by hand: no library translates a Python expression to C
    operation for operation.

    Parameters
    ----------
    fn : callable
        The function.
    constants : mapping of str to float, optional
        For a user's law (:func:`user_law_c`): the other names it reads, whose
        values ``p[j]`` (j in the mapping's order) holds; its arguments become
        ``a0``, ``a1``, ...; and, as Python would raise where C gives inf or
        nan, a quotient's divisor must be a non-zero literal or constant and
        an operation on two integers (exact in Python) is refused.

    Returns
    -------
    (list of str, str)
        Its parameter names and the C expression.

    Raises
    ------
    ValueError
        For anything else in the body.
    """
    func, same_code = _function_node(fn)
    body = [node for node in func.body if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant))]
    if len(body) != 1 or not isinstance(body[0], ast.Return) or body[0].value is None:
        raise ValueError(f"{fn.__name__}: the body is not one return statement")
    names = [a.arg for a in func.args.args]
    user = constants is not None
    slot = {name: j for j, name in enumerate(constants or {})}

    def number(node):
        """The value of a literal or constant operand, or None for an expression."""
        if isinstance(node, ast.Constant):
            return node.value
        if user and isinstance(node, ast.Name) and node.id not in names and node.id in slot:
            return constants[node.id]
        return None

    def is_int(node) -> bool:
        """An integer operand: Python computes with it exactly (-0 is 0, not -0.0)."""
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return is_int(node.operand)
        return type(number(node)) is int

    def emit(node) -> str:
        if isinstance(node, ast.BinOp) and type(node.op) in _C_OPERATORS:
            if user and isinstance(node.op, ast.Div) and not number(node.right):
                raise ValueError(f"{fn.__name__}: a quotient by {ast.unparse(node.right)!r}, not by a non-zero "
                                 "constant (Python raises on a division by zero, C does not)")
            if user and is_int(node.left) and is_int(node.right):
                raise ValueError(f"{fn.__name__}: {ast.unparse(node)!r} is integer arithmetic")
            return f"({emit(node.left)} {_C_OPERATORS[type(node.op)]} {emit(node.right)})"
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            # the negative of an integer (exact below 2**53) has no sign of zero: 0.0 - K
            return f"(0.0 - {emit(node.operand)})" if user and is_int(node.operand) else f"(-{emit(node.operand)})"
        if isinstance(node, ast.Name) and node.id in names:
            return f"a{names.index(node.id)}" if user else node.id
        if isinstance(node, ast.Name) and node.id in slot:
            return f"p[{slot[node.id]}]"
        if (isinstance(node, ast.Constant) and type(node.value) in (int, float) and math.isfinite(node.value)
                and not (type(node.value) is int and abs(node.value) > _EXACT_INT)):
            return repr(float(node.value))
        raise ValueError(f"{fn.__name__}: {ast.unparse(node)[:80]!r} has no C translation here")
    try:
        expr = emit(body[0].value)
    except RecursionError:
        raise ValueError(f"{fn.__name__}: an expression too deep to translate") from None
    if not same_code:
        raise ValueError(f"{fn.__name__}: its source in {fn.__code__.co_filename} is not the code that runs "
                         "(edited since the import?)")
    return names, expr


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


def user_law_c(law) -> tuple[str, tuple[float, ...]]:
    """A user's law ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c`` in C, when it has a translation.

    A plain ``def`` of seven positional arguments whose body is one
    ``return`` of ``+ - * /`` of its arguments, number literals and the
    float (or integer) constants it reads from its closure or module: an
    impedance law written as a factory's inner function, say. Its C,
    ``fmu_switch_user(p, a0, ..., a6)``, reads those constants from ``p``
    (their values when the batch starts), so one compiled library serves a
    factory's laws of any gains. Such a law cannot raise in Python, so its
    C gives the Python law's values bit for bit, nan and inf included.

    Parameters
    ----------
    law : callable
        The law.

    Returns
    -------
    (str, tuple of float)
        The C source (defining ``FMU_SWITCH_USER_LAW`` and ``fmu_switch_user``)
        and the constants' values, in the order of ``p``.

    Raises
    ------
    ValueError
        Naming what has no translation (the law then runs in numpy).
    """
    if not inspect.isfunction(law) or hasattr(law, "__wrapped__"):
        raise ValueError(f"{law!r}: not a plain function")
    code = law.__code__
    if (code.co_argcount != len(LAW_ARGUMENTS) or code.co_kwonlyargcount or code.co_posonlyargcount
            or code.co_flags & (inspect.CO_VARARGS | inspect.CO_VARKEYWORDS) or law.__defaults__):
        raise ValueError(f"{law.__name__}: not seven positional arguments without defaults")
    import numpy as np
    found = inspect.getclosurevars(law)
    # exactly these types: a subclass of float may overload its operators; a numpy float32 rounds otherwise
    constants = {name: value for name, value in sorted({**found.globals, **found.nonlocals}.items())
                 if type(value) is int and abs(value) <= _EXACT_INT or type(value) in (float, np.float64)}
    _, expr = c_expression(law, constants)
    args = ", ".join(f"double a{j}" for j in range(len(LAW_ARGUMENTS)))
    # no name in the source: one library for every law of the same expression
    source = ("/* generated by fmu_switch.fastpath.user_law_c from a user's law */\n"
              "#define FMU_SWITCH_USER_LAW 1\n"
              f"static double fmu_switch_user(const double *p, {args})\n{{\n    (void)p;\n    return {expr};\n}}\n")
    return source, tuple(float(value) for value in constants.values())


def load_run_law():
    """The compiled ``fmu_switch_run_law`` (the paper's law and the exchange, sample after sample), or ``None``.

    Returns
    -------
    ctypes function or None
        See ``fmu_switch_run_law`` in ``_native/advance.c``.
    """
    lib = _library()
    return getattr(lib, "fmu_switch_run_law", None) if lib is not None else None


def load_user_law(law):
    """``fmu_switch_run_law`` compiled with a user's law, and its constants; or ``None``.

    Parameters
    ----------
    law : callable
        ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c``.

    Returns
    -------
    (ctypes function, numpy.ndarray) or None
        ``None`` when the law has no C translation (:func:`user_law_c`),
        ``FMU_SWITCH_PURE_PYTHON`` is set or nothing compiles; the array is
        the ``gains`` argument of the call.
    """
    import numpy as np
    try:
        source, values = user_law_c(law)
    except ValueError:
        return None
    lib = _library(source)
    if lib is None or not hasattr(lib, "fmu_switch_run_law"):
        return None
    return lib.fmu_switch_run_law, np.array(values, dtype=float)


def _compile(source: bytes, lib: Path) -> None:
    cc = c_compiler()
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
                 fc_stride: int = 1, k0: int = 0) -> AdvanceContext:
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
    k0 : int
        The run's sample at row 0 of ``Y`` and ``F_c`` (a window of a long
        run): row k is stepped from ``t0 + (k0 + k) h``.

    Returns
    -------
    AdvanceContext
    """
    fns = plant.step_functions
    n_out = len(plant.output_names)
    set_fn, step_fn, get_fn = fns.addresses
    return AdvanceContext(fns.component.value, set_fn, step_fn, get_fn, ctypes.addressof(fns.vr_in),
                          ctypes.addressof(fns.vr_out), n_out, address(F_c), address(Y), t0, h,
                          plant.fmi_version, -1, n_out if row_stride is None else row_stride, fc_stride, 1,
                          k0)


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
