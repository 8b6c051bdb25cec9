"""A scenario's controller as Modelica: ``FmuSwitch.Controllers.SwitchedController``.

The piecewise reference of (3a)/(4) as the tables of
``FmuSwitch.Controllers.reference``, and the declaration modifier with the
gains and the period, as used in ``FmuSwitch.Examples``.
"""

from __future__ import annotations

__all__ = ["modelica_reference", "modelica_modifier"]


def modelica_reference(scenario) -> dict:
    """The trajectory of a scenario as the tables of ``FmuSwitch.Controllers.reference``.

    Each interval of the piecewise reference becomes one row: start time
    ``tk``, ``kind`` (0 free: ``a`` is x_d; 1 contact: ``a`` is F_d), the power
    coefficients ``a[i, j+1]`` of ``s**j`` with ``s = t - tk[i]`` (converted
    from scipy's Bernstein form), and for contact the homogeneous amplitude
    ``c`` of (4) at ``tk``.

    Parameters
    ----------
    scenario : str or Scenario
        Scenario name, TOML path or Scenario.

    Returns
    -------
    dict
        ``n, tk, kind, a, c, tStop, ke_hat, be_hat``.
    """
    from ..params import load_scenario, wall_estimates
    from ..trajectory import trajectory_for
    sc = load_scenario(scenario)
    traj = trajectory_for(sc)
    tk, kind, a, c = [], [], [], []
    for piece in traj.pieces:
        contact = hasattr(piece, "knots")
        poly = piece.polynomial          # F_d (contact) or x_d (free), highest power first
        order = poly.shape[0]
        for i in range(poly.shape[1]):
            tk.append(float(piece.breaks[i]))
            kind.append(int(contact))
            coef = [0.0] * 6
            for j in range(order):
                coef[order - 1 - j] = float(poly[j, i])
            a.append(coef)
            c.append(float(piece.c[i]) if contact else 0.0)
    ke_hat, be_hat = wall_estimates(sc)
    return {"n": len(tk), "tk": tk, "kind": kind, "a": a, "c": c, "tStop": float(traj.t_stop),
            "ke_hat": float(ke_hat), "be_hat": float(be_hat)}


def modelica_modifier(scenario, indent: str = "      ") -> str:
    """The ``SwitchedController`` modifier of a scenario: gains, period, reference tables.

    Parameters
    ----------
    scenario : str or Scenario
        Scenario name, TOML path or Scenario.
    indent : str
        Indentation of the continuation lines.

    Returns
    -------
    str
        ``"(M_a=..., ..., a=[...])"``, as in ``FmuSwitch.Examples``.
    """
    from ..params import load_scenario
    sc = load_scenario(scenario)
    ref = modelica_reference(sc)
    g = sc.controller
    num = repr
    rows = (";\n" + indent + "   ").join(", ".join(num(v) for v in row) for row in ref["a"])
    parts = [
        f"M_a={num(g.M_a)}, k_p={num(g.k_p)}, k_d={num(g.k_d)}, k_f={num(g.k_f)}, b_f={num(g.b_f)}",
        f"ke_hat={num(ref['ke_hat'])}, be_hat={num(ref['be_hat'])}, h={num(1 / sc.rate)}, t0={num(sc.t0)}",
        f"n={ref['n']}, tStop={num(ref['tStop'])}",
        "tk={" + ", ".join(num(v) for v in ref["tk"]) + "}",
        "kind={" + ", ".join(str(v) for v in ref["kind"]) + "}",
        "c={" + ", ".join(num(v) for v in ref["c"]) + "}",
        "a=[" + rows + "]",
    ]
    return "(\n" + indent + (",\n" + indent).join(parts) + ")"
