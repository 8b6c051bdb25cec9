"""config.h, model.c and FMI2.xml for the shared FMI layer of fmus/src, from the front end's JSON.

Nothing here is written per model.  The model is plugged into the interface of
``fmus/include/fmu_model.h`` (the one the reference FMUs use): ``ModelData`` holds the
front end's arrays -- parameters ``p`` (inputs among them), states ``y``, derivatives
``dy``, observed variables ``obs`` and the workspace ``w`` -- and every FMU variable is an
offset into one of them.  The generated ``rhs``/``observe`` of ``modelica.sim.cgen`` do the
work; the mode of the shared layer (free / contact) is the latch of the model's one
switching relation, the contact gap its event indicator, the travel limit its
``when abs(s) >= L then terminate()``.  A model with when-clauses, several relations or a
relation of its inputs takes the generic event path instead (``c/fmu_events.h``): every
relation and when-condition an event indicator, the discrete state in ``ModelData``, the
event iteration of ``c/event_core.c`` on the front end's ``transition``.

Co-Simulation: where the right-hand side is affine in (state, input) per mode (the front
end checks it numerically: ``affine`` in the JSON) the shared integrator ``fmus/src/flow.c``
extracts the affine system of each mode by evaluating ``derivatives`` at unit vectors and
integrates it exactly, as in the reference FMUs; otherwise ``c/rk_flow.c`` (adaptive
Dormand-Prince 5(4) with located events) takes its place behind the same two functions.
On the event path the same choice: ``c/event_exact.c`` (exact flow per discrete
configuration) or ``c/event_flow.c`` (adaptive), both locating every event inside a step.
"""

from __future__ import annotations

import re
import uuid
from xml.sax.saxutils import escape

from ...errors import ModelicaExportError

__all__ = ["generate", "base_units"]

# SI units as base-unit exponents (kg, m, s, A, K, mol, cd, rad)
_SI = {
    "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "A": {"A": 1}, "K": {"K": 1},
    "mol": {"mol": 1}, "cd": {"cd": 1}, "rad": {"rad": 1},
    "g": {"kg": 1},  # factor 1e-3 handled below
    "N": {"kg": 1, "m": 1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3}, "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1}, "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
}
_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def base_units(unit: str) -> dict | None:
    """Base-unit exponents and factor of a Modelica unit string, None if unknown.

    Parameters
    ----------
    unit : str
        E.g. ``"N.s/m"``, ``"m/s2"``.

    Returns
    -------
    dict or None
        ``{"exps": {"kg": 1, "s": -1}, "factor": 1.0}``.
    """
    if not unit:
        return None
    num, _, den = unit.partition("/")
    den = den.strip("()")
    exps: dict[str, int] = {}
    factor = 1.0
    for part, sign in ((num, 1), (den, -1)):
        if not part or part == "1":
            continue
        for factor_text in part.split("."):
            m = re.fullmatch(r"([A-Za-z]+)(-?\d+)?", factor_text)
            if not m or m.group(1) not in _SI:
                return None
            power = sign * int(m.group(2) or 1)
            if m.group(1) == "g":
                factor *= 1e-3 ** power
            for b, e in _SI[m.group(1)].items():
                exps[b] = exps.get(b, 0) + e * power
    return {"exps": {b: e for b, e in exps.items() if e}, "factor": factor}


def _c_double(x: float) -> str:
    if x == float("inf"):
        return "INFINITY"
    if x == float("-inf"):
        return "-INFINITY"
    return repr(float(x))


def _xml_number(x: float) -> str:
    return repr(float(x)).replace("inf", "INF")


def generate(doc: dict, integrator: str = "auto", fmi_version: int = 2) -> dict:
    """The sources of one FMU from the front end's description.

    Parameters
    ----------
    doc : dict
        JSON of ``_driver.py``.
    integrator : {"auto", "exact", "rk"}
        Co-Simulation integrator: ``"exact"`` the exact flow per mode of fmus/src/flow.c
        (piecewise-affine models only), ``"rk"`` the adaptive Dormand-Prince integrator with
        located events of ``c/rk_flow.c``; ``"auto"`` exact where the model is piecewise
        affine, else rk.  A model with events (when-clauses, several relations, a relation
        of its inputs) takes the same choice on its event path: ``c/event_exact.c`` (exact
        flow per discrete configuration) or ``c/event_flow.c`` (adaptive).
    fmi_version : {2, 3}
        FMI 2.0 or FMI 3.0 (then also ``buildDescription.xml``); both ME + CS.

    Returns
    -------
    dict
        ``{"config.h": str, "model.c": str, "modelDescription.xml": str,
        "identifier": str, "variables": list, "sources": tuple of the shared C files,
        "integrator": "exact", "rk", "events-exact" or "events-rk"}``.

    Raises
    ------
    ModelicaExportError
        ``integrator="exact"`` on a model that is not piecewise affine in (state, input);
        a model that depends on time explicitly, or has no state.
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}; expected 2 or 3")
    use = _integrator(doc, integrator)
    name, events = doc["name"], doc.get("events")
    params, states = doc["params"], doc["states"]
    inputs = [p for p in params if p["kind"] == "input"]
    rows, nz = _rows(doc)
    body = _model_c(doc, rows, params, states, inputs, doc["gap"], doc["travel"], events)
    token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "fmu_switch:" + name + body)) + "}"
    sources, headers = _sources(use, events, fmi_version)
    out = {"config.h": _config_h(doc, token, nz, len(inputs)), "model.c": body, "identifier": name,
           "variables": rows, "sources": sources, "headers": headers, "integrator": use,
           "fmi_version": fmi_version}
    if fmi_version == 2:
        out["modelDescription.xml"] = _xml(doc, rows, token, name, sources, nz)
    else:
        out["modelDescription.xml"] = _xml3(doc, rows, token, name)
        out["buildDescription.xml"] = _build3(name, sources)
    return out


def _integrator(doc: dict, integrator: str) -> str:
    """The Co-Simulation integrator a model gets (see :func:`generate`), or a refusal."""
    name = doc["name"]
    where = {"file": doc.get("file", ""), "line": doc.get("line", 0)}
    if not re.fullmatch(r"[A-Za-z_]\w*", name):
        raise ModelicaExportError(f"model name {name!r} is not a C identifier", construct="name")
    if not doc["states"]:
        raise ModelicaExportError(f"{doc['qualified']} has no continuous state; the exact-flow "
                                  "back end needs at least one", construct="states", **where)
    aff = doc["affine"]
    if not aff["affine"] and integrator == "exact":
        raise ModelicaExportError(
            f"{doc['qualified']} is not piecewise affine in (state, input) (relative defect "
            f"{aff['defect']:.3g} of f(a z1 + (1-a) z2) against a f(z1) + (1-a) f(z2)); the "
            "exact-flow Co-Simulation back end needs an affine right-hand side per mode",
            construct="nonlinear right-hand side", **where)
    if integrator not in ("auto", "exact", "rk"):
        raise ValueError(f"integrator = {integrator!r}; expected 'auto', 'exact' or 'rk'")
    if not aff.get("time_invariant", True):
        raise ModelicaExportError(
            f"{doc['qualified']} depends on time explicitly (its right-hand side changes by "
            f"{aff['drift']:.3g} relative between t = 0 and a later t at the same state); the "
            "exact-flow back end needs a time-invariant plant: make the time-varying signal an input",
            construct="time-varying right-hand side", **where)
    use = "exact" if (integrator == "exact" or (integrator == "auto" and aff["affine"])) else "rk"
    # the generic event path: exact flow per discrete configuration, or adaptive
    return ("events-" + use) if doc.get("events") else use


def _sources(use: str, events, fmi_version: int) -> tuple[tuple, tuple]:
    """The shared C an FMU compiles, and the headers it needs beside fmus/include's: the FMI
    layer with the model's event hooks (fmu_model.h): one contact relation
    (fmus/src/contact_events.c) or the generic event path (c/event_core.c); the integrator;
    the exact flows' matrix exponential (fmus/src/expm.c)."""
    flow_source = {"exact": "flow.c", "rk": "rk_flow.c", "events-exact": "event_exact.c",
                   "events-rk": "event_flow.c"}[use]
    hooks = "event_core.c" if events else "contact_events.c"
    expm = ("expm.c",) if use in ("exact", "events-exact") else ()
    sources = ("fmu_core.c", hooks, flow_source, *expm, f"fmi{fmi_version}Functions.c")
    headers = ("not_finite.h",) + (("fmu_events.h",) if events else ())
    if use in ("rk", "events-rk"):
        headers += ("dopri5.h",)          # the adaptive integrators' tableau
    return sources, headers


def _rows(doc: dict) -> tuple[list, int]:
    """The FMU variables (name, causality, variability, kind, ModelData offset, ...) in
    value-reference order, and the number of event indicators."""
    events = doc.get("events")
    rows: list[dict] = [{"name": "time", "causality": "independent", "variability": "continuous",
                         "kind": "VarIndependent", "offset": "0", "unit": "s",
                         "description": "Simulation time"}]
    rows += _model_rows(doc)
    rows += _state_rows(doc, rows)
    indicators = _indicator_names(doc)
    for k, (iname, text) in enumerate(indicators):
        rows.append({"name": iname, "causality": "local", "variability": "continuous",
                     "kind": "VarLocal", "offset": f"offsetof(ModelData, ind[{k}])", "unit": "",
                     "description": text, "indicator": True})
    names = [r["name"] for r in rows]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ModelicaExportError(f"{doc['qualified']}: variable names {dup} occur twice",
                                  construct="names")
    return rows, (len(events["list"]) + 2 if events else 3)


def _model_rows(doc: dict) -> list:
    """The model's variables, then its inputs and parameters."""
    rows = []
    discrete = {dv["name"]: dv for dv in (doc.get("events") or {}).get("discrete", ())}
    for v in doc["variables"]:
        row = {**v, "variability": v.get("variability", "continuous"),
               "kind": "VarOutput" if v["causality"] == "output" else "VarLocal",
               "offset": f"offsetof(ModelData, obs[{v['obs']}])", "initial": "calculated"}
        dv = discrete.get(v["name"])
        if dv is not None:
            # a discrete variable (an Integer one as a Real: the FMI layer has Reals only)
            if dv["type"] != "Real":
                row["description"] = (row.get("description") or v["name"]) + f" ({dv['type']} in the model)"
            if dv["start_literal"]:
                row["initial"], row["start"] = "exact", dv["start_value"]
        rows.append(row)
    for p in doc["params"]:
        if p["kind"] == "input":
            rows.append({**p, "causality": "input", "variability": "continuous", "kind": "VarInput",
                         "offset": f"offsetof(ModelData, p[{p['slot']}])", "start": p["value"]})
        elif p["kind"] == "parameter":
            rows.append({**p, "causality": "parameter", "variability": "fixed", "kind": "VarParameter",
                         "offset": f"offsetof(ModelData, p[{p['slot']}])", "start": p["value"]})
        elif p["top"]:
            rows.append({**p, "causality": "calculatedParameter", "variability": "fixed",
                         "kind": "VarLocal", "offset": f"offsetof(ModelData, p[{p['slot']}])",
                         "initial": "calculated"})
    return rows


def _state_rows(doc: dict, before: list) -> list:
    """The states that are not top-level variables already, then every state's derivative
    (with the index of its state: FMI 2's ``derivative`` attribute)."""
    rows = []
    states = doc["states"]
    state_rows = {}
    top_rows = {r["name"]: i for i, r in enumerate(before)}
    for k, s in enumerate(states):
        if s["name"] in top_rows:       # a top-level state: its own row (read via observe)
            state_rows[s["name"]] = top_rows[s["name"]]
            continue
        state_rows[s["name"]] = len(before) + len(rows)
        rows.append({**s, "causality": "local", "variability": "continuous", "kind": "VarLocal",
                     "offset": f"offsetof(ModelData, y[{k}])", "initial": "calculated"})
    for k, s in enumerate(states):
        rows.append({"name": f"der({s['name']})", "causality": "local", "variability": "continuous",
                     "kind": "VarLocal", "offset": f"offsetof(ModelData, dy[{k}])",
                     "unit": "", "description": f"time derivative of {s['name']}",
                     "derivative": state_rows[s["name"]] + 1, "initial": "calculated"})
    return rows


def _indicator_names(doc: dict) -> list:
    """The event indicators as (variable name, description)."""
    events, gap = doc.get("events"), doc["gap"]
    if not events:
        cond = gap["condition"] if gap else "none"
        return [("_event_gap", f"event indicator 1 of 3: the switching relation {cond}, > 0 while true"),
                ("_limit_margin_up", "event indicator 2 of 3: travel limit minus travel"),
                ("_limit_margin_down", "event indicator 3 of 3: travel limit plus travel")]
    ev = events["list"]
    nz = len(ev) + 2
    return ([(f"_event_{k}", f"event indicator {k + 1} of {nz}: the "
              f"{'relation' if e['kind'] == 'relation' else 'when-condition'} "
              f"{e['condition']}, > 0 while true") for k, e in enumerate(ev)]
            + [("_limit_margin_up", f"event indicator {nz - 1} of {nz}: travel limit minus travel"),
               ("_limit_margin_down", f"event indicator {nz} of {nz}: travel limit plus travel")])


def _config_h(doc: dict, token: str, nz: int, nu: int) -> str:
    """config.h: the sizes, the state nominals and ModelData of fmu_model.h."""
    name, events, states = doc["name"], doc.get("events"), doc["states"]
    nominals = ", ".join(_c_double(s["nominal"] or 1.0) for s in states)
    return f"""/* {name}: generated by fmu_switch.modelica.exporter from {doc['qualified']}
 * ({doc['frontend']}).  Do not edit: re-export the Modelica model. */
#ifndef CONFIG_H
#define CONFIG_H

#define MODEL_IDENTIFIER_STRING "{name}"
#define INSTANTIATION_TOKEN "{token}"

#define NX {len(states)}  /* continuous states */
{_nz_define(events, nz)}
#define NU {max(nu, 1)}  /* inputs{' (none: one dummy)' if nu == 0 else ''} */
#define NP {len(doc["params"])}  /* parameters of the generated code (inputs among them) */
#define NOBS {doc["nobs"]}  /* observed variables */
#define NW {doc["nw"]}  /* workspace: observed slots, latches */

#define STATE_NOMINALS {{{nominals}}}

typedef enum {{ vr_time = 0 }} ValueReference;

typedef struct {{
    double p[NP];
    double y[NX];
    double dy[NX];
    double obs[NOBS];
    double w[NW];
    double ind[NZ];   /* the event indicators as variables (FMI 3 declares them) */
{_event_fields(events)}    double u_dummy;
}} ModelData;

#endif
"""


def _event_summary(events) -> str:
    kinds = [e["kind"] for e in events["list"]]
    return (f"{kinds.count('relation')} switching relation(s) and {kinds.count('when')} "
            "when-branch(es)")


def _nz_define(events, nz) -> str:
    if not events:
        return "#define NZ 3  /* event indicators: the contact gap, then the travel limit margins */"
    ne = len(events["list"])
    return (f"#define NE {ne}  /* model events: {_event_summary(events)} */\n"
            f"#define NZ {nz}  /* event indicators: the model's events, then the travel limit margins */")


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ") + '"'


def _not_finite_c(doc) -> str:
    """describeNotFinite of c/not_finite.h: the front end's origins of each value, in the
    order the model computes them."""
    found = doc.get("origins") or {}
    origins = [o for o in found.get("values", ()) if o["obs"] < doc["nobs"]]
    names = found.get("names") or []
    if not origins:
        return """
int describeNotFinite(const ModelData *d, int mode, const double z[NX], const double u[NU],
                      char *msg, size_t size) {
    (void)d; (void)mode; (void)z; (void)u; (void)msg; (void)size;
    return 0;
}"""
    width = max(1, max(len(o["reads"]) for o in origins))
    where = ",\n    ".join(
        _c_string(f"{o['file']}:{o['line']}: `{o['equation']}`" if o["equation"] else f"{o['file']}:{o['line']}")
        for o in origins)
    reads = ",\n    ".join("{" + ", ".join(str(r) for r in (o["reads"] + [-1] * width)[:width]) + "}"
                          for o in origins)
    return f"""
/* ---- the error of a value not a number inside its branch (not_finite.h) ---- */
#define NORIGIN {len(origins)}
static const int originObs[NORIGIN] = {{{", ".join(str(o["obs"]) for o in origins)}}};
static const char *const originName[NORIGIN] = {{{", ".join(_c_string(o["name"]) for o in origins)}}};
static const char *const originWhere[NORIGIN] = {{
    {where}}};
static const int originReads[NORIGIN][{width}] = {{
    {reads}}};
static const char *const observedName[NOBS] = {{{", ".join(_c_string(n) for n in names)}}};

int describeNotFinite(const ModelData *d, int mode, const double z[NX], const double u[NU],
                      char *msg, size_t size) {{
    double p[NP], w[NW], obs[NOBS];
    int k, j;
    operatingPoint(d, mode, u, p, w);
    observe(0.0, z, p, w, obs);
    for (k = 0; k < NORIGIN; k++) {{
        size_t n;
        if (isfinite(obs[originObs[k]])) continue;
        n = (size_t)snprintf(msg, size, "%s = %g, computed at %s", originName[k],
                             obs[originObs[k]], originWhere[k]);
        for (j = 0; j < {width} && originReads[k][j] >= 0 && n < size; j++)
            n += (size_t)snprintf(msg + n, size - n, "%s %s = %.17g", j ? "," : ", where",
                                  observedName[originReads[k][j]], obs[originReads[k][j]]);
        return 1;
    }}
    return 0;
}}"""


def _past_event_values(gap) -> str:
    """calculateValues of a one-relation model: a state past the crossing (a Model
    Exchange master's trial), where the latched branch is not a number, is given the
    values of the mode that holds there, as contact_events.c's getDerivatives does."""
    if not gap:
        return "    (void)allFinite;"
    return f"""    if (!allFinite(d->obs, NOBS) && (contactGap(d->y) > 0) != (mode == MODE_CONTACT)) {{
        d->w[{gap['latch']}] = mode == MODE_CONTACT ? 0.0 : 1.0;
        observe(0.0, d->y, d->p, d->w, d->obs);
    }}"""


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /")


#: eventTiming of fmu_events.h, by the front end's ``timing``
_TIMING = {"state": 0, "time": 1, "sample": 2, "initial": 3, "change": 4}


def _event_fields(events) -> str:
    if not events:
        return ""
    return ("    double cpre[NE];  /* each when-condition at the last event (1 true, 0 false) */\n"
            "    double cmem[NE];  /* change(v): the value of v when last looked at */\n"
            "    double tStart;    /* the start time: sample() instants up to it are initialization's */\n"
            "    double tLast;     /* the time of the last event pass or step end */\n"
            "    double initialized, passes, moved;  /* event iteration bookkeeping */\n"
            "    double dtLast;    /* the integrator's last step (CS), restored with the FMU state */\n")


def _event_c(doc, events) -> str:
    """The event hooks of fmu_events.h: indicators, transitions, discrete initialization."""
    ev = events["list"]
    latch = ", ".join(str(e["latch"]) if e["latch"] is not None else "-1" for e in ev)
    group = ", ".join(str(e.get("group", -1)) for e in ev)
    conds = ", ".join('"' + e["condition"].replace("\\", "\\\\").replace('"', '\\"') + '"' for e in ev)
    starts = "\n".join(f"    d->w[{dv['slot']}] = {dv['start']};  /* {dv['name']} */"
                       for dv in events["discrete"])
    timing = ", ".join(str(_TIMING[e.get("timing", "state")]) for e in ev)
    direction = ", ".join(str(e.get("direction", 0)) for e in ev)
    watched = ", ".join(str(e.get("slot", -1)) for e in ev)
    at = "\n".join(f"    T[{k}] = {e['at']};  /* {_c_comment(e['condition'])} */" if "at" in e
                   else f"    T[{k}] = INFINITY;" for k, e in enumerate(ev))
    samples = "\n".join(
        f"    firstSample(d, {e['count']}, {e['next']}, {e['start']}, {e['interval']});"
        f"  /* {_c_comment(e['condition'])} */" for e in ev if e.get("timing") == "sample")
    return f"""
/* ---- the generic event path (fmu_events.h) ---- */

const int eventLatch[NE] = {{{latch}}};
const int eventGroup[NE] = {{{group}}};
const char *const eventCondition[NE] = {{{conds}}};
const int eventTiming[NE] = {{{timing}}};
const int eventDirection[NE] = {{{direction}}};
const int eventWatched[NE] = {{{watched}}};

/* the instants of the time events from the parameters p (dependents computed) and the
   workspace w, INFINITY for the other events */
static void eventTimes(const double *p, const double *w, double T[NE]) {{
    (void)p; (void)w;
{at}
}}

void modelEventTimes(const ModelData *d, double T[NE]) {{
    double p[NP];
    memcpy(p, d->p, sizeof(p));
    dependents(p);
    eventTimes(p, d->w, T);
}}

void modelIndicators(const ModelData *d, double t, const double z[NX], double g[NE]) {{
    double p[NP], w[NW], T[NE];
    memcpy(p, d->p, sizeof(p));
    memcpy(w, d->w, sizeof(w));
    dependents(p);
    indicators(t, z, p, w, g);
    eventTimes(p, w, T);
    timedIndicators(d, t, T, g);
}}

void modelTransition(const ModelData *d, int k, double t, const double z[NX], double w[NW],
                     double out[NX]) {{
    double p[NP];
    memcpy(p, d->p, sizeof(p));
    dependents(p);
    transition(k, t, z, p, w, out);
}}

void initialDiscrete(ModelData *d) {{
    double *p = d->p, g[NE];
    int k, round;
    dependents(p);
{starts if starts else "    (void)p;"}
{samples}
    for (k = 0; k < NE; k++)
        if (eventWatched[k] >= 0) d->cmem[k] = d->w[eventWatched[k]];
    /* twice: an indicator may read a latched quantity */
    for (round = 0; round < 2; round++) {{
        modelIndicators(d, d->tStart, d->y, g);
        for (k = 0; k < NE; k++) {{
            if (eventLatch[k] >= 0) d->w[eventLatch[k]] = g[k] > 0 ? 1.0 : 0.0;
            else d->cpre[k] = g[k] > 0 ? 1.0 : 0.0;
        }}
    }}
}}
"""


def _model_c(doc, rows, params, states, inputs, gap, travel, events=None) -> str:
    code = doc["code"]
    # the generated unit's functions become private to model.c
    code = re.sub(r"^void (\w+)\(", r"static void \1(", code, flags=re.MULTILINE)
    table = []
    for vr, r in enumerate(rows):
        lo = r.get("min")
        hi = r.get("max")
        table.append(
            f'    {{{vr}, "{r["name"]}", {r["kind"]}, {r["offset"]}, '
            f'{_c_double(lo if lo is not None else float("-inf"))}, '
            f'{_c_double(hi if hi is not None else float("inf"))}, '
            f'{"true" if r.get("min_exclusive") else "false"}, '
            f'{"true" if r.get("max_exclusive") else "false"}}},')
    deps = [f"    p[{p['slot']}] = {p['expr']};" for p in params if p["kind"] == "dependent"]
    starts = "\n".join(f"    p[{p['slot']}] = {_c_double(p['value'])};" for p in params if p["kind"] != "dependent")
    init = "\n".join(f"    z[{k}] = {s['start']};" for k, s in enumerate(states))
    set_u = "\n".join(f"    p[{p['slot']}] = u[{k}];" for k, p in enumerate(inputs))
    get_u = "\n".join(f"    u[{k}] = d->p[{p['slot']}];" for k, p in enumerate(inputs)) or "    u[0] = d->u_dummy;"
    latch = f"    w[{gap['latch']}] = mode == MODE_CONTACT ? 1.0 : 0.0;" if gap else "    (void)mode;"
    dlatch = f"    d->w[{gap['latch']}] = mode == MODE_CONTACT ? 1.0 : 0.0;" if gap else "    (void)mode;"
    gap_expr = gap["expr"] if gap else "-1.0"
    travel_expr = travel["expr"] if travel else "0.0"
    limit_expr = travel["limit"] if travel else "1e300"
    uses_z = "" if (gap and "z[" in gap_expr) else "    (void)z;\n"
    if events:
        # the shared layer's contact mode is not used: every event is in fmu_events.h
        latch = dlatch = "    (void)mode;"
        calc = """    (void)mode;
    dependents(d->p);
    if (!(d->initialized > 0.5)) initialDiscrete(d);   /* until initialization ends */
    rhs(0.0, d->y, d->p, d->w, d->dy);
    observe(0.0, d->y, d->p, d->w, d->obs);
    if (!allFinite(d->obs, NOBS)) {
        /* as getDerivatives (event_core.c): a state past a relation's crossing (a Model
           Exchange master's, before it locates the event), where the latched branch is
           not a number: the values of the branches that hold there */
        double w[NW];
        latchesAt(d, d->tLast, d->y, w);
        observe(0.0, d->y, d->p, w, d->obs);
    }
    modelIndicators(d, d->tLast, d->y, d->ind);
    d->ind[NE] = travelLimit(d) - travel(d->y);
    d->ind[NE + 1] = travelLimit(d) + travel(d->y);"""
    else:
        calc = f"""    dependents(d->p);
{dlatch}
    rhs(0.0, d->y, d->p, d->w, d->dy);
    observe(0.0, d->y, d->p, d->w, d->obs);
{_past_event_values(gap)}
    d->ind[0] = contactGap(d->y);
    d->ind[1] = travelLimit(d) - travel(d->y);
    d->ind[2] = travelLimit(d) + travel(d->y);"""
    uses_zt = "" if (travel and "z[" in travel_expr) else "    (void)z;\n"
    n = len(rows)
    return f"""/* {doc['name']}: generated by fmu_switch.modelica.exporter from {doc['qualified']}
 * ({doc['frontend']}).  Do not edit: re-export the Modelica model.
 *
 * The model behind the interface of fmu_model.h: the generated rhs/observe below (from
 * modelica.sim.cgen) evaluate it on the arrays of ModelData; the mode of the shared layer
 * is the latch of the switching relation {escape(gap['condition']) if gap else '(none)'}.
 */
#include <math.h>
#include <string.h>
#include <stdio.h>
#include "fmu_model.h"
#include "not_finite.h"
{'#include "fmu_events.h"' + chr(10) if events else ""}
/* ---- generated by modelica.sim.cgen ---- */
{code}
/* ---- the interface of fmu_model.h ---- */

const VariableInfo modelVariables[] = {{
{chr(10).join(table)}
}};
const size_t nModelVariables = {n};

static int allFinite(const double *a, int n) {{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}}

/* dependent parameters from the independent ones, in dependency order */
static void dependents(double *p) {{
{chr(10).join(deps) if deps else "    (void)p;"}
}}

void setStartValues(ModelData *d) {{
    double *p = d->p, z[NX];
    memset(d, 0, sizeof(*d));
{starts}
    dependents(p);
    initialStates(d, z);
    setStates(d, z);
}}

void initialStates(const ModelData *d, double z[NX]) {{
    double p[NP];
    memcpy(p, d->p, sizeof(p));
    dependents(p);
{init}
}}

void getStates(const ModelData *d, double z[NX]) {{ memcpy(z, d->y, sizeof(d->y)); }}
void setStates(ModelData *d, const double z[NX]) {{ memcpy(d->y, z, sizeof(d->y)); }}

void getInputs(const ModelData *d, double u[NU]) {{
{get_u}
}}

double contactGap(const double z[NX]) {{
{uses_z}    return {gap_expr};
}}

double travel(const double z[NX]) {{
{uses_zt}    return {travel_expr};
}}

double travelLimit(const ModelData *d) {{
    double p[NP];
    memcpy(p, d->p, sizeof(p));
    dependents(p);
    return {limit_expr};
}}

/* the parameter array with the inputs u in it, and the workspace in the given mode */
static void operatingPoint(const ModelData *d, int mode, const double u[NU], double p[NP],
                           double w[NW]) {{
    memcpy(p, d->p, sizeof(double) * NP);
    memcpy(w, d->w, sizeof(double) * NW);
{set_u if set_u else "    (void)u;"}
    dependents(p);
{latch}
}}

void derivatives(const ModelData *d, int mode, const double z[NX], const double u[NU],
                 double dz[NX]) {{
    double p[NP], w[NW];
    operatingPoint(d, mode, u, p, w);
    rhs(0.0, z, p, w, dz);
}}

void calculateValues(ModelData *d, int mode) {{
{calc}
}}
{_not_finite_c(doc)}
{_event_c(doc, events) if events else ""}"""



#: the log categories of every exported FMU (the shared FMI layer's), FMI 2 and 3 alike
_LOG_CATEGORIES = """  <LogCategories>
    <Category name="logEvents" description="Mode changes of the switching relation, with time; the travel limit reached"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Discarded steps: the travel limit reached"/>
    <Category name="logStatusError" description="Errors: refused calls and arguments, with the offending value"/>
  </LogCategories>"""

def _unit_definitions(rows) -> str:
    """<UnitDefinitions> entries, each unit with its SI base-unit exponents where known."""
    out = []
    for u in sorted({r["unit"] for r in rows if r.get("unit")}):
        b = base_units(u)
        if b is None:
            out.append(f'    <Unit name="{escape(u)}"/>')
            continue
        attrs = " ".join(f'{k}="{b["exps"][k]}"' for k in _ORDER if k in b["exps"])
        if b["factor"] != 1.0:
            attrs += f' factor="{b["factor"]!r}"'
        out.append(f'    <Unit name="{escape(u)}"><BaseUnit {attrs}/></Unit>')
    return "\n".join(out)


_Q = {chr(34): "&quot;"}


def _attributes(vr: int, r: dict) -> tuple[list, list]:
    """One variable's attributes, for both FMI versions: those of the variable element and
    those of its type (FMI 2 puts them on <Real>, FMI 3 on <Float64> itself).  The
    derivative is left out: FMI 2 names it by index, FMI 3 by value reference."""
    own = [f'name="{escape(r["name"], _Q)}"', f'valueReference="{vr}"',
           f'causality="{r["causality"]}"', f'variability="{r["variability"]}"']
    if r.get("initial"):
        own.append(f'initial="{r["initial"]}"')
    typed = []
    if r.get("unit"):
        typed.append(f'unit="{escape(r["unit"])}"')
    if r.get("start") is not None and (r["causality"] in ("parameter", "input")
                                       or r.get("initial") == "exact"):
        typed.append(f'start="{_xml_number(r["start"])}"')
    if r.get("min") is not None and r["causality"] != "independent":
        typed.append(f'min="{_xml_number(r["min"])}"')
    if r.get("max") is not None and r["causality"] != "independent":
        typed.append(f'max="{_xml_number(r["max"])}"')
    if r.get("nominal"):
        typed.append(f'nominal="{_xml_number(r["nominal"])}"')
    return own, typed


def _structure(rows, fmi_version: int) -> tuple[list, list, list]:
    """Value references (0-based) of the outputs, the state derivatives and the initial
    unknowns; the event indicators (FMI 3 variables) are not initial unknowns."""
    outputs = [vr for vr, r in enumerate(rows) if r["causality"] == "output"]
    ders = [vr for vr, r in enumerate(rows) if r.get("derivative")]
    states = {r["derivative"] - 1 for r in rows if r.get("derivative")}
    initial = sorted(vr for vr, r in enumerate(rows)
                     if r.get("initial") in ("calculated", "approx") and not r.get("indicator")
                     and (r["causality"] in ("output", "calculatedParameter") or r.get("derivative")
                          or vr in states
                          or (fmi_version == 2 and r["offset"].startswith("offsetof(ModelData, y["))))
    return outputs, ders, initial


def _xml(doc, rows, token, name, shared, nz=3) -> str:
    """FMI 2.0 modelDescription.xml: <ScalarVariable> with <Real>, 1-based indices."""
    sources = "\n".join(f'      <File name="{f}"/>' for f in (*shared, "model.c"))
    var_xml = []
    for vr, r in enumerate(rows):
        own, typed = _attributes(vr, r)
        if r.get("description"):
            own.append(f'description="{escape(r["description"], _Q)}"')
        if r.get("derivative"):
            typed.append(f'derivative="{r["derivative"]}"')
        var_xml.append(f'    <!-- index {vr + 1} -->\n    <ScalarVariable {" ".join(own)}>\n'
                       f'      <Real {" ".join(typed)}/>\n    </ScalarVariable>')
    outputs, ders, initial = (
        [vr + 1 for vr in part] for part in _structure(rows, 2))

    def unknowns(idx):
        return "\n".join(f'      <Unknown index="{i}"/>' for i in idx)

    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- generated by fmu_switch.modelica.exporter from {escape(doc['qualified'])} ({escape(doc['frontend'])}) -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{escape(doc['qualified'])}"
  guid="{token}"
  description="{escape(doc['description'], _Q)}"
  generationTool="fmu_switch.modelica.exporter ({escape(doc['frontend'])})"
  variableNamingConvention="structured"
  numberOfEventIndicators="{nz}">

  <ModelExchange modelIdentifier="{name}" canGetAndSetFMUstate="true" canSerializeFMUstate="true">
    <SourceFiles>
{sources}
    </SourceFiles>
  </ModelExchange>

  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false" maxOutputDerivativeOrder="0"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true">
    <SourceFiles>
{sources}
    </SourceFiles>
  </CoSimulation>

  <UnitDefinitions>
{_unit_definitions(rows)}
  </UnitDefinitions>

{_LOG_CATEGORIES}

  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="1e-5"/>

  <ModelVariables>
{chr(10).join(var_xml)}
  </ModelVariables>

  <ModelStructure>
{_section("Outputs", unknowns(outputs))}{_section("Derivatives", unknowns(ders))}{_section("InitialUnknowns", unknowns(initial))}  </ModelStructure>
</fmiModelDescription>
"""


def _section(tag, body) -> str:
    # an empty <Outputs/> list is invalid in FMI 2.0 (a model without outputs omits it)
    return f"    <{tag}>\n{body}\n    </{tag}>\n" if body else ""


def _build3(name, sources) -> str:
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in (*sources, "model.c"))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3.0 build description: all sources and headers are in sources/ -->
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{name}" description="{name}, exported by fmu_switch, C99">
    <SourceFileSet language="C99">
{files}
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def _xml3(doc, rows, token, name) -> str:
    """FMI 3.0 modelDescription.xml: <Float64> variables, value references, event
    indicators among the variables."""
    var_xml = []
    for vr, r in enumerate(rows):
        own, typed = _attributes(vr, r)
        attrs = own + typed
        if r.get("derivative"):
            attrs.append(f'derivative="{r["derivative"] - 1}"')     # FMI 3: a value reference
        if r.get("description"):
            attrs.append(f'description="{escape(r["description"], _Q)}"')
        var_xml.append(f'    <Float64 {" ".join(attrs)}/>')
    outputs, ders, initial = _structure(rows, 3)
    indicators = [vr for vr, r in enumerate(rows) if r.get("indicator")]
    structure = "\n".join(
        [f'    <Output valueReference="{v}"/>' for v in outputs]
        + [f'    <ContinuousStateDerivative valueReference="{v}"/>' for v in ders]
        + [f'    <InitialUnknown valueReference="{v}"/>' for v in initial]
        + [f'    <EventIndicator valueReference="{v}"/>' for v in indicators])
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- generated by fmu_switch.modelica.exporter from {escape(doc['qualified'])} ({escape(doc['frontend'])}) -->
<fmiModelDescription
  fmiVersion="3.0"
  modelName="{escape(doc['qualified'])}"
  instantiationToken="{token}"
  description="{escape(doc['description'], _Q)}"
  generationTool="fmu_switch.modelica.exporter ({escape(doc['frontend'])})"
  variableNamingConvention="structured">
  <ModelExchange modelIdentifier="{name}" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"
    canReturnEarlyAfterIntermediateUpdate="true" hasEventMode="true"
    providesIntermediateUpdate="true" maxOutputDerivativeOrder="0"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions>
{_unit_definitions(rows)}
  </UnitDefinitions>
{_LOG_CATEGORIES}
  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="1e-5"/>
  <ModelVariables>
{chr(10).join(var_xml)}
  </ModelVariables>
  <ModelStructure>
{structure}
  </ModelStructure>
</fmiModelDescription>
"""
