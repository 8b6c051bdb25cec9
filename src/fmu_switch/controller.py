"""The switched motion-force controller of the paper, eq. (3a)/(3b).

Pure functions of the measurements ``(x, v, F_e)``, the references
``(x_d, dx_d, ddx_d, F_d)`` and the gains: no state, no time. The master
(``cosim``) owns sampling, holding and recording.

.. math::

    F_c = \\begin{cases}
        M_a \\ddot x_d + k_d(\\dot x_d - \\dot x) + k_p(x_d - x), & x \\le 0 \\quad (3a)\\\\
        F_d + k_f (F_d - F_e) - b_f \\dot x, & x > 0 \\quad (3b)
    \\end{cases}

The paper switches on the measured position; ``switch_on="F_e"`` switches on
the measured force instead (contact when ``F_e > 0``), which the paper calls
similar for stiff walls.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .errors import ParameterError
from .params import Controller

__all__ = ["SwitchedController", "SWITCH_SIGNALS", "batch_law", "load_law", "motion_control",
           "force_control"]

#: the measured signal the controller switches on
SWITCH_SIGNALS = ("x", "F_e")


@dataclass(frozen=True, slots=True)
class SwitchedController:
    """Gains of (3a)/(3b) with the choice of switching signal.

    Parameters
    ----------
    M_a, k_p, k_d, k_f, b_f : float
        As in :class:`fmu_switch.params.Controller`.
    switch_on : {"x", "F_e"}
        Contact is ``x > 0`` (the paper) or ``F_e > 0``.

    Examples
    --------
    >>> c = SwitchedController(M_a=0.8, k_p=4000.0, k_d=80.0, k_f=1.0, b_f=5.0)
    >>> c.force(-0.01, 0.0, 0.0, x_d=0.0, dx_d=0.0, ddx_d=0.0, F_d=0.0)
    40.0
    >>> c.force(1e-6, 0.0, 1.0, x_d=0.0, dx_d=0.0, ddx_d=0.0, F_d=2.0)
    3.0
    """

    M_a: float
    k_p: float
    k_d: float
    k_f: float
    b_f: float
    switch_on: str = "x"
    _law: Callable = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.switch_on not in SWITCH_SIGNALS:
            raise ParameterError("switch_on", self.switch_on, "one of " + ", ".join(SWITCH_SIGNALS))
        object.__setattr__(self, "_law", self._make_law())

    @classmethod
    def from_params(cls, params: Controller, switch_on: str = "x") -> "SwitchedController":
        """The controller of a scenario's :class:`~fmu_switch.params.Controller`."""
        return cls(params.M_a, params.k_p, params.k_d, params.k_f, params.b_f, switch_on)

    def in_contact(self, x: float, F_e: float) -> bool:
        """Which branch applies: True for force control (3b)."""
        return (x > 0.0) if self.switch_on == "x" else (F_e > 0.0)

    def contact_array(self, x, F_e) -> np.ndarray:
        """Vectorised :meth:`in_contact`."""
        return np.asarray(x) > 0.0 if self.switch_on == "x" else np.asarray(F_e) > 0.0

    def force(self, x: float, v: float, F_e: float, x_d: float, dx_d: float, ddx_d: float,
              F_d: float) -> float:
        """Control force F_c [N] for one sample (plain floats)."""
        return self._law(x, v, F_e, x_d, dx_d, ddx_d, F_d)

    def force_function(self) -> Callable[..., float]:
        """The law as a plain function ``f(x, v, F_e, x_d, dx_d, ddx_d, F_d)``.

        The stepping loop calls it once per sample; the gains are bound as
        default arguments, which saves the attribute look-ups of a method.
        """
        return self._law

    def _make_law(self):
        # (3a) and (3b) are written once, in _motion and _force below: the
        # scalar law picks a branch, the array law (force_array) takes both
        # and selects; the same IEEE operations in the same order, so a batch
        # gives each run the single-run numbers bit for bit
        M_a, k_p, k_d, k_f, b_f = self.M_a, self.k_p, self.k_d, self.k_f, self.b_f
        if self.switch_on == "x":
            def law(x, v, F_e, x_d, dx_d, ddx_d, F_d, M_a=M_a, k_p=k_p, k_d=k_d, k_f=k_f, b_f=b_f,
                    motion=_motion, force=_force):
                if x > 0.0:
                    return force(v, F_e, F_d, k_f, b_f)                        # (3b)
                return motion(x, v, x_d, dx_d, ddx_d, M_a, k_p, k_d)          # (3a)
        else:
            def law(x, v, F_e, x_d, dx_d, ddx_d, F_d, M_a=M_a, k_p=k_p, k_d=k_d, k_f=k_f, b_f=b_f,
                    motion=_motion, force=_force):
                if F_e > 0.0:
                    return force(v, F_e, F_d, k_f, b_f)                        # (3b)
                return motion(x, v, x_d, dx_d, ddx_d, M_a, k_p, k_d)          # (3a)
        return law

    def force_array(self, x, v, F_e, x_d, dx_d, ddx_d, F_d) -> np.ndarray:
        """Vectorised :meth:`force` over arrays of samples (or of runs).

        Parameters
        ----------
        x, v, F_e : array_like
            Measurements [m], [m/s], [N].
        x_d, dx_d, ddx_d, F_d : array_like
            References [m], [m/s], [m/s^2], [N].

        Returns
        -------
        numpy.ndarray
            F_c [N], elementwise the same numbers as :meth:`force`.
        """
        x, v, F_e = (np.asarray(a, dtype=float) for a in (x, v, F_e))
        contact = self.contact_array(x, F_e)
        return np.where(contact, _force(v, F_e, F_d, self.k_f, self.b_f),                  # (3b)
                        _motion(x, v, x_d, dx_d, ddx_d, self.M_a, self.k_p, self.k_d))    # (3a)


def motion_control(x, v, x_d, dx_d, ddx_d, M_a, k_p, k_d):
    """(3a) resolved-acceleration motion control, for floats or arrays.

    Parameters
    ----------
    x, v : float or array_like
        Measured position [m] and velocity [m/s].
    x_d, dx_d, ddx_d : float or array_like
        Desired position, velocity, acceleration.
    M_a, k_p, k_d : float or array_like
        Estimated mass [kg] (for an arm: its operational-space inertia along
        the normal, which depends on the configuration), gains [N/m], [N s/m].

    Returns
    -------
    float or numpy.ndarray
        F_c [N].
    """
    return M_a * ddx_d + k_d * (dx_d - v) + k_p * (x_d - x)


def force_control(v, F_e, F_d, k_f, b_f):
    """(3b) force control with damping in contact, for floats or arrays.

    Parameters
    ----------
    v, F_e : float or array_like
        Measured velocity [m/s] and contact force [N].
    F_d : float or array_like
        Desired force [N].
    k_f, b_f : float or array_like
        Force gain [-] and damping in contact [N s/m].

    Returns
    -------
    float or numpy.ndarray
        F_c [N].
    """
    return F_d + k_f * (F_d - F_e) - b_f * v


# the names the single-run, array and batch laws bind (kept for callers of the old private names)
_motion = motion_control
_force = force_control


def batch_law(controllers, switch_on: str = "x"):
    """(3a)/(3b) over a batch of runs, each with its own gains, in one vectorised call.

    The same :func:`motion_control` and :func:`force_control` as the single-run law, with
    the gains as arrays: elementwise the same IEEE operations in the same
    order, so each run gets the single-run numbers bit for bit.

    Parameters
    ----------
    controllers : sequence of Controller
        The gains of each run (:class:`fmu_switch.params.Controller`).
    switch_on : {"x", "F_e"}
        Contact criterion, as in :class:`SwitchedController`.

    Returns
    -------
    callable
        ``law(idx, x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c``: arrays over the
        runs ``idx`` (indices into ``controllers``).
    """
    if switch_on not in SWITCH_SIGNALS:
        raise ParameterError("switch_on", switch_on, "one of " + ", ".join(SWITCH_SIGNALS))
    g = {name: np.array([getattr(c, name) for c in controllers], dtype=float)
         for name in ("M_a", "k_p", "k_d", "k_f", "b_f")}
    on_x = switch_on == "x"

    every = (g["M_a"], g["k_p"], g["k_d"], g["k_f"], g["b_f"])

    def law(idx, x, v, F_e, x_d, dx_d, ddx_d, F_d):
        # all runs going (a slice): the gains as they are, no indexing per sample
        M_a, k_p, k_d, k_f, b_f = every if isinstance(idx, slice) else (a[idx] for a in every)
        contact = (x > 0.0) if on_x else (F_e > 0.0)
        return np.where(contact, force_control(v, F_e, F_d, k_f, b_f),                # (3b)
                        motion_control(x, v, x_d, dx_d, ddx_d, M_a, k_p, k_d))        # (3a)
    return law


def load_law(reference: str):
    """A user's law named as ``"module:function"`` or ``"path/to/file.py:function"``.

    How a sweep file (``controller = "..."``) and the command line name a law
    that worker processes load for themselves. A factory may be named with
    call syntax and literal keyword arguments: ``"mylaws:impedance(K=6000.0)"``.

    Parameters
    ----------
    reference : str
        Where the law is.

    Returns
    -------
    callable
        ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c``.

    Raises
    ------
    ParameterError
        Naming the reference, when it cannot be imported or is not callable.
    """
    import ast
    import importlib
    import importlib.util

    allowed = 'a law as "module:function", "file.py:function" or "module:factory(key=value, ...)"'
    text = str(reference)
    where, sep, name = text.rpartition(":")
    if not sep or not where or not name:
        raise ParameterError("controller", reference, allowed)
    call = None
    if name.endswith(")") and "(" in name:
        name, _, args = name.partition("(")
        try:
            node = ast.parse(f"f({args}", mode="eval").body
            call = {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords}
            if node.args or None in call:
                raise ValueError("keyword arguments only")
        except (SyntaxError, ValueError) as exc:
            raise ParameterError("controller", reference, f"{allowed}; {exc}") from None
    try:
        if where.endswith(".py"):
            spec = importlib.util.spec_from_file_location(f"fmu_switch_user_law_{abs(hash(where))}", where)
            if spec is None or spec.loader is None:
                raise ImportError(f"cannot load {where}")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
        law = getattr(module, name)
        if call is not None:
            law = law(**call)
    except Exception as exc:              # whatever the user's module or factory raises
        raise ParameterError("controller", reference, f"{allowed} that imports here: "
                             f"{type(exc).__name__}: {exc}") from None
    if not callable(law):
        raise ParameterError("controller", reference, f"{allowed} naming a callable")
    from .provenance import LAW_REFERENCE, reference_provenance
    origin = where if where.endswith(".py") else getattr(module, "__file__", None)
    try:                                   # what a result's sidecar records of this law
        setattr(law, LAW_REFERENCE, reference_provenance(text, where, name, call, origin))
    except (AttributeError, TypeError):    # pragma: no cover - a callable that takes no attributes
        pass
    return law
