"""Front end of the Modelica -> FMU exporter: run in the exporter's own Python >= 3.12 venv.

Not imported by fmu_switch (which runs on Python >= 3.10): the main package starts this
file as a subprocess with the venv's interpreter (:mod:`fmu_switch.modelica.exporter.frontend`)
and reads one JSON document from its standard output.

    python _driver.py --package DIR --model Plants.RigidContact

It merges the package (``package.mo``, ``package.order``, one file per class) into one text,
parses, flattens and causalizes it with the PyPI ``modelica`` package (pinned in
``modelica/exporter/requirements.txt``) and prints what the C generator of the main package
needs: the variables with causality, variability, unit, min/max, start and description,
the parameters' values and dependencies as C expressions, the states and their start values,
the switching relation (the event indicator) of a model with one relation of the states and
no when-clause, or else the model's events (every relation and when-branch, in the order of
the generated ``indicators``/``transition``, with the discrete variables the when-clauses
assign), a travel limit ``when abs(s) >= L then terminate(...)`` if there is one, and the C
unit that ``modelica.sim.cgen`` writes for the derivatives, outputs, event indicators and
transitions.

Two defects of ``modelica`` 0.0.205 are worked around here, generically:
top-level inputs are dropped by the generated C (it reads an ``F_c`` nothing sets), so they
are turned into parameters before causalization and the FMU writes them into the parameter
array; and a ``terminate()`` in a ``when`` body has no C translation, so it is taken out of
the body and the FMU handles the stop itself (the shared FMI layer's travel limit).

On failure it prints ``{"error": {...}}`` naming the construct, the file and the line, and
exits with status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import random
import re
import sys
from pathlib import Path

try:       # run as a script, beside its lowering module (how the front end runs it)
    from _when_lowering import SAMPLE_PREFIX, LoweringError, lower
except ImportError:   # imported as a module of the package (the docs' checks)
    from ._when_lowering import SAMPLE_PREFIX, LoweringError, lower

__all__ = ["main"]

WITHIN = re.compile(r"^\s*within\b[^;]*;", re.MULTILINE)
MERGED = "<merged>"


class Refused(Exception):
    """An input the exporter cannot translate: message, construct, merged line."""

    def __init__(self, message, construct="", line=None):
        super().__init__(message)
        self.construct, self.line = construct, line


# ------------------------------------------------------------------ package merging


class Merged:
    """The package as one text, and where each merged line came from."""

    def __init__(self, root: Path):
        self.root = root
        self.origin: list[tuple[str, int]] = []   # merged line (0-based) -> (file, line)
        self.text = self._merge(root)

    def _read(self, path: Path) -> str:
        try:
            return path.read_text(encoding="utf-8")
        except OSError as exc:
            raise Refused(f"cannot read {path}: {exc.strerror}", "file") from None

    def _merge(self, root: Path) -> str:
        # package.mo's text up to its final `end <Name>;`, then each class of
        # package.order (or every *.mo beside it), then that `end`: what a tool that loads
        # the directory sees, as one file for a parser that reads one text.
        main = root / "package.mo"
        if not main.is_file():
            raise Refused(f"{root} is not a Modelica package directory (no package.mo)", "package")
        text = self._read(main)
        name = root.name
        end = re.search(rf"\bend\s+{re.escape(name)}\s*;\s*$", text)
        if end is None:
            raise Refused(f"package.mo does not end with `end {name};`", "package",
                          None)
        head, tail = text[: end.start()], text[end.start():]
        pieces: list[tuple[str, str, int]] = [(str(main), self._blank_within(head), 1)]
        order = root / "package.order"
        names = (self._read(order).split() if order.is_file()
                 else sorted(p.stem for p in root.glob("*.mo") if p.name != "package.mo"))
        for member in names:
            path = root / f"{member}.mo"
            sub = root / member
            if path.is_file():
                pieces.append((str(path), self._blank_within(self._read(path)), 1))
            elif (sub / "package.mo").is_file():
                nested = Merged(sub)
                # nested package: its merged text, lines mapped through its own table
                pieces.append((nested, nested.text, 1))
        pieces.append((str(main), tail, head.count("\n") + 1))
        out = []
        for source, body, first in pieces:
            lines = body.split("\n")
            for k, _ in enumerate(lines):
                if isinstance(source, Merged):
                    self.origin.append(source.origin[k] if k < len(source.origin) else ("?", 0))
                else:
                    self.origin.append((source, first + k))
            out.append(body)
        return "\n".join(out)

    @staticmethod
    def _blank_within(text: str) -> str:
        # blank out `within ...;` keeping the line count, so lines stay mappable
        return WITHIN.sub(lambda m: " " * len(m.group(0).replace("\n", "")) + "\n" * m.group(0).count("\n"),
                          text, count=1)

    def where(self, line: int | None) -> tuple[str, int]:
        if line is None or not (1 <= line <= len(self.origin)):
            return "", 0
        return self.origin[line - 1]

    def line_of(self, pattern: str, after: int = 0) -> int | None:
        """First merged line (1-based) matching ``pattern`` outside comments, from ``after``."""
        rx = re.compile(pattern)
        if not hasattr(self, "_code"):
            self._code = _code_only(self.text).split("\n")
        for k, code in enumerate(self._code[after:], start=after + 1):
            if rx.search(code):
                return k
        return None


# ------------------------------------------------------------------ translation


def _span_line(message: str) -> int | None:
    m = re.search(re.escape(MERGED) + r":(\d+)(?::\d+)?", message)
    return int(m.group(1)) if m else None


def _class_line(merged: Merged, qualified: str) -> int | None:
    short = qualified.rsplit(".", 1)[-1]
    return merged.line_of(rf"\b(model|block|class|package|connector|record|function)\s+{re.escape(short)}\b")


def _prescan(merged: Merged, program, qualified: str) -> None:
    """Constructs the front end cannot translate, refused with their line before it tries.

    Only in the classes the model uses: its own text and that of every class it names.
    """
    from modelica.lang.unparse import unparse  # noqa: PLC0415

    used: set[str] = set()
    pending = [qualified]
    classes = {}

    def collect(cls, prefix):
        full = f"{prefix}.{cls.name}" if prefix else cls.name
        classes[full] = cls
        for member in getattr(cls, "classes", ()) or ():
            collect(member, full)

    for cls in program.classes:
        collect(cls, "")
    shorts = {}
    for full in classes:
        shorts.setdefault(full.rsplit(".", 1)[-1], []).append(full)
    while pending:
        name = pending.pop()
        if name in used or name not in classes:
            continue
        used.add(name)
        if classes[name].restriction == "package":
            continue  # a package's members are scanned only where the model uses them
        try:
            text = unparse(classes[name])
        except Exception:  # noqa: BLE001 - a class unparse cannot print is scanned by name only
            text = ""
        for ident in set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text)):
            for full in shorts.get(ident, ()):
                pending.append(full)
    rules = [
        (r"\bexternal\b", "external function", "external functions are not supported (no C library is linked into the FMU)"),
    ]
    for name in sorted(used):
        cls = classes[name]
        if cls.restriction == "package":
            continue
        line = _class_line(merged, name)
        if line is None:
            continue
        if re.search(rf"\b{re.escape(cls.name)}\s*=", merged.text.split("\n")[line - 1]):
            end = line  # short class definition: one line
        else:
            end = merged.line_of(rf"\bend\s+{re.escape(cls.name)}\s*;", line - 1) or len(merged.origin)
        body = "\n".join(merged.text.split("\n")[line - 1:end])
        for pattern, construct, why in rules:
            hit = re.search(pattern, _code_only(body))
            if hit:
                k = line + _code_only(body)[: hit.start()].count("\n")
                raise Refused(f"{why}: `{construct}` in {name}", construct, k)


def _when_line(merged: Merged, qualified: str, condition: str | None = None,
               pattern: str | None = None) -> int | None:
    """The line of the ``when`` of ``condition`` (spaces ignored) in the class, else of its
    first ``when`` matching ``pattern``, else of its first ``when``; else the class line."""
    start = _class_line(merged, qualified) or 1
    lines = _code_only(merged.text).split("\n")
    first = None
    for k in range(start - 1, len(lines)):
        code = lines[k]
        if not re.search(r"\bwhen\b", code) or re.search(r"\bend\s+when\b", code):
            continue
        if condition and condition.replace(" ", "") in code.replace(" ", ""):
            return k + 1
        if first is None and (pattern is None or re.search(pattern, code)):
            first = k + 1
    return first or start


def _code_only(text: str) -> str:
    """``text`` with comments and string literals blanked (same line count)."""
    def blank(m):
        return re.sub(r"[^\n]", " ", m.group(0))
    return re.sub(r'"(?:[^"\\]|\\.)*"|//[^\n]*|/\*.*?\*/', blank, text, flags=re.S)


class _Job:
    """One translation: the merged package, the model's qualified name, and the two helpers
    every step uses (an expression in C, a parameter expression's value)."""

    def __init__(self, root: Path, model: str):
        self.merged = Merged(root)
        package = root.name
        self.qualified = model if model.startswith(package + ".") else f"{package}.{model}"

    def line(self) -> int | None:
        return _class_line(self.merged, self.qualified)

    def c_of(self, node, symbols, what):
        from modelica.sim.dialect import C  # noqa: PLC0415
        from modelica.sim.emit import emit_expr  # noqa: PLC0415
        try:
            return emit_expr(node, symbols, dialect=C)
        except Exception as exc:  # noqa: BLE001
            raise Refused(f"{self.qualified}: {what} has no C translation: {exc}", what,
                          self.line()) from None

    @staticmethod
    def value(node, env):
        from modelica.ir.evaluate import evaluate  # noqa: PLC0415
        try:
            return float(evaluate(node, env))
        except Exception:  # noqa: BLE001
            return None


def translate(root: Path, model: str) -> dict:
    """The JSON description of ``model`` (see the module's docstring), step by step."""
    job = _Job(root, model)
    flat = _flat_model(job)
    flat, inputs, stops = _interface(flat)
    system, code, emitter, events, when_tags = _system(job, flat)
    params = list(system.parameters)
    psym = {v.name: f"p[{k}]" for k, v in enumerate(params)}
    zsym = {name: f"z[{k}]" for k, name in enumerate(system.states)}
    env, plist = _parameters(job, system, params, inputs)
    svars = _state_list(job, system, psym, env)
    single = _one_relation(job, system, events, has_whens=bool(flat.whens))
    event_list = None if single else _event_list(job.qualified, job.merged, system, events, emitter,
                                                 psym, job.c_of, job.value, env, when_tags)
    gap = _gap(job, system, events, zsym) if single else None
    travel = _travel(job, system, stops, psym, zsym)
    observed = list(emitter.observed)
    top = _top_variables(flat, inputs, emitter, env)
    for sv in svars:
        sv["obs"] = observed.index(sv["name"])
    line = job.line()
    cls_comment = ""
    if line:
        m = re.search(r'\b(?:model|block|class)\s+\w+\s+"((?:[^"\\]|\\.)*)"',
                      job.merged.text.split("\n")[line - 1])
        cls_comment = m.group(1) if m else ""
    file, fline = job.merged.where(line)
    return {
        "name": job.qualified.rsplit(".", 1)[-1], "qualified": job.qualified,
        "description": cls_comment, "file": file, "line": fline,
        "params": plist, "states": svars, "variables": top,
        "nobs": len(observed),
        "nw": len(observed) + len(emitter.watched) + (1 if emitter.switching is not None else 0),
        "gap": gap, "travel": travel, "code": code, "events": event_list,
        "affine": _affinity(system, params, env, gap, inputs, _configurations(event_list, emitter)),
        "frontend": "modelica " + _version(),
        "origins": _origins(system, observed, job.merged),
    }


def _flat_model(job: _Job):
    """Parse, refuse what the front end cannot translate, flatten (errors with their line)."""
    from modelica.ir.flatten import FlattenError  # noqa: PLC0415
    from modelica.ir.source import flatten  # noqa: PLC0415
    from modelica.lang.lexer import ModelicaSyntaxError  # noqa: PLC0415
    from modelica.lang.parse import parse  # noqa: PLC0415
    merged, qualified = job.merged, job.qualified
    try:
        program = parse(merged.text, MERGED)
    except ModelicaSyntaxError as exc:
        raise Refused(f"syntax error: {exc.msg}", "syntax", exc.lineno) from None
    _prescan(merged, program, qualified)
    try:
        flat = flatten(program, qualified)
    except FlattenError as exc:
        raise _flatten_refusal(job, str(exc)) from None
    except (ValueError, TypeError, KeyError, IndexError) as exc:
        raise Refused(f"cannot flatten {qualified}: {_clean(str(exc))}", "flattening",
                      _span_line(str(exc)) or job.line()) from None
    # arrays left unflattened
    for v in flat.variables:
        if "[" in v.name and v.variability == "parameter" and v.binding is None and v.start is None:
            raise Refused(f"array parameter {v.name} has no value after flattening", "array",
                          job.line())
    return flat


def _flatten_refusal(job: _Job, text: str) -> Refused:
    """The front end's flattening error as a refusal naming the class or name and its line."""
    line = _span_line(text)
    quoted = re.findall(r"'([A-Za-z_][\w.]*)'", text)
    if line is None:
        for q in quoted:
            line = job.merged.line_of(rf"\b{re.escape(q.rsplit('.', 1)[-1])}\b")
            if line:
                break
    if line is None:
        line = job.line()
    unknown = re.search(r"unknown|not found|nothing named|no nested class", text)
    construct = "unknown class" if unknown else "flattening"
    named = f" {quoted[0]}" if unknown and quoted else ""
    head = (f"unknown class or name{named} in {job.qualified}" if unknown
            else f"cannot flatten {job.qualified}")
    return Refused(f"{head}: {_clean(text)}", construct, line)


def _interface(flat):
    """Top-level inputs as parameters (the generated C drops inputs; the FMU writes them into
    the parameter array) and terminate() out of the when-clauses (the FMU's travel limit
    does the stop): the flat model, the inputs' names, the terminate conditions."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    from modelica.sim.emit import is_terminate  # noqa: PLC0415
    inputs = [v.name for v in flat.variables if v.causality == "input" and "." not in v.name]
    variables = tuple(
        dataclasses.replace(v, variability="parameter",
                            binding=v.start if v.start is not None else ir.RealLiteral(0.0))
        if v.name in inputs else v
        for v in flat.variables)
    stops, whens = [], []
    for when in flat.whens:
        branches = []
        for branch in when.branches:
            body = tuple(s for s in branch.body if not is_terminate(s))
            if len(body) != len(branch.body):
                stops.append(branch.condition)
            if body:
                branches.append(dataclasses.replace(branch, body=body))
            elif len(body) == len(branch.body):
                branches.append(branch)
        if branches:
            whens.append(dataclasses.replace(when, branches=tuple(branches)))
    # when-clauses with reinit()/pre()/discrete assignments stay in the model: the front
    # end emits their indicators and transitions (the event path of the FMU runs them)
    return dataclasses.replace(flat, variables=variables, whens=tuple(whens)), inputs, stops


def _system(job: _Job, flat):
    """When-conditions lowered, the model causalized, its C unit and its events emitted."""
    from modelica.ir.causalize import CausalizationError, causalize  # noqa: PLC0415
    from modelica.sim import cgen  # noqa: PLC0415
    from modelica.sim.dialect import C  # noqa: PLC0415
    from modelica.sim.emit import EmitError, Emitter  # noqa: PLC0415
    merged, qualified = job.merged, job.qualified
    try:
        flat, when_tags = lower(flat)
    except LoweringError as exc:
        raise Refused(f"{qualified}: {exc}", "when-condition", _when_line(merged, qualified)) from None
    try:
        system = causalize(flat)
    except CausalizationError as exc:
        text = _clean(str(exc))
        construct = ("unbalanced model" if re.search(r"equation|variable|unknown|balanc|singular|match",
                                                     text, re.I) else "causalization")
        raise Refused(f"{construct} {qualified}: {text}", construct, job.line()) from None
    try:
        code = cgen.unit(system)
        emitter = Emitter(system, dialect=C)
        events = emitter.events()
    except EmitError as exc:
        text = str(exc)
        quoted = re.findall(r"'([^']+)'", text)
        line = _span_line(text) or (
            _when_line(merged, qualified, quoted[0] if quoted else None)
            if re.search(r"when|reinit", text) else None) or job.line()
        raise Refused(f"{qualified}: no C translation: {_clean(text)}", "code generation",
                      line) from None
    return system, code, emitter, events, when_tags


def _parameter_order(job: _Job, params):
    """Parameters in dependency order with their values: ``(env, [(v, node, dependent)])``."""
    from modelica.ir.rewrite import names  # noqa: PLC0415
    env: dict[str, float] = {}
    pending, order = list(params), []
    for _ in range(len(params) + 1):
        rest = []
        for v in pending:
            node = v.binding if v.binding is not None else v.start
            refs = set(names(node)) if node is not None else set()
            if refs - set(env):
                rest.append(v)
                continue
            env[v.name] = job.value(node, env) if node is not None else 0.0
            order.append((v, node, bool(refs)))
        pending = rest
        if not pending:
            break
    arrays = [v for v in pending if "[" in v.name]
    if arrays:
        v = arrays[0]
        refs = sorted(set(names(v.binding if v.binding is not None else v.start)) - set(env))
        owner, _, attr = v.name.rpartition(".")
        attr = attr.split("[", 1)[0]
        line = (job.merged.line_of(rf"\b{re.escape(owner.rsplit('.', 1)[-1])}\s*\(.*\b{re.escape(attr)}\s*=")
                if owner else None) or job.line()
        raise Refused(f"array parameter {v.name.split('[', 1)[0]} is modified from outside "
                      f"({owner or job.qualified}({attr} = {', '.join(refs)})) and the front end leaves "
                      "the array unflattened; give the elements instead, e.g. "
                      f"{attr} = {{{refs[0] if refs else 'k'}[1], ...}} or move the value into the component",
                      "array", line)
    if pending:
        raise Refused(f"{job.qualified}: parameters {', '.join(v.name for v in pending)} depend on "
                      "each other in a cycle or on non-parameters", "parameter", job.line())
    return env, order


def _parameters(job: _Job, system, params, inputs):
    """The parameters (independent: a value; dependent: a C expression of others; inputs),
    with their ranges (min/max, and assert() bounds)."""
    env, order = _parameter_order(job, params)
    pslot = {v.name: k for k, v in enumerate(params)}
    psym = {v.name: f"p[{k}]" for k, v in enumerate(params)}
    ranges = _assert_ranges(system, env, params)
    plist = []
    for v, node, dependent in order:
        lo = job.value(v.minimum, env) if v.minimum is not None else None
        hi = job.value(v.maximum, env) if v.maximum is not None else None
        strict = ranges.get(v.name, {})
        plist.append({
            "name": v.name, "slot": pslot[v.name],
            "kind": "input" if v.name in inputs else ("dependent" if dependent else "parameter"),
            "value": env[v.name],
            "expr": job.c_of(node, psym, f"binding of {v.name}") if dependent else None,
            "unit": v.unit or "", "description": v.comment or "",
            "min": lo, "max": hi,
            "min_exclusive": bool(strict.get("min_exclusive")) and lo is not None and strict.get("min") == lo,
            "max_exclusive": bool(strict.get("max_exclusive")) and hi is not None and strict.get("max") == hi,
            "top": "." not in v.name,
        })
        if strict.get("min") is not None and (lo is None or strict["min"] > lo):
            plist[-1]["min"] = strict["min"]
            plist[-1]["min_exclusive"] = strict.get("min_exclusive", False)
        if strict.get("max") is not None and (hi is None or strict["max"] < hi):
            plist[-1]["max"] = strict["max"]
            plist[-1]["max_exclusive"] = strict.get("max_exclusive", False)
    return env, plist


def _state_list(job: _Job, system, psym, env):
    """The states: derivative name, start value (a parameter expression in C), nominal."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    from modelica.ir.rewrite import names  # noqa: PLC0415
    svars = []
    for name in system.states:
        v = system[name]
        start = v.start if v.start is not None else ir.RealLiteral(0.0)
        if set(names(start)) - set(psym):
            raise Refused(f"{job.qualified}: start value of state {name} is not a parameter expression",
                          "start value", job.line())
        svars.append({
            "name": name, "der": system.derivative[name],
            "start": job.c_of(start, psym, f"start of {name}"),
            "nominal": job.value(v.nominal, env) if v.nominal is not None else None,
            "unit": v.unit or "", "description": v.comment or "",
        })
    return svars


def _one_relation(job: _Job, system, events, has_whens: bool) -> bool:
    """One relation of the states and no when-clause: the shared layer's contact mode (and
    its exact flow); anything else takes the generic event path (every relation and
    when-condition an event indicator, event iteration on the front end's transitions)."""
    from modelica.ir.rewrite import names  # noqa: PLC0415
    if any(e.trigger.switch is not None for e in events):
        raise Refused(f"{job.qualified}: the front end switches between state sets (dynamic state "
                      "selection); the FMU has one fixed set of states", "state selection",
                      job.line())
    relations = [e for e in events if e.trigger.latch is not None]
    return (not has_whens and len(relations) <= 1
            and not any(set(names(e.indicator)) - set(system.states) for e in relations))


def _gap(job: _Job, system, events, zsym):
    """The contact gap of a one-relation model: its latch slot and its indicator in C."""
    relations = [e for e in events if e.trigger.latch is not None]
    if not relations:
        return None
    rel = relations[0]
    return {"latch": rel.trigger.latch, "expr": job.c_of(rel.indicator, zsym, "relation"),
            "condition": rel.trigger.condition}


def _travel(job: _Job, system, stops, psym, zsym):
    """``when abs(<state>) >= <parameter> then terminate(...)``: the FMU's travel limit."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    from modelica.ir.rewrite import names  # noqa: PLC0415
    if len(stops) > 1:
        raise Refused(f"{job.qualified}: more than one terminate() when-clause", "terminate", job.line())
    travel = None
    for cond in stops:
        ok = (isinstance(cond, ir.Binary) and cond.op in (">=", ">")
              and isinstance(cond.lhs, ir.Call) and cond.lhs.name == "abs" and len(cond.lhs.args) == 1)
        if ok:
            arg = cond.lhs.args[0]
            arg = system.aliases.get(arg.name, arg) if isinstance(arg, ir.Ref) else arg
            ok = not (set(names(arg)) - set(system.states)) and not (set(names(cond.rhs)) - set(psym))
        if not ok:
            raise Refused(f"{job.qualified}: terminate() is supported as a travel limit "
                          "`when abs(<state>) >= <parameter> then terminate(...)` only",
                          "terminate", job.merged.line_of(r"\bterminate\s*\(", (job.line() or 1) - 1))
        travel = {"expr": job.c_of(arg, zsym, "travel"), "limit": job.c_of(cond.rhs, psym, "travel limit")}
    return travel


def _top_variables(flat, inputs, emitter, env):
    """The model's own Real and Integer variables that become FMU variables."""
    top = []
    observed = list(emitter.observed)
    remembered = set(emitter.remembered)
    for v in flat.variables:
        if ("." in v.name or v.variability in ("parameter", "constant") or v.name in inputs
                or v.name.startswith(SAMPLE_PREFIX)):
            continue
        if v.base_type not in ("Real", "Integer") or (v.base_type == "Integer" and v.name not in remembered):
            continue
        top.append({"name": v.name, "causality": "output" if v.causality == "output" else "local",
                    "variability": "discrete" if v.name in remembered else "continuous",
                    "obs": observed.index(v.name), "unit": v.unit or "",
                    "description": v.comment or "",
                    "min": _Job.value(v.minimum, env) if v.minimum is not None else None,
                    "max": _Job.value(v.maximum, env) if v.maximum is not None else None})
    return top

def _event_list(qualified, merged, system, events, emitter, psym, c_of, value, env,
                when_tags) -> dict:
    """The events of the generic event path: one indicator per when-branch and relation, in
    the front end's order (that of its ``indicators``/``transition`` C functions), and the
    discrete variables the when-clauses assign (their workspace slots and start values)."""
    from modelica.ir.rewrite import names  # noqa: PLC0415
    out = []
    # the branches of each when-clause come first, in order: its elsewhen branches act only
    # where no earlier branch of the same clause does
    group = [g for g, when in enumerate(system.whens) for _ in when.branches]
    wsym = {**psym, **{name: f"w[{emitter.slots[name]}]" for name in emitter.remembered}}
    for k, e in enumerate(events):
        branch = e.trigger.latch is None
        tag = when_tags[k] if branch and k < len(when_tags) else {"kind": "state"}
        entry = {"index": k, "kind": "relation" if not branch else "when",
                 "latch": e.trigger.latch, "condition": _shown(e.trigger.condition, tag),
                 "group": group[k] if branch and k < len(group) else -1,
                 "reinit": bool(e.trigger.reinitialises), "timing": tag["kind"]}
        if tag["kind"] in ("state", "sample"):
            at = _time_event(e.indicator, set(wsym))
            if at is not None:
                # a time event: the instant itself, exact (not located by bisection)
                entry["timing"] = "sample" if tag["kind"] == "sample" else "time"
                entry["at"] = c_of(at[0], wsym, f"the time of {e.trigger.condition}")
                entry["direction"] = at[1]
        if tag["kind"] == "sample":
            for key in ("start", "interval"):
                if set(names(tag[key])) - set(psym):
                    raise Refused(f"{qualified}: the {key} of {entry['condition']} must be a "
                                  "parameter expression", "sample()",
                                  _when_line(merged, qualified, None, r"\bsample\s*\("))
            interval = value(tag["interval"], env)
            if interval is None or not interval > 0:
                raise Refused(f"{qualified}: the interval of {entry['condition']} is {interval}; "
                              "it must be > 0", "sample()",
                              _when_line(merged, qualified, None, r"\bsample\s*\("))
            entry.update(count=emitter.slots[tag["count"]], next=emitter.slots[tag["next"]],
                         start=c_of(tag["start"], psym, "sample start"),
                         interval=c_of(tag["interval"], psym, "sample interval"))
        if tag["kind"] == "change":
            if tag["variable"] not in emitter.slots or tag["variable"] not in set(emitter.remembered):
                raise Refused(f"{qualified}: change({tag['variable']}): only a discrete variable "
                              "that a when-clause assigns can be watched", "change()",
                              _when_line(merged, qualified, None, r"\bchange\s*\("))
            entry["slot"] = emitter.slots[tag["variable"]]
        out.append(entry)
    discrete = []
    for name in emitter.remembered:
        v = system[name]
        start = v.start if v.start is not None else None
        if start is not None and set(names(start)) - set(psym):
            raise Refused(f"{qualified}: start value of discrete variable {name} is not a "
                          "parameter expression", "start value", _class_line(merged, qualified))
        discrete.append({
            "name": name, "slot": emitter.slots[name], "type": v.base_type,
            "start": c_of(start, psym, f"start of {name}") if start is not None else "0.0",
            "start_value": (value(start, env) if start is not None else 0.0),
            "start_literal": start is None or not set(names(start)),
        })
    return {"list": out, "discrete": discrete}


def _origins(system, observed, merged) -> dict:
    """Where each computed value comes from, in the order the model computes them (the
    observed slot, the equation's file, line and text, the observed slots it reads), and
    the observed variables' names as the modeller writes them.  For the error of a value
    that is not a number inside its branch (``c/not_finite.h``)."""
    from modelica.ir.rewrite import names  # noqa: PLC0415
    from modelica.lang.unparse import unparse_expr  # noqa: PLC0415
    slot = {name: k for k, name in enumerate(observed)}
    states = {system.derivative[name]: name for name in system.states}

    def shown(name):   # the front end's der_x is der(x) to the modeller
        return f"der({states[name]})" if name in states else name
    out = []
    for block in system.modes[0].blocks:
        for unknown in block.unknowns:
            if unknown not in slot or not block.equations:
                continue
            eq = block.equations[0]
            span = getattr(eq, "span", None)
            file, line = merged.where(span.line if span is not None else None)
            try:
                text = f"{unparse_expr(eq.lhs)} = {unparse_expr(eq.rhs)}"
            except Exception:  # noqa: BLE001 - an equation unparse cannot print is named by its line
                text = ""
            reads = sorted({slot[n] for n in (*names(eq.lhs), *names(eq.rhs)) if n in slot} - {slot[unknown]})
            out.append({"obs": slot[unknown], "name": shown(unknown), "file": Path(file).name if file else "",
                        "line": line, "equation": re.sub(r"[A-Za-z_][\w.]*", lambda m: shown(m.group(0)), text),
                        "reads": reads})
    return {"values": out, "names": [shown(n) for n in observed]}


def _time_event(indicator, constant: set):
    """``(T, direction)`` when ``indicator`` is ``time - T`` (direction +1) or ``T - time``
    (-1) with ``T`` of parameters and discrete variables alone: a time event at ``T``."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    from modelica.ir.rewrite import names  # noqa: PLC0415

    def fixed(node):
        return "time" not in set(names(node)) and set(names(node)) <= constant

    time = ir.Ref(("time",))
    match indicator:
        case ir.Ref() if indicator == time:
            return ir.RealLiteral(0.0), 1
        case ir.Unary(op="-", operand=operand) if operand == time:
            return ir.RealLiteral(0.0), -1
        case ir.Binary(op="-", lhs=lhs, rhs=rhs) if lhs == time and fixed(rhs):
            return rhs, 1
        case ir.Binary(op="-", lhs=lhs, rhs=rhs) if rhs == time and fixed(lhs):
            return lhs, -1
        case ir.Binary(op="+", lhs=lhs, rhs=rhs) if lhs == time and fixed(rhs):
            return ir.Unary("-", rhs), 1
        case ir.Binary(op="+", lhs=lhs, rhs=rhs) if rhs == time and fixed(lhs):
            return ir.Unary("-", lhs), 1
    return None


def _shown(condition: str, tag: dict) -> str:
    """The condition as the modeller wrote it, for the log and the error messages."""
    if tag["kind"] == "initial":
        return "initial()"
    if tag["kind"] == "change":
        return f"change({tag['variable']})"
    if tag["kind"] == "sample":
        from modelica.lang.unparse import unparse_expr  # noqa: PLC0415
        return f"sample({unparse_expr(tag['start'])}, {unparse_expr(tag['interval'])})"
    return condition


def _version() -> str:
    import modelica  # noqa: PLC0415
    return modelica.__version__


def _assert_ranges(system, env, params) -> dict:
    """``assert(p > c, ...)`` on a parameter (through the chain of parameter aliases) as
    that parameter's exclusive lower bound: what Modelica's min cannot say."""
    from modelica.ir import nodes as ir  # noqa: PLC0415
    alias = {}
    for v in params:
        if isinstance(v.binding, ir.Ref):
            alias[v.name] = v.binding.name
    def root(name):
        seen = set()
        while name in alias and name not in seen:
            seen.add(name)
            name = alias[name]
        return name
    out: dict[str, dict] = {}
    for a in system.asserts:
        c = a.condition
        if not (isinstance(c, ir.Binary) and c.op in ("<", "<=", ">", ">=")):
            continue
        if isinstance(c.lhs, ir.Ref) and isinstance(c.rhs, (ir.RealLiteral, ir.IntLiteral)):
            name, op, lit = root(c.lhs.name), c.op, float(c.rhs.value)
        elif isinstance(c.rhs, ir.Ref) and isinstance(c.lhs, (ir.RealLiteral, ir.IntLiteral)):
            name, lit = root(c.rhs.name), float(c.lhs.value)
            op = {"<": ">", "<=": ">=", ">": "<", ">=": "<="}[c.op]
        else:
            continue
        r = out.setdefault(name, {})
        if op in (">", ">="):
            if r.get("min") is None or lit >= r["min"]:
                r["min"], r["min_exclusive"] = lit, op == ">" or (r.get("min") == lit and r.get("min_exclusive", False))
        else:
            if r.get("max") is None or lit <= r["max"]:
                r["max"], r["max_exclusive"] = lit, op == "<"
    return out


def _configurations(event_list, emitter) -> list | None:
    """Discrete configurations of an event model to check affinity in: every latch 0 and 1,
    and random ones with the discrete variables at random values."""
    if not event_list:
        return None
    latches = [e["latch"] for e in event_list["list"] if e["latch"] is not None]
    slots = [dv["slot"] for dv in event_list["discrete"]]
    rng = random.Random(7)
    configs = [dict.fromkeys(latches, 0.0), dict.fromkeys(latches, 1.0)]
    for _ in range(6):
        c = {k: float(rng.random() < 0.5) for k in latches}
        c.update({k: rng.uniform(-3.0, 3.0) for k in slots})
        configs.append(c)
    return configs


def _affinity(system, params, env, gap, inputs, configs=None) -> dict:
    """Is the right-hand side affine in (state, input) in each mode?  Checked numerically.

    ``f(a z1 + (1 - a) z2) = a f(z1) + (1 - a) f(z2)`` at random points (with the inputs
    among the interpolated variables), in each latch value, at the default parameters and
    at parameters scaled by random factors in [0.5, 2]: exact for an affine right-hand side
    up to rounding, far off otherwise.  The FMU's exact-flow integrator needs it.
    """
    import numpy as np  # noqa: PLC0415
    from modelica.sim.kernel import build  # noqa: PLC0415
    kernel = build(system)
    nx = len(system.states)
    rng = random.Random(12)
    worst = drift = 0.0
    slots = [k for k, v in enumerate(params) if v.name in inputs]
    base = np.array([env[v.name] for v in params], dtype=float)
    nw = kernel.observed + 64
    latches = [None] if gap is None else [0.0, 1.0]
    if configs is not None:
        latches = configs
    for trial in range(6):
        p = base.copy()
        if trial >= 3:
            for k, v in enumerate(params):
                if v.name not in inputs and p[k] != 0:
                    p[k] *= rng.uniform(0.5, 2.0)
        # dependent parameters follow the scaled independent ones through the kernel's own
        # parameter function when it has one
        try:
            p = np.asarray(kernel.parameters(p), dtype=float)
        except Exception:  # noqa: BLE001
            pass
        for latch in latches:
            def f(z, u, t=0.0):
                q = p.copy()
                for s, val in zip(slots, u):
                    q[s] = val
                w = np.zeros(nw)
                if isinstance(latch, dict):
                    for slot, val in latch.items():
                        w[slot] = val
                elif latch is not None:
                    w[gap["latch"]] = latch
                dy = np.zeros(nx)
                out = kernel.rhs(t, np.asarray(z, dtype=float), q, w, dy)
                return np.asarray(dy if out is None else out, dtype=float)
            for _ in range(4):
                z1 = np.array([rng.uniform(-1, 1) * 10 ** rng.uniform(-3, 0) for _ in range(nx)])
                z2 = np.array([rng.uniform(-1, 1) * 10 ** rng.uniform(-3, 0) for _ in range(nx)])
                u1 = [rng.uniform(-20, 20) for _ in slots]
                u2 = [rng.uniform(-20, 20) for _ in slots]
                a = rng.uniform(0.2, 0.8)
                mid = f(a * z1 + (1 - a) * z2, [a * x + (1 - a) * y for x, y in zip(u1, u2)])
                lin = a * f(z1, u1) + (1 - a) * f(z2, u2)
                scale = max(1.0, float(np.max(np.abs(lin))), float(np.max(np.abs(mid))))
                worst = max(worst, float(np.max(np.abs(mid - lin))) / scale)
                later = f(z1, u1, t=rng.uniform(0.01, 10.0))
                now = f(z1, u1)
                drift = max(drift, float(np.max(np.abs(later - now))) / max(1.0, float(np.max(np.abs(now)))))
    return {"affine": bool(worst < 1e-9), "defect": worst,
            "time_invariant": bool(drift == 0.0), "drift": drift}


def _clean(text: str) -> str:
    return re.sub(r"\s+at\s+" + re.escape(MERGED) + r":\d+(?::\d+)?", "", text).strip()


def main(argv=None) -> int:
    """Print the JSON description of one model (or ``{"error": ...}``).

    Parameters
    ----------
    argv : list of str, optional
        ``--package DIR --model NAME``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0, or 2 when the model is refused.
    """
    ap = argparse.ArgumentParser()
    ap.add_argument("--package", required=True, type=Path)
    ap.add_argument("--model", required=True)
    args = ap.parse_args(argv)
    root = args.package.resolve()
    merged = None
    try:
        merged = Merged(root)
        doc = translate(root, args.model)
    except Refused as exc:
        file, line = merged.where(exc.line) if merged else ("", 0)
        json.dump({"error": {"message": str(exc), "construct": exc.construct,
                             "file": file, "line": line}}, sys.stdout)
        return 2
    except RecursionError:
        json.dump({"error": {"message": "the front end recursed too deeply", "construct": "model",
                             "file": str(root), "line": 0}}, sys.stdout)
        return 2
    json.dump(doc, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
