"""When-conditions as users write them, lowered to the one form the front end translates.

Run in the exporter's own Python (beside ``_driver.py``, which imports it); never imported
by fmu_switch.  ``modelica`` 0.0.205 translates a when-condition that is one relation
(``x > 1``); Modelica users also write ``sample(start, interval)``, ``initial()``,
``edge(b)``, ``change(v)``, ``{c1, c2}``, ``and``/``or``/``not`` and plain Booleans
(Modelica Language Specification 3.5, 3.7.5 and 8.3.5).  :func:`lower` rewrites every
when-branch into a relation the front end takes, and tags it with what the FMU's event
layer (``c/event_core.c``) must do beyond watching the relation's sign:

``state``
    a relation, or ``and``/``or``/``not`` of relations and Booleans: its indicator is the
    ``min`` (and), ``max`` (or) or negation (not) of the parts' indicators, a continuous
    function whose sign is the condition's value, so the integrator locates its changes
    as it locates a single relation's.
``sample``
    ``sample(s, i)``: the relation ``time >= _sampleN_next`` with two discrete variables
    of the model's own, the count of instants passed and the next instant ``s + n i``
    (computed from the count, never accumulated), advanced by the branch itself.  The FMU
    sets the count at the end of initialization to the first instant after the start time:
    an instant at the start time belongs to the initialization, where a when-clause is not
    active (8.6; ``{sample(...), initial()}`` is how a model also acts there).
``initial``
    ``initial()``: the branch acts once, at the end of initialization, and never again.
``change``
    ``change(v)`` of a discrete variable: the branch acts in the event iteration whenever
    ``v`` differs from its value when last looked at.

A vector condition ``{c1, c2, ...}`` becomes one when-clause per element with the same
body: the event iteration runs every acting branch from the values before the pass, so two
elements that become true at one instant write the same values once.

Time events (``time >= T`` with ``T`` a parameter expression, here or in an if-expression)
need no rewriting: ``_driver._event_list`` recognises them in the front end's indicators.
"""

from __future__ import annotations

import dataclasses

__all__ = ["LoweringError", "lower", "SAMPLE_PREFIX"]

#: hidden discrete variables made for sample(): not FMU variables
SAMPLE_PREFIX = "_sample"

_RELATION_OPS = ("<", "<=", ">", ">=")


class LoweringError(Exception):
    """A when-condition that has no lowering; the message names it."""


def lower(flat):
    """The flat model with every when-branch's condition a single relation.

    Parameters
    ----------
    flat : modelica.ir.flat.FlatModel
        The flattened model.

    Returns
    -------
    flat : FlatModel
        With the when-clauses rewritten and the sample() variables added.
    tags : list of dict
        One per when-branch, in order (that of the front end's events): ``{"kind": ...}``
        and, for ``sample``, the names of its count and next-instant variables and its
        start and interval expressions (``ir`` nodes), for ``change`` the variable watched.
    """
    from modelica.ir import nodes as ir  # noqa: PLC0415
    from modelica.ir.flat import FlatVariable  # noqa: PLC0415

    booleans = {v.name for v in flat.variables if v.base_type == "Boolean"}
    added: list = []
    tags: list[dict] = []
    whens = []
    never = ir.Binary("<", ir.Ref(("time",)), ir.RealLiteral(-1e300))

    def indicator(c):
        """An expression positive exactly while the Boolean ``c`` is true."""
        match c:
            case ir.Binary(op=op, lhs=lhs, rhs=rhs) if op in _RELATION_OPS:
                return ir.Binary("-", lhs, rhs) if op in (">", ">=") else ir.Binary("-", rhs, lhs)
            case ir.Binary(op="and" | "or", lhs=lhs, rhs=rhs):
                return ir.Call("min" if c.op == "and" else "max", (indicator(lhs), indicator(rhs)))
            case ir.Unary(op="not", operand=operand):
                return ir.Unary("-", indicator(operand))
            case ir.Call(name="edge", args=(arg,)):
                return indicator(arg)   # in a when-condition, edge(b) acts where b does
            case ir.BoolLiteral(value=value):
                return ir.RealLiteral(1.0 if value else -1.0)
            case ir.Ref() if c.name in booleans:
                return ir.IfExpr(c, ir.RealLiteral(1.0), ir.RealLiteral(-1.0))
        raise LoweringError(f"the when-condition part {_text(c)} is not a relation, a Boolean "
                            "variable, and/or/not of them, sample(), initial(), edge() or change()")

    def one(c, body):
        """One element of a condition: the lowered condition, the body, the tag."""
        match c:
            case ir.Binary(op=op) if op in _RELATION_OPS:
                return c, body, {"kind": "state"}
            case ir.Call(name="sample", args=(start, interval)):
                n = len(added) // 2 + 1
                count, nxt = f"{SAMPLE_PREFIX}{n}_count", f"{SAMPLE_PREFIX}{n}_next"
                added.extend([
                    FlatVariable(name=count, base_type="Real", variability="discrete",
                                 start=ir.RealLiteral(0.0), fixed=True,
                                 comment="sample(): instants passed"),
                    FlatVariable(name=nxt, base_type="Real", variability="discrete",
                                 start=start, fixed=True, comment="sample(): the next instant"),
                ])
                pre = ir.Call("pre", (ir.Ref((count,)),))
                advance = (
                    ir.Assign(ir.Ref((count,)), ir.Binary("+", pre, ir.RealLiteral(1.0))),
                    # (3.7.5) the instants are start + i * interval: from the count, not summed
                    ir.Assign(ir.Ref((nxt,)), ir.Binary(
                        "+", start, ir.Binary("*", ir.Binary("+", pre, ir.RealLiteral(1.0)), interval))),
                )
                return (ir.Binary(">=", ir.Ref(("time",)), ir.Ref((nxt,))), (*body, *advance),
                        {"kind": "sample", "count": count, "next": nxt,
                         "start": start, "interval": interval})
            case ir.Call(name="sample"):
                raise LoweringError(f"{_text(c)}: sample takes (start, interval); the clocked "
                                    "sample(u, clock) of Modelica 3.3 is not supported")
            case ir.Call(name="initial", args=()):
                return never, body, {"kind": "initial"}
            case ir.Call(name="change", args=(ir.Ref() as v,)):
                return never, body, {"kind": "change", "variable": v.name}
            case ir.Call(name="change"):
                raise LoweringError(f"{_text(c)}: change() of a variable only")
        return ir.Binary(">", indicator(c), ir.RealLiteral(0.0)), body, {"kind": "state"}

    for when in flat.whens:
        # {c1, c2, ...}: one clause per element (see the module's docstring)
        clauses: list[list] = [[]]
        for branch in when.branches:
            branch = ir.WhenBranch(branch.condition, _simultaneous(branch.body))
            c = branch.condition
            if isinstance(c, ir.Array):
                if len(when.branches) > 1:
                    raise LoweringError(f"a vector when-condition {_text(c)} in a when-clause "
                                        "with elsewhen branches")
                clauses = [[one(e, branch.body)] for e in c.elements]
            else:
                clauses[0].append(one(c, branch.body))
        for clause in clauses:
            branches = []
            for cond, body, tag in clause:
                branches.append(ir.WhenBranch(cond, body))
                tags.append(tag)
            whens.append(dataclasses.replace(when, branches=tuple(branches)))
    # a variable a when-clause assigns is discrete whether or not it says so (8.3.5); the
    # front end reads the prefix
    assigned = {s.target.name for w in whens for b in w.branches for s in b.body
                if isinstance(s, ir.Assign) and isinstance(s.target, ir.Ref)}
    assigned -= _differentiated(flat.equations)   # a state: the front end says reinit()
    variables = tuple(
        dataclasses.replace(v, variability="discrete")
        if v.variability == "continuous" and v.name in assigned else v
        for v in flat.variables)
    flat = dataclasses.replace(flat, variables=(*variables, *added), whens=tuple(whens))
    return flat, tags


def _simultaneous(body):
    """A when-branch's equations as simultaneous ones (8.3.5): every right-hand side with the
    branch's own new values put in for the variables it assigns (``pre(v)`` stays the value
    before the event).  The front end runs the body as statements from the pre-event values,
    where ``u = k * e`` beside ``e = r - x`` would read the old ``e``."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    values = {s.target.name: s.value for s in body
              if isinstance(s, ir.Assign) and isinstance(s.target, ir.Ref)}
    if not values:
        return body

    def put(node, seen):
        if isinstance(node, ir.Call) and node.name == "pre":
            return node
        if isinstance(node, ir.Ref) and node.name in values:
            if node.name in seen:
                raise LoweringError(f"the equations of a when-branch determine {node.name} "
                                    f"through itself ({' -> '.join((*seen, node.name))})")
            return put(values[node.name], (*seen, node.name))
        if isinstance(node, (ir.Binary, ir.Unary, ir.Call, ir.IfExpr)):
            return dataclasses.replace(node, **{
                f: (tuple(put(a, seen) for a in getattr(node, f)) if isinstance(getattr(node, f), tuple)
                    else put(getattr(node, f), seen))
                for f in node.__slots__ if f in ("lhs", "rhs", "operand", "args", "condition", "then",
                                                 "otherwise")})
        return node

    out = []
    for s in body:
        if isinstance(s, ir.Assign) and isinstance(s.target, ir.Ref):
            out.append(dataclasses.replace(s, value=put(s.value, (s.target.name,))))
        elif isinstance(s, ir.Reinit):
            out.append(dataclasses.replace(s, value=put(s.value, ())))
        else:
            out.append(s)
    return tuple(out)


def _differentiated(equations) -> set:
    """The names under der() in the equations."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    found: set = set()

    def walk(node):
        if isinstance(node, ir.Call) and node.name == "der" and node.args and isinstance(node.args[0], ir.Ref):
            found.add(node.args[0].name)
        for name in getattr(node, "__slots__", ()):
            child = getattr(node, name, None)
            for c in child if isinstance(child, tuple) else (child,):
                if hasattr(c, "__slots__"):
                    walk(c)

    for eq in equations:
        walk(eq)
    return found


def _text(node) -> str:
    try:
        from modelica.lang.unparse import unparse_expr  # noqa: PLC0415
        return f"`{unparse_expr(node)}`"
    except Exception:  # noqa: BLE001 - a node unparse cannot print is named by its type
        return type(node).__name__
