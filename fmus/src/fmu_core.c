/*
 * fmu_core.c -- FMI-version independent part of the reference FMUs:
 * instance life cycle, state machine checks, logging, get/set by value
 * reference with range checks, Model Exchange helpers and the FMU state.
 *
 * Every error message names the function, the variable and the offending
 * value, so a user reading the log knows what to fix.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "fmu_model.h"

/* ------------------------------------------------------------------ logging */

void fmuLog(ModelInstance *comp, Status status, const char *category,
                const char *fmt, ...) {
    char buf[1024];
    va_list args;
    if (!comp || !comp->log) return;
    /* errors and warnings always reach the logger; the rest only on request */
    if (status == OK && !comp->logAll) return;
    va_start(args, fmt);
    vsnprintf(buf, sizeof(buf), fmt, args);
    va_end(args);
    comp->log(comp, status, category, buf);
}

void logEvent(ModelInstance *comp, const char *fmt, ...) {
    char buf[1024];
    va_list args;
    if (!comp || !comp->log || !comp->logEvents) return;
    va_start(args, fmt);
    vsnprintf(buf, sizeof(buf), fmt, args);
    va_end(args);
    comp->log(comp, OK, "logEvents", buf);
}

const char *stateName(ModelState state) {
    switch (state) {
    case StartAndEnd:        return "StartAndEnd";
    case Instantiated:       return "Instantiated";
    case InitializationMode: return "InitializationMode";
    case EventMode:          return "EventMode";
    case ContinuousTimeMode: return "ContinuousTimeMode";
    case StepMode:           return "StepMode";
    case Terminated:         return "Terminated";
    case ErrorState:         return "Error";
    default:                 return "unknown";
    }
}

bool invalidState(ModelInstance *comp, const char *function, int allowed) {
    if (!comp) return true;
    if (comp->s.state & allowed) return false;
    logError(comp, "%s: must not be called in state %s.", function,
             stateName(comp->s.state));
    return true;
}

bool nullPointer(ModelInstance *comp, const char *function,
                 const char *argument, const void *p) {
    if (p) return false;
    logError(comp, "%s: argument %s must not be NULL.", function, argument);
    return true;
}

/* ------------------------------------------------------- instance life cycle */

static void freeAllFMUStates(ModelInstance *comp);

ModelInstance *createInstance(const char *instanceName, InterfaceType type,
                              int fmiVersion, const char *token,
                              bool loggingOn, LogFunction log, void *env,
                              void *(*alloc)(ModelInstance *, size_t),
                              void (*dealloc)(ModelInstance *, void *)) {
    ModelInstance tmp, *comp;
    size_t len;

    /* a temporary instance so that errors can be logged before allocation */
    memset(&tmp, 0, sizeof(tmp));
    tmp.instanceName = (char *)(instanceName ? instanceName : "?");
    tmp.log = log;
    tmp.fmiEnv = env;
    tmp.alloc = alloc;
    tmp.dealloc = dealloc;

    if (!instanceName || !instanceName[0]) {
        logError(&tmp, "Instantiate: instanceName must be a non-empty string.");
        return NULL;
    }
    if (!token || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        logError(&tmp, "Instantiate: instantiation token / GUID '%s' does not "
                 "match '%s' of model %s.", token ? token : "(null)",
                 INSTANTIATION_TOKEN, MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    comp = (ModelInstance *)alloc(&tmp, sizeof(ModelInstance));
    if (!comp) {
        logError(&tmp, "Instantiate: out of memory (%zu bytes).",
                 sizeof(ModelInstance));
        return NULL;
    }
    memset(comp, 0, sizeof(*comp));
    comp->log = log;
    comp->fmiEnv = env;
    comp->alloc = alloc;
    comp->dealloc = dealloc;
    len = strlen(instanceName) + 1;
    comp->instanceName = (char *)alloc(&tmp, len);
    if (!comp->instanceName) {
        dealloc(&tmp, comp);
        return NULL;
    }
    memcpy(comp->instanceName, instanceName, len);
    comp->type = type;
    comp->fmiVersion = fmiVersion;
    comp->logAll = loggingOn;
    comp->logEvents = loggingOn;
    resetInstance(comp);
    return comp;
}

void freeInstance(ModelInstance *comp) {
    void (*dealloc)(ModelInstance *, void *);
    if (!comp) return;
    dealloc = comp->dealloc;
    freeAllFMUStates(comp);   /* FMI: freeInstance frees all the FMU allocated */
    dealloc(comp, comp->instanceName);
    comp->instanceName = NULL;
    dealloc(comp, comp);
}

void resetInstance(ModelInstance *comp) {
    memset(&comp->s, 0, sizeof(comp->s));
    setStartValues(&comp->s.d);
    comp->s.state = Instantiated;
    comp->s.mode = MODE_FREE;
    comp->s.modeValid = false;
    comp->flow.ready = false;
    comp->flow.cache[0].h = comp->flow.cache[1].h = 0.0;
    comp->newDiscreteStatesNeeded = false;
    comp->terminateSimulation = false;
    comp->valuesOfContinuousStatesChanged = false;
    comp->nextEventTimeDefined = false;
    comp->nextEventTime = 0.0;
}

Status setDebugLogging(ModelInstance *comp, bool loggingOn, size_t nCategories,
                       const char *const categories[]) {
    size_t i;
    comp->logAll = loggingOn;
    comp->logEvents = loggingOn;
    if (nCategories > 0 && nullPointer(comp, "SetDebugLogging", "categories", categories))
        return Error;
    if (nCategories > 0) comp->logEvents = false;
    for (i = 0; i < nCategories; i++) {
        const char *c = categories[i];
        if (!c) {
            logError(comp, "SetDebugLogging: categories[%zu] is NULL.", i);
            return Error;
        }
        if (strcmp(c, "logEvents") == 0) comp->logEvents = loggingOn;
        else if (strcmp(c, "logStatusError") != 0 && strcmp(c, "logStatusWarning") != 0 &&
                 strcmp(c, "logStatusDiscard") != 0) {
            logError(comp, "SetDebugLogging: unknown log category '%s' (known: "
                     "logEvents, logStatusWarning, logStatusDiscard, logStatusError).", c);
            return Error;
        }
    }
    return OK;
}

/* ------------------------------------------------------------ initialization */

/* While initializing, the state follows its start parameters (x0, v0, ...). */
void applyInitialStates(ModelInstance *comp) {
    double z[NX];
    initialStates(&comp->s.d, z);
    setStates(&comp->s.d, z);
}

Status enterInitializationMode(ModelInstance *comp, double startTime,
                               bool stopTimeDefined, double stopTime) {
    if (!isfinite(startTime)) {
        logError(comp, "EnterInitializationMode: startTime = %g is not finite.", startTime);
        return Error;
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logError(comp, "EnterInitializationMode: stopTime = %g must be >= startTime = %g.",
                 stopTime, startTime);
        return Error;
    }
    comp->s.startTime = startTime;
    comp->s.time = startTime;
    comp->s.stopTimeDefined = stopTimeDefined;
    comp->s.stopTime = stopTime;
    comp->s.state = InitializationMode;
    return OK;
}

/* ------------------------------------------------------------ travel limit */

bool travelLimitReached(ModelInstance *comp, double slack) {
    double z[NX];
    getStates(&comp->s.d, z);
    return fabs(travel(z)) >= travelLimit(&comp->s.d) * (1.0 - slack);
}

void logTravelLimit(ModelInstance *comp, Status status, const char *category) {
    double z[NX];
    const char *fmt = "t = %.17g s: |x| = %.17g m reached the travel limit x_limit = %.17g m: "
                      "terminating";
    getStates(&comp->s.d, z);
    if (status == OK)
        logEvent(comp, fmt, comp->s.time, fabs(travel(z)), travelLimit(&comp->s.d));
    else
        fmuLog(comp, status, category, fmt, comp->s.time, fabs(travel(z)),
               travelLimit(&comp->s.d));
}

/* --------------------------------------------------------------- the mode */

/* Mode at the current state: contact for gap > 0, free for gap < 0 (2); on
   the boundary gap == 0 the direction in which the free motion leaves it
   decides (first, then second derivative of the gap). */
int modeFromState(ModelInstance *comp) {
    const ModelData *d = &comp->s.d;
    double z[NX], zero[NX], dz[NX], ddz[NX], c[NX], u[NU], u0[NU];
    double g, g0, g1, g2;
    int i;
    getStates(d, z);
    g = contactGap(z);
    if (g > 0) return MODE_CONTACT;
    if (g < 0) return MODE_FREE;
    for (i = 0; i < NX; i++) zero[i] = 0.0;
    for (i = 0; i < NU; i++) u0[i] = 0.0;
    getInputs(d, u);
    g0 = contactGap(zero);
    derivatives(d, MODE_FREE, z, u, dz);
    g1 = contactGap(dz) - g0;
    if (g1 != 0) return g1 > 0 ? MODE_CONTACT : MODE_FREE;
    /* d2z/dt2 = A dz (the affine part cancels) */
    derivatives(d, MODE_FREE, zero, u0, c);
    derivatives(d, MODE_FREE, dz, u0, ddz);
    for (i = 0; i < NX; i++) ddz[i] -= c[i];
    g2 = contactGap(ddz) - g0;
    return g2 > 0 ? MODE_CONTACT : MODE_FREE;
}

void ensureMode(ModelInstance *comp) {
    if (comp->s.state & INITIALIZING) {
        applyInitialStates(comp);
        comp->s.mode = modeFromState(comp);
    } else if (!comp->s.modeValid) {
        comp->s.mode = modeFromState(comp);
        comp->s.modeValid = true;
    }
}

/* ---------------------------------------------------- get/set by reference */

static const VariableInfo *findVariable(unsigned int vr) {
    size_t i;
    if (vr < nModelVariables && modelVariables[vr].vr == vr) return &modelVariables[vr];
    for (i = 0; i < nModelVariables; i++)
        if (modelVariables[i].vr == vr) return &modelVariables[i];
    return NULL;
}

static double *field(ModelInstance *comp, const VariableInfo *v) {
    return (double *)((char *)&comp->s.d + v->offset);
}

Status getFloat64(ModelInstance *comp, const unsigned int vr[], size_t nvr,
                  double value[]) {
    size_t i;
    if (nvr == 0) return OK;
    if (nullPointer(comp, "GetReal", "vr[]", vr) ||
        nullPointer(comp, "GetReal", "value[]", value))
        return Error;
    ensureMode(comp);
    calculateValues(&comp->s.d, comp->s.mode);
    for (i = 0; i < nvr; i++) {
        const VariableInfo *v = findVariable(vr[i]);
        if (!v) {
            logError(comp, "GetReal: unknown value reference %u (vr[%zu]); model %s "
                     "has Real value references 0..%zu.", vr[i], i,
                     MODEL_IDENTIFIER_STRING, nModelVariables - 1);
            return Error;
        }
        value[i] = v->kind == VarIndependent ? comp->s.time : *field(comp, v);
    }
    return OK;
}

static bool outOfRange(const VariableInfo *v, double x) {
    if (v->minExclusive ? !(x > v->min) : !(x >= v->min)) return true;
    if (v->maxExclusive ? !(x < v->max) : !(x <= v->max)) return true;
    return false;
}

static Status checkValue(ModelInstance *comp, const VariableInfo *v, double x) {
    char req[128];
    int n = 0;
    if (!isfinite(x)) {
        logError(comp, "SetReal: %s (vr %u) = %g is not finite.", v->name, v->vr, x);
        return Error;
    }
    if (!outOfRange(v, x)) return OK;
    req[0] = '\0';
    if (isfinite(v->min))
        n += snprintf(req + n, sizeof(req) - (size_t)n, "%s %g",
                      v->minExclusive ? ">" : ">=", v->min);
    if (isfinite(v->max) && n >= 0 && (size_t)n < sizeof(req))
        snprintf(req + n, sizeof(req) - (size_t)n, "%s%s %g", n ? " and " : "",
                 v->maxExclusive ? "<" : "<=", v->max);
    logError(comp, "SetReal: %s (vr %u) = %g is out of range: %s must be %s.",
             v->name, v->vr, x, v->name, req);
    return Error;
}

Status setFloat64(ModelInstance *comp, const unsigned int vr[], size_t nvr,
                  const double value[]) {
    size_t i;
    if (nvr == 0) return OK;
    if (nullPointer(comp, "SetReal", "vr[]", vr) ||
        nullPointer(comp, "SetReal", "value[]", value))
        return Error;
    /* check everything first: a refused call changes nothing */
    for (i = 0; i < nvr; i++) {
        const VariableInfo *v = findVariable(vr[i]);
        if (!v) {
            logError(comp, "SetReal: unknown value reference %u (vr[%zu]) = %g; model %s "
                     "has Real value references 0..%zu.", vr[i], i, value[i],
                     MODEL_IDENTIFIER_STRING, nModelVariables - 1);
            return Error;
        }
        switch (v->kind) {
        case VarParameter:
            if (!(comp->s.state & INITIALIZING)) {
                logError(comp, "SetReal: %s (vr %u) = %g: %s is a fixed parameter and "
                         "cannot be set in state %s.", v->name, v->vr, value[i],
                         v->name, stateName(comp->s.state));
                return Error;
            }
            break;
        case VarInput:
            break;
        default:
            logError(comp, "SetReal: %s (vr %u) = %g: %s is %s and cannot be set.",
                     v->name, v->vr, value[i], v->name,
                     v->kind == VarIndependent ? "the independent variable"
                     : v->kind == VarOutput ? "an output" : "a computed variable");
            return Error;
        }
        if (checkValue(comp, v, value[i]) != OK) return Error;
    }
    for (i = 0; i < nvr; i++) {
        const VariableInfo *v = findVariable(vr[i]);
        *field(comp, v) = value[i];
        if (v->kind == VarParameter) comp->flow.ready = false;
    }
    return OK;
}

Status unknownReferences(ModelInstance *comp, const char *function,
                         const unsigned int vr[], size_t nvr) {
    if (nvr == 0) return OK;
    if (nullPointer(comp, function, "vr[]", vr)) return Error;
    logError(comp, "%s: unknown value reference %u (vr[0]); model %s has only Real "
             "variables.", function, vr[0], MODEL_IDENTIFIER_STRING);
    return Error;
}

/* ------------------------------------------------------------ Model Exchange */

Status checkCount(ModelInstance *comp, const char *function,
                  const char *what, size_t n, size_t expected) {
    if (n == expected) return OK;
    logError(comp, "%s: %s = %zu, but the model has %zu.", function, what, n, expected);
    return Error;
}

Status getContinuousStates(ModelInstance *comp, double x[], size_t nx) {
    if (checkCount(comp, "GetContinuousStates", "nx", nx, NX) != OK ||
        nullPointer(comp, "GetContinuousStates", "x[]", x))
        return Error;
    ensureMode(comp);
    getStates(&comp->s.d, x);
    return OK;
}

Status setContinuousStates(ModelInstance *comp, const double x[], size_t nx) {
    size_t i;
    if (checkCount(comp, "SetContinuousStates", "nx", nx, NX) != OK ||
        nullPointer(comp, "SetContinuousStates", "x[]", x))
        return Error;
    for (i = 0; i < nx; i++)
        if (!isfinite(x[i])) {
            logError(comp, "SetContinuousStates: x[%zu] = %g is not finite.", i, x[i]);
            return Error;
        }
    setStates(&comp->s.d, x);
    return OK;
}

Status getNominals(ModelInstance *comp, double x[], size_t nx) {
    static const double nominal[NX] = STATE_NOMINALS;
    size_t i;
    if (checkCount(comp, "GetNominalsOfContinuousStates", "nx", nx, NX) != OK ||
        nullPointer(comp, "GetNominalsOfContinuousStates", "x_nominal[]", x))
        return Error;
    for (i = 0; i < nx; i++) x[i] = nominal[i];
    return OK;
}

/* ---------------------------------------------------------------- FMU state */

/* An FMU state is a node on the instance's list.  The master hands back
   opaque pointers; one that is not on the list (freed before, made by
   another instance, or garbage) is refused without being dereferenced, so a
   stale or foreign pointer cannot make the FMU read or free memory it does
   not own.  fmi2FreeInstance / fmi3FreeInstance free the states that the
   master did not free (the standard: FreeInstance frees all memory the FMU
   allocated). */
struct StateNode {
    Snapshot          s;      /* first: the snapshot is what is copied */
    struct StateNode *next;
};

static struct StateNode **findState(ModelInstance *comp, const void *state) {
    struct StateNode **p;
    for (p = &comp->states; *p; p = &(*p)->next)
        if ((const void *)*p == state) return p;
    return NULL;
}

static bool foreignState(ModelInstance *comp, const char *function, const void *state) {
    if (findState(comp, state)) return false;
    logError(comp, "%s: FMUstate %p was not made by this instance or was already freed.",
             function, state);
    return true;
}

static struct StateNode *newState(ModelInstance *comp, const char *function) {
    struct StateNode *n = (struct StateNode *)comp->alloc(comp, sizeof(struct StateNode));
    if (!n) {
        logError(comp, "%s: out of memory (%zu bytes).", function, sizeof(struct StateNode));
        return NULL;
    }
    memset(n, 0, sizeof(*n));
    n->next = comp->states;
    comp->states = n;
    return n;
}

static void freeAllFMUStates(ModelInstance *comp) {
    while (comp->states) {
        struct StateNode *n = comp->states;
        comp->states = n->next;
        comp->dealloc(comp, n);
    }
}

/* Serialized layout: header, then the Snapshot bytes.  The header guards
   against restoring a state of another model or another build. */
typedef struct {
    char     magic[8];      /* "FMUSWST" */
    uint32_t version;       /* layout version */
    uint32_t size;          /* sizeof(Snapshot) */
    char     model[32];     /* model identifier */
} StateHeader;

#define STATE_VERSION 2u   /* 2: x_limit and limitReached */

Status getFMUState(ModelInstance *comp, void **state) {
    if (nullPointer(comp, "GetFMUstate", "FMUstate", state)) return Error;
    if (*state == NULL) {
        struct StateNode *n = newState(comp, "GetFMUstate");
        if (!n) return Error;
        *state = n;
    } else if (foreignState(comp, "GetFMUstate", *state)) {
        return Error;
    }
    memcpy(*state, &comp->s, sizeof(Snapshot));
    return OK;
}

static bool sameParameters(const ModelData *a, const ModelData *b) {
    size_t i;
    for (i = 0; i < nModelVariables; i++) {
        const VariableInfo *v = &modelVariables[i];
        if (v->kind != VarParameter) continue;
        if (*(const double *)((const char *)a + v->offset) !=
            *(const double *)((const char *)b + v->offset))
            return false;
    }
    return true;
}

Status setFMUState(ModelInstance *comp, const void *state) {
    const Snapshot *snap = (const Snapshot *)state;
    if (nullPointer(comp, "SetFMUstate", "FMUstate", state)) return Error;
    if (foreignState(comp, "SetFMUstate", state)) return Error;
    if (!sameParameters(&snap->d, &comp->flow.built)) comp->flow.ready = false;
    memcpy(&comp->s, snap, sizeof(Snapshot));
    return OK;
}

Status freeFMUState(ModelInstance *comp, void **state) {
    struct StateNode **p, *n;
    if (!state || !*state) return OK;
    p = findState(comp, *state);
    if (!p) {
        foreignState(comp, "FreeFMUstate", *state);
        return Error;
    }
    n = *p;
    *p = n->next;
    comp->dealloc(comp, n);
    *state = NULL;
    return OK;
}

size_t serializedSize(void) { return sizeof(StateHeader) + sizeof(Snapshot); }

Status serializeFMUState(ModelInstance *comp, const void *state,
                         unsigned char bytes[], size_t size) {
    StateHeader h;
    if (nullPointer(comp, "SerializeFMUstate", "FMUstate", state) ||
        nullPointer(comp, "SerializeFMUstate", "serializedState", bytes))
        return Error;
    if (foreignState(comp, "SerializeFMUstate", state)) return Error;
    if (size < serializedSize()) {
        logError(comp, "SerializeFMUstate: size = %zu is too small, %zu bytes needed.",
                 size, serializedSize());
        return Error;
    }
    memset(&h, 0, sizeof(h));
    memcpy(h.magic, "FMUSWST", 8);
    h.version = STATE_VERSION;
    h.size = (uint32_t)sizeof(Snapshot);
    strncpy(h.model, MODEL_IDENTIFIER_STRING, sizeof(h.model) - 1);
    memcpy(bytes, &h, sizeof(h));
    memcpy(bytes + sizeof(h), state, sizeof(Snapshot));
    return OK;
}

/* Check the snapshot bytes field by field before they become a Snapshot:
   the enum and bool fields are read as raw integers (a corrupt byte must
   not be loaded as a bool or ModelState), times, inputs and states must be
   finite and parameters in their ranges, as if set one by one. */
static bool corruptSnapshot(ModelInstance *comp, const unsigned char *b) {
    unsigned int state = 0;
    int mode = 0;
    unsigned char stopDefined, modeValid, limitReached;
    double t[3], z[NX], x;
    ModelData data;
    size_t i;
    if (sizeof(ModelState) != sizeof(state)) return true;
    memcpy(&state, b + offsetof(Snapshot, state), sizeof(state));
    memcpy(&mode, b + offsetof(Snapshot, mode), sizeof(mode));
    stopDefined = b[offsetof(Snapshot, stopTimeDefined)];
    modeValid = b[offsetof(Snapshot, modeValid)];
    limitReached = b[offsetof(Snapshot, limitReached)];
    memcpy(&t[0], b + offsetof(Snapshot, time), sizeof(double));
    memcpy(&t[1], b + offsetof(Snapshot, startTime), sizeof(double));
    memcpy(&t[2], b + offsetof(Snapshot, stopTime), sizeof(double));
    memcpy(&data, b + offsetof(Snapshot, d), sizeof(data));
    if (state != Instantiated && state != InitializationMode && state != EventMode &&
        state != ContinuousTimeMode && state != StepMode && state != Terminated &&
        state != ErrorState) {
        logError(comp, "DeSerializeFMUstate: corrupt state: machine state %u.", state);
        return true;
    }
    if ((mode != MODE_FREE && mode != MODE_CONTACT) || stopDefined > 1 || modeValid > 1 ||
        limitReached > 1) {
        logError(comp, "DeSerializeFMUstate: corrupt state: mode %d, flags %u, %u, %u.", mode,
                 (unsigned)stopDefined, (unsigned)modeValid, (unsigned)limitReached);
        return true;
    }
    if (!isfinite(t[0]) || !isfinite(t[1]) || (stopDefined && !(t[2] >= t[1]))) {
        logError(comp, "DeSerializeFMUstate: corrupt state: time %g, start %g, stop %g.",
                 t[0], t[1], t[2]);
        return true;
    }
    getStates(&data, z);
    for (i = 0; i < NX; i++)
        if (!isfinite(z[i])) {
            logError(comp, "DeSerializeFMUstate: corrupt state: state %zu = %g.", i, z[i]);
            return true;
        }
    for (i = 0; i < nModelVariables; i++) {
        const VariableInfo *v = &modelVariables[i];
        if (v->kind != VarParameter && v->kind != VarInput) continue;
        memcpy(&x, (const unsigned char *)&data + v->offset, sizeof(x));
        if (!isfinite(x) || outOfRange(v, x)) {
            logError(comp, "DeSerializeFMUstate: corrupt state: %s = %g.", v->name, x);
            return true;
        }
    }
    return false;
}

Status deserializeFMUState(ModelInstance *comp, const unsigned char bytes[],
                           size_t size, void **state) {
    StateHeader h;
    if (nullPointer(comp, "DeSerializeFMUstate", "serializedState", bytes) ||
        nullPointer(comp, "DeSerializeFMUstate", "FMUstate", state))
        return Error;
    if (*state != NULL && foreignState(comp, "DeSerializeFMUstate", *state)) return Error;
    if (size != serializedSize()) {
        logError(comp, "DeSerializeFMUstate: size = %zu, expected %zu bytes.",
                 size, serializedSize());
        return Error;
    }
    memcpy(&h, bytes, sizeof(h));
    if (memcmp(h.magic, "FMUSWST", 8) != 0 || h.version != STATE_VERSION ||
        h.size != sizeof(Snapshot) ||
        strncmp(h.model, MODEL_IDENTIFIER_STRING, sizeof(h.model)) != 0) {
        h.model[sizeof(h.model) - 1] = '\0';
        logError(comp, "DeSerializeFMUstate: the bytes are not a state of model %s "
                 "(layout version %u, found model '%.31s' version %u).",
                 MODEL_IDENTIFIER_STRING, STATE_VERSION, h.model, h.version);
        return Error;
    }
    if (corruptSnapshot(comp, bytes + sizeof(h))) return Error;
    if (*state == NULL) {
        struct StateNode *n = newState(comp, "DeSerializeFMUstate");
        if (!n) return Error;
        *state = n;
    }
    memcpy(*state, bytes + sizeof(h), sizeof(Snapshot));  /* bytes may be unaligned */
    return OK;
}
