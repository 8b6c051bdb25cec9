/*
 * fuzz_fmi3.c -- fuzz target: random FMI 3.0 call sequences (Co-Simulation
 * with and without event mode, early return and intermediate update, and
 * Model Exchange) against one reference model, linked statically with its
 * sources and built with sanitizers by tests/test_fuzz_fmus.py.  The script
 * language, the oracles and the driver are in fuzz_common.h.
 */
#include "fmi3Functions.h"
#include "fuzz_common.h"

/* Leaks, FMI 3: the FMI 3 layer allocates with calloc/free.  Linked with
   -Wl,--wrap=calloc,--wrap=free (and -DFUZZ_WRAP_ALLOC), every block the FMU
   callocs is counted until freed, so a leak is caught at the end of the
   input that made it; otherwise LeakSanitizer reports it at exit. */
#ifdef FUZZ_WRAP_ALLOC
void *__real_calloc(size_t n, size_t size);
void __real_free(void *p);
#define NTRACK 8192
static void *tracked[NTRACK];
static long liveBlocks = 0;
static size_t slotOf(const void *p) { return ((uintptr_t)p >> 4) * 2654435761u % NTRACK; }
void *__wrap_calloc(size_t n, size_t size) {
    void *p = __real_calloc(n, size);
    size_t i, k;
    if (!p) return p;
    for (k = 0, i = slotOf(p); k < NTRACK; k++, i = (i + 1) % NTRACK)
        if (!tracked[i]) { tracked[i] = p; liveBlocks++; break; }
    return p;
}
void __wrap_free(void *p) {
    size_t i, k;
    if (p)
        for (k = 0, i = slotOf(p); k < NTRACK && tracked[i]; k++, i = (i + 1) % NTRACK)
            if (tracked[i] == p) {
                /* remove with backward shift (linear probing) */
                size_t j = i;
                tracked[i] = NULL;
                liveBlocks--;
                for (;;) {
                    j = (j + 1) % NTRACK;
                    if (!tracked[j]) break;
                    {
                        void *q = tracked[j];
                        tracked[j] = NULL;
                        for (k = 0, i = slotOf(q); tracked[i]; i = (i + 1) % NTRACK) k++;
                        tracked[i] = q;
                    }
                }
                break;
            }
    __real_free(p);
}
#endif

#define NINST   2
#define NSTATES 4
#define NSTALE  8
#define ANY (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | \
             StepMode | Terminated | ErrorState)
#define AFTER_INIT (EventMode | ContinuousTimeMode | StepMode | Terminated | ErrorState)
#define SETTABLE (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepMode)

typedef struct {
    fmi3Instance c;
    bool cs;          /* Co-Simulation, else Model Exchange */
    bool eventMode;   /* CS: eventModeUsed */
    bool early;       /* CS: earlyReturnAllowed */
    bool logs;
    bool known;
    int state;
    double time;
    bool inStep;      /* inside fmi3DoStep (intermediate update) */
    double stepFrom, stepTo;
    long updates;
} Inst;

typedef struct {
    fmi3FMUState p;
    int owner;
    bool known;
    int state;
    double time;
} State;

static Inst inst[NINST];
static State states[NSTATES];
static fmi3FMUState stale[NSTALE];
static int nStale;
static fmi3Byte ser[4096];
static size_t serSize;
static bool serKnown;
static int serState;
static double serTime;
static int VR_TIME, VR_X, VR_V, VR_FC;

static void logMessage(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                       fmi3String message) {
    (void)env;
    if (status < fmi3OK || status > fmi3Fatal) FAIL("logMessage: illegal status %d", (int)status);
    noteMessage(category, message);
}

/* intermediate update inside fmi3DoStep at a contact change: the time lies
   within the step, and the outputs can be read */
static void intermediateUpdate(fmi3InstanceEnvironment env, fmi3Float64 time,
                               fmi3Boolean clocksTicked, fmi3Boolean updatePossible,
                               fmi3Boolean earlyReturnRequested, fmi3Boolean earlyReturnAllowed,
                               fmi3Boolean *earlyReturnRequested2, fmi3Float64 *requestedTime) {
    Inst *I = (Inst *)env;
    const fmi3ValueReference vr[2] = {(fmi3ValueReference)VR_X, (fmi3ValueReference)VR_V};
    double y[2];
    (void)clocksTicked; (void)updatePossible; (void)earlyReturnRequested; (void)earlyReturnAllowed;
    if (!I || !I->c) FAIL("intermediateUpdate without an instance");
    if (!earlyReturnRequested2 || !requestedTime) FAIL("intermediateUpdate: NULL out arguments");
    if (I->inStep && !(time >= I->stepFrom && time <= I->stepTo))
        FAIL("intermediateUpdate at t = %.17g outside the step [%.17g, %.17g]", time,
             I->stepFrom, I->stepTo);
    if (fmi3GetFloat64(I->c, vr, 2, y, 2) != fmi3OK) FAIL("fmi3GetFloat64 in intermediateUpdate");
    I->updates++;
}

static void makeStale(fmi3FMUState p) { if (p) stale[nStale++ % NSTALE] = p; }
static fmi3FMUState anyStale(void) {
    return nStale ? stale[u8() % (nStale < NSTALE ? nStale : NSTALE)] : NULL;
}

static bool allowed(const Inst *I, int mask, int needCs) {
    if (!I->known) return true;
    if (!(I->state & mask)) return false;
    if (needCs == 1 && !I->cs) return false;
    if (needCs == 0 && I->cs) return false;
    return true;
}

#define CALL(I, name, mask, needCs, expr)                                   \
    do {                                                                    \
        const long before_ = nLogged;                                       \
        const bool ok_ = allowed(I, mask, needCs);                          \
        status = (int)(expr);                                               \
        if (I->logs) {                                                      \
            if (!ok_ && I->known) refused(name, status, before_);           \
            else explained(name, status, before_);                          \
        } else if (!ok_ && I->known && status != fmi3Error) {               \
            FAIL("%s out of order returned %d", name, status);              \
        }                                                                   \
        permitted = ok_;                                                    \
    } while (0)

static void dropInstance(Inst *I) {
    int s;
    const int slot = (int)(I - inst);
    if (!I->c) return;
    for (s = 0; s < NSTATES; s++)
        if (states[s].p && states[s].owner == slot) {
            makeStale(states[s].p);
            states[s].p = NULL;
        }
    fmi3FreeInstance(I->c);
    memset(I, 0, sizeof(*I));
}

static void instantiate(Inst *I) {
    static const char *names[] = {"fuzz", "", NULL, "another name"};
    const uint8_t a = u8(), b = u8();
    const char *name = names[a % 4];
    const int g = (a >> 2) % 8;
    const char *token = g == 0 ? "{00000000-wrong}" : g == 1 ? NULL : INSTANTIATION_TOKEN;
    const bool logs = (b >> 4) % 8 != 0;
    const bool expectOk = name && name[0] && g > 1;
    const long before = nLogged;
    fmi3Instance c;
    dropInstance(I);
    switch (b % 8) {
    case 0:
        c = fmi3InstantiateModelExchange(name, token, "file:///nonexistent", fmi3False,
                                         (fmi3Boolean)(a >> 5 & 1), I, logs ? logMessage : NULL);
        I->cs = false;
        break;
    case 1:
        c = fmi3InstantiateScheduledExecution(name, token, NULL, fmi3False, fmi3False, I,
                                              logs ? logMessage : NULL, NULL, NULL, NULL);
        if (c) FAIL("fmi3InstantiateScheduledExecution returned an instance");
        if (logs && nLogged == before) FAIL("Scheduled Execution refused without a message");
        return;
    default: {
        const fmi3ValueReference req[1] = {(fmi3ValueReference)VR_X};
        I->cs = true;
        I->eventMode = (b >> 3) & 1;
        I->early = (b >> 7) & 1;
        c = fmi3InstantiateCoSimulation(name, token, NULL, fmi3False, (fmi3Boolean)(a >> 5 & 1),
                                        (fmi3Boolean)I->eventMode, (fmi3Boolean)I->early, req,
                                        a >> 6 & 1, I, logs ? logMessage : NULL,
                                        (a >> 7) & 1 ? intermediateUpdate : NULL);
    }
    }
    if (expectOk != (c != NULL))
        FAIL("fmi3Instantiate returned %p, expected %s", c, expectOk ? "an instance" : "NULL");
    if (!c && logs && nLogged == before) FAIL("fmi3Instantiate refused without a log message");
    if (!c) { memset(I, 0, sizeof(*I)); return; }
    I->c = c;
    I->logs = logs;
    I->known = true;
    I->state = Instantiated;
    I->time = 0.0;
}

static void bringUp(Inst *I) {
    int k, n;
    if (!I->c) {   /* CS plain, CS with event mode / early return / update, or ME */
        const uint8_t kind = u8() % 5;
        memset(I, 0, sizeof(*I));
        if (kind == 4) {
            I->c = fmi3InstantiateModelExchange("up", INSTANTIATION_TOKEN, NULL, fmi3False,
                                                fmi3False, I, logMessage);
        } else {
            I->eventMode = kind == 1 || kind == 3;
            I->early = kind >= 2;
            I->c = fmi3InstantiateCoSimulation("up", INSTANTIATION_TOKEN, NULL, fmi3False,
                                               fmi3False, (fmi3Boolean)I->eventMode,
                                               (fmi3Boolean)I->early, NULL, 0, I, logMessage,
                                               kind == 3 ? intermediateUpdate : NULL);
        }
        if (!I->c) FAIL("fmi3Instantiate failed");
        I->cs = kind != 4; I->logs = true; I->known = true; I->state = Instantiated; I->time = 0.0;
    }
    n = u8() % 4;
    for (k = 0; k < n; k++) {
        const fmi3ValueReference vr = valueReference();
        const double x = value();
        fmi3SetFloat64(I->c, &vr, 1, &x, 1);
    }
    if (fmi3EnterInitializationMode(I->c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK &&
        I->known && I->state == Instantiated) {
        I->state = InitializationMode;
        I->time = 0.0;
    }
    if (fmi3ExitInitializationMode(I->c) == fmi3OK && I->known)
        I->state = I->cs && !I->eventMode ? StepMode : EventMode;
    if (I->cs && I->eventMode && fmi3EnterStepMode(I->c) == fmi3OK && I->known)
        I->state = StepMode;
    if (!I->cs && fmi3EnterContinuousTimeMode(I->c) == fmi3OK && I->known)
        I->state = ContinuousTimeMode;
}

static void checkFinite(Inst *I) {
    const fmi3ValueReference vr[2] = {(fmi3ValueReference)VR_X, (fmi3ValueReference)VR_V};
    double y[2];
    if (fmi3GetFloat64(I->c, vr, 2, y, 2) != fmi3OK) FAIL("fmi3GetFloat64(x, v) after a good step");
    if (!isfinite(y[0]) || !isfinite(y[1]))
        FAIL("x = %g, v = %g after a step that returned OK", y[0], y[1]);
}

static void doStep(Inst *I, double cp, double h) {
    int status;
    bool permitted;
    fmi3Boolean ev = fmi3False, term = fmi3False, early = fmi3False;
    double last = NAN;
    const uint8_t nul = u8() % 32;
    const bool argBad = !isfinite(h) || h < 0 ||
                        !(fabs(cp - I->time) <= 1e-9 * fmax(1.0, fabs(I->time))) || nul == 0;
    I->inStep = true; I->stepFrom = cp; I->stepTo = cp + h;
    CALL(I, "fmi3DoStep", StepMode, 1,
         fmi3DoStep(I->c, cp, h, (fmi3Boolean)(u8() & 1), nul == 0 ? NULL : &ev, &term, &early,
                    &last));
    I->inStep = false;
    if (!permitted || !I->known) return;
    if (argBad) {
        if (status != fmi3Error) FAIL("fmi3DoStep(cp %g, h %g) at t %g was not refused", cp, h, I->time);
        return;
    }
    if (status == fmi3OK) {
        if (!early && last != cp + h) FAIL("lastSuccessfulTime %.17g, expected %.17g", last, cp + h);
        if (early && !(last >= cp && last <= cp + h))
            FAIL("early return at %.17g outside [%.17g, %.17g]", last, cp, cp + h);
        if (early && !I->early) FAIL("early return without earlyReturnAllowed");
        if (ev && !I->eventMode) FAIL("eventHandlingNeeded without eventModeUsed");
        I->time = last;
        checkFinite(I);
    } else if (status == fmi3Error) {
        I->state = ErrorState;
        I->time = last;   /* the FMU reports where it stopped */
        if (!isfinite(last)) FAIL("lastSuccessfulTime %g after an Error", last);
    } else {
        FAIL("fmi3DoStep returned %d", status);
    }
}

static double communicationPoint(const Inst *I) {
    switch (u8() % 8) {
    case 0: return I->time + 1.0;
    case 1: return I->time - 1e-3;
    case 2: return value();
    case 3: return I->time + 1e-12 * fmax(1.0, fabs(I->time));
    default: return I->time;
    }
}

static void opSetReal(Inst *I) {
    fmi3ValueReference vr[4];
    double x[4];
    const size_t n = u8() % 5;
    const size_t nValues = u8() % 16 == 0 ? (size_t)(u8() % 5) : n;
    size_t k;
    bool expectOk = nValues == n;
    int status;
    bool permitted;
    for (k = 0; k < n; k++) {
        vr[k] = valueReference();
        x[k] = value();
        expectOk = expectOk && settable(vr[k], x[k], I->state);
    }
    {
        const bool nullVr = u8() % 16 == 0, nullX = u8() % 16 == 0;
        if (n > 0 && (nullVr || nullX)) expectOk = false;
        CALL(I, "fmi3SetFloat64", SETTABLE, 2,
             fmi3SetFloat64(I->c, nullVr ? NULL : vr, n, nullX ? NULL : x, nValues));
    }
    if (permitted && I->known && expectOk != (status == fmi3OK))
        FAIL("fmi3SetFloat64 of %zu values returned %d, expected %s", n, status,
             expectOk ? "OK" : "Error");
}

static void opGetReal(Inst *I) {
    fmi3ValueReference vr[4];
    double y[4];
    const size_t n = u8() % 5;
    const size_t nValues = u8() % 16 == 0 ? (size_t)(u8() % 5) : n;
    size_t k;
    bool expectOk = nValues == n;
    int status;
    bool permitted;
    const bool nullArgs = u8() % 16 == 0;
    for (k = 0; k < n; k++) {
        vr[k] = valueReference();
        expectOk = expectOk && variable(vr[k]) != NULL;
    }
    if (n > 0 && nullArgs) expectOk = false;
    CALL(I, "fmi3GetFloat64", ANY, 2,
         fmi3GetFloat64(I->c, nullArgs ? NULL : vr, n, nullArgs ? NULL : y, nValues));
    if (!permitted || !I->known) return;
    if (expectOk != (status == fmi3OK))
        FAIL("fmi3GetFloat64 of %zu references returned %d, expected %s", n, status,
             expectOk ? "OK" : "Error");
    if (status == fmi3OK)
        for (k = 0; k < n; k++)
            if ((int)vr[k] == VR_TIME && y[k] != I->time)
                FAIL("time = %.17g, but the master is at %.17g", y[k], I->time);
}

static void opState(Inst *I) {
    State *S = &states[u8() % NSTATES];
    const int slot = (int)(I - inst);
    int status;
    bool permitted;
    switch (u8() % 5) {
    case 0: {   /* get: into a new or the slot's existing state */
        fmi3FMUState p = S->p && S->owner == slot ? S->p : NULL;
        if (S->p && S->owner != slot) { makeStale(S->p); S->p = NULL; }  /* keep it, don't reuse */
        CALL(I, "fmi3GetFMUState", ANY, 2, fmi3GetFMUState(I->c, &p));
        if (status == fmi3OK) {
            S->p = p; S->owner = slot; S->known = I->known; S->state = I->state; S->time = I->time;
        }
        break;
    }
    case 1: {   /* set: from a state of ours, another instance's, NULL or a freed one */
        const uint8_t which = u8() % 8;
        fmi3FMUState p = which == 0 ? NULL : which == 1 ? anyStale() : S->p;
        CALL(I, "fmi3SetFMUState", ANY, 2, fmi3SetFMUState(I->c, p));
        if (status == fmi3OK && permitted) {
            if (p == S->p && p && S->owner == slot && S->known) {
                I->state = S->state; I->time = S->time; I->known = true;
            } else {
                I->known = false;
            }
        }
        break;
    }
    case 2: {   /* free: ours, or a pointer freed before (must not double free) */
        if (u8() % 6 == 0) {
            fmi3FMUState p = anyStale();
            CALL(I, "fmi3FreeFMUState", ANY, 2, fmi3FreeFMUState(I->c, &p));
        } else if (S->p && S->owner == slot) {
            fmi3FMUState p = S->p;
            CALL(I, "fmi3FreeFMUState", ANY, 2, fmi3FreeFMUState(I->c, &p));
            if (status == fmi3OK) {
                if (p != NULL) FAIL("fmi3FreeFMUState left the pointer set");
                makeStale(S->p);
                S->p = NULL;
            }
        } else {
            fmi3FMUState p = NULL;
            CALL(I, "fmi3FreeFMUState", ANY, 2, fmi3FreeFMUState(I->c, &p));
        }
        break;
    }
    case 3: {   /* serialize with an exact, short, long or zero size */
        size_t need = 0, size;
        fmi3FMUState p = S->p && S->owner == slot ? S->p : u8() % 4 == 0 ? anyStale() : NULL;
        CALL(I, "fmi3SerializedFMUStateSize", ANY, 2, fmi3SerializedFMUStateSize(I->c, p, &need));
        if (status != fmi3OK || need > sizeof(ser) - 64) break;
        switch (u8() % 6) {
        case 0: size = need - 1; break;
        case 1: size = 0; break;
        case 2: size = need + 17; break;
        default: size = need;
        }
        CALL(I, "fmi3SerializeFMUState", ANY, 2,
             fmi3SerializeFMUState(I->c, p, u8() % 16 ? ser : NULL, size));
        if (status == fmi3OK) {
            serSize = need;
            serKnown = p == S->p && S->known;
            serState = S->state;
            serTime = S->time;
        }
        break;
    }
    default: {  /* deserialize a good, corrupted, truncated or foreign buffer */
        size_t size = serSize, k;
        fmi3Byte buf[4096 + 64];
        bool intact = serKnown;
        fmi3FMUState p = S->p && S->owner == slot ? S->p : NULL;
        memcpy(buf, ser, sizeof(ser));
        switch (u8() % 12) {
        case 0: if (size) buf[u32() % size] ^= (fmi3Byte)(1u << (u8() % 8)); intact = false; break;
        case 1: for (k = u8() % 16; k > 0 && size; k--) buf[u32() % size] = (fmi3Byte)u8();
                intact = false; break;
        case 2: size = size ? u32() % size : 0; intact = false; break;         /* truncated */
        case 3: size += 1 + u8() % 32; intact = false; break;                  /* too long */
        case 4: if (size >= 8) {                                              /* a double */
                    const double d = value();
                    const size_t at = 8 * (u32() % (size / 8));
                    memcpy(buf + at, &d, sizeof(d));
                    intact = false;
                } break;
        case 5: if (size >= 4) {                                              /* an int */
                    const uint32_t w = u8() % 2 ? u32() : (uint32_t)(u8() % 260);
                    const size_t at = 4 * (u32() % (size / 4));
                    memcpy(buf + at, &w, sizeof(w));
                    intact = false;
                } break;
        case 6: for (k = 56; k < size; k++) buf[k] = (fmi3Byte)u8();          /* body only */
                intact = false; break;
        case 7: for (k = 0; k < size; k++) buf[k] = (fmi3Byte)u8();
                intact = false; break;
        case 8: if (u8() % 2) p = anyStale(); break;                          /* stale target */
        default: break;
        }
        {
            const fmi3FMUState given = p;
            const bool targetStale = p && !(S->p == p && S->owner == slot);
            const bool nullBuf = u8() % 32 == 0;
            CALL(I, "fmi3DeserializeFMUState", ANY, 2,
                 fmi3DeserializeFMUState(I->c, nullBuf ? NULL : buf, size, &p));
            if (status == fmi3OK && !targetStale) {
                if (given && given != p) FAIL("fmi3DeserializeFMUState replaced a given state");
                /* a state of the other instance in this slot is left to its
                   owner's FreeInstance */
                S->p = p; S->owner = slot;
                S->known = intact; S->state = serState; S->time = serTime;
            }
        }
        break;
    }
    }
}

static void opEvents(Inst *I) {
    int status;
    bool permitted;
    double x[8], t;
    fmi3Boolean b[6];
    size_t nx = u8() % 8 == 0 ? (size_t)(u8() % 8) : (size_t)NX, cnt;
    const bool null = u8() % 16 == 0;
    size_t k;
    switch (u8() % 14) {
    case 0:
        CALL(I, "fmi3EnterEventMode", ContinuousTimeMode | StepMode | EventMode, 2,
             fmi3EnterEventMode(I->c));
        if (permitted && I->known) {
            const bool ok = !I->cs || I->eventMode;
            if (ok != (status == fmi3OK)) FAIL("fmi3EnterEventMode returned %d", status);
            if (status == fmi3OK) I->state = EventMode;
        }
        break;
    case 1:
        CALL(I, "fmi3UpdateDiscreteStates", EventMode, 2,
             fmi3UpdateDiscreteStates(I->c, null ? NULL : &b[0], &b[1], &b[2], &b[3], &b[4], &t));
        break;
    case 2:
        CALL(I, "fmi3EnterContinuousTimeMode", EventMode, 0, fmi3EnterContinuousTimeMode(I->c));
        if (status == fmi3OK && permitted && I->known) I->state = ContinuousTimeMode;
        break;
    case 3:
        CALL(I, "fmi3EnterStepMode", EventMode | InitializationMode, 1, fmi3EnterStepMode(I->c));
        if (status == fmi3OK && permitted && I->known) I->state = StepMode;
        break;
    case 4:
        CALL(I, "fmi3CompletedIntegratorStep", ContinuousTimeMode, 2,
             fmi3CompletedIntegratorStep(I->c, fmi3True, null ? NULL : &b[0], &b[1]));
        break;
    case 5:
        t = u8() % 2 ? I->time + 1e-3 : value();
        CALL(I, "fmi3SetTime", EventMode | ContinuousTimeMode, 0, fmi3SetTime(I->c, t));
        if (permitted && I->known && !isfinite(t) && status != fmi3Error)
            FAIL("fmi3SetTime(%g) accepted", t);
        if (status == fmi3OK && permitted && I->known) I->time = t;
        break;
    case 6:
        for (k = 0; k < 8; k++) x[k] = value();
        CALL(I, "fmi3SetContinuousStates", ContinuousTimeMode | EventMode, 0,
             fmi3SetContinuousStates(I->c, null ? NULL : x, nx));
        break;
    case 7:
        CALL(I, "fmi3GetContinuousStates", AFTER_INIT | InitializationMode, 0,
             fmi3GetContinuousStates(I->c, null ? NULL : x, nx));
        break;
    case 8:
        CALL(I, "fmi3GetContinuousStateDerivatives", AFTER_INIT | InitializationMode, 0,
             fmi3GetContinuousStateDerivatives(I->c, null ? NULL : x, nx));
        break;
    case 9:
        CALL(I, "fmi3GetEventIndicators", AFTER_INIT | InitializationMode, 0,
             fmi3GetEventIndicators(I->c, null ? NULL : x, u8() % 8 ? (size_t)NZ : nx));
        break;
    case 10:
        CALL(I, "fmi3GetNominalsOfContinuousStates", ANY, 0,
             fmi3GetNominalsOfContinuousStates(I->c, null ? NULL : x, nx));
        break;
    case 11:
        CALL(I, "fmi3GetNumberOfEventIndicators", ANY, 2,
             fmi3GetNumberOfEventIndicators(I->c, null ? NULL : &cnt));
        break;
    case 12:
        CALL(I, "fmi3GetNumberOfContinuousStates", ANY, 2,
             fmi3GetNumberOfContinuousStates(I->c, null ? NULL : &cnt));
        break;
    default:
        CALL(I, "fmi3EvaluateDiscreteStates", EventMode | InitializationMode, 2,
             fmi3EvaluateDiscreteStates(I->c));
    }
}

/* every other entry point: other types, clocks, not-provided functions */
static void opOther(Inst *I) {
    int status;
    bool permitted;
    fmi3ValueReference vr[2] = {valueReference(), valueReference()};
    const size_t n = u8() % 3;
    union { fmi3Int32 i[4]; fmi3Float32 f[4]; fmi3UInt64 u[2]; fmi3Boolean b[8];
            fmi3String s[2]; fmi3Binary bin[2]; fmi3Clock c[8]; } v;
    size_t sizes[2] = {1, 1}, dep;
    fmi3Int32 orders[2] = {1, 1};
    double d[4];
    fmi3IntervalQualifier q[2];
    fmi3UInt64 u64[2];
    memset(&v, 0, sizeof(v));
    v.s[0] = "a"; v.s[1] = "b";
    (void)permitted;
    switch (u8() % 24) {
    case 0: CALL(I, "fmi3GetInt32", ANY, 2, fmi3GetInt32(I->c, vr, n, v.i, n)); break;
    case 1: CALL(I, "fmi3GetFloat32", ANY, 2, fmi3GetFloat32(I->c, vr, n, v.f, n)); break;
    case 2: CALL(I, "fmi3GetUInt64", ANY, 2, fmi3GetUInt64(I->c, vr, n, v.u, n)); break;
    case 3: CALL(I, "fmi3GetBoolean", ANY, 2, fmi3GetBoolean(I->c, vr, n, v.b, n)); break;
    case 4: CALL(I, "fmi3GetString", ANY, 2, fmi3GetString(I->c, vr, n, v.s, n)); break;
    case 5: CALL(I, "fmi3SetInt32", SETTABLE, 2, fmi3SetInt32(I->c, vr, n, v.i, n)); break;
    case 6: CALL(I, "fmi3SetString", SETTABLE, 2, fmi3SetString(I->c, vr, n, v.s, n)); break;
    case 7: CALL(I, "fmi3SetBoolean", SETTABLE, 2, fmi3SetBoolean(I->c, vr, n, v.b, n)); break;
    case 8: CALL(I, "fmi3GetBinary", ANY, 2, fmi3GetBinary(I->c, vr, n, sizes, v.bin, n)); break;
    case 9: CALL(I, "fmi3SetBinary", SETTABLE, 2,
                 fmi3SetBinary(I->c, vr, n, sizes, (const fmi3Binary *)v.bin, n)); break;
    case 10: CALL(I, "fmi3GetClock", ANY, 2, fmi3GetClock(I->c, vr, n, v.c)); break;
    case 11: CALL(I, "fmi3SetClock", SETTABLE, 2, fmi3SetClock(I->c, vr, n, v.c)); break;
    /* not provided: Error with a message in any state */
    case 12: CALL(I, "fmi3GetNumberOfVariableDependencies", 0, 2,
                  fmi3GetNumberOfVariableDependencies(I->c, vr[0], &dep)); break;
    case 13: CALL(I, "fmi3GetDirectionalDerivative", 0, 2,
                  fmi3GetDirectionalDerivative(I->c, vr, n, vr, n, d, n, d, n)); break;
    case 14: CALL(I, "fmi3GetAdjointDerivative", 0, 2,
                  fmi3GetAdjointDerivative(I->c, vr, n, vr, n, d, n, d, n)); break;
    case 15: CALL(I, "fmi3EnterConfigurationMode", 0, 2, fmi3EnterConfigurationMode(I->c)); break;
    case 16: CALL(I, "fmi3ExitConfigurationMode", 0, 2, fmi3ExitConfigurationMode(I->c)); break;
    case 17: CALL(I, "fmi3GetIntervalDecimal", 0, 2,
                  fmi3GetIntervalDecimal(I->c, vr, n, d, q)); break;
    case 18: CALL(I, "fmi3GetShiftFraction", 0, 2,
                  fmi3GetShiftFraction(I->c, vr, n, u64, u64)); break;
    case 19: CALL(I, "fmi3SetIntervalDecimal", 0, 2, fmi3SetIntervalDecimal(I->c, vr, n, d)); break;
    case 20: CALL(I, "fmi3ActivateModelPartition", 0, 2,
                  fmi3ActivateModelPartition(I->c, vr[0], 0.0)); break;
    case 21: if (n) { CALL(I, "fmi3GetOutputDerivatives", 0, 2,
                           fmi3GetOutputDerivatives(I->c, vr, n, orders, d, n)); }
             break;
    default: {
        static const char *cats[] = {"logEvents", "logStatusError", "nonsense", NULL};
        const fmi3String c2[2] = {cats[u8() % 4], cats[u8() % 4]};
        CALL(I, "fmi3SetDebugLogging", ANY, 2,
             fmi3SetDebugLogging(I->c, (fmi3Boolean)(u8() & 1), n, u8() % 16 ? c2 : NULL));
    }
    }
}

static void opNull(void) {
    double y = 0.0;
    fmi3ValueReference vr = 1;
    fmi3FMUState s = NULL;
    fmi3Boolean b[3];
    int st;
    switch (u8() % 8) {
    case 0: st = fmi3DoStep(NULL, 0.0, 1e-3, fmi3True, &b[0], &b[1], &b[2], &y); break;
    case 1: st = fmi3GetFloat64(NULL, &vr, 1, &y, 1); break;
    case 2: st = fmi3SetFloat64(NULL, &vr, 1, &y, 1); break;
    case 3: st = fmi3Terminate(NULL); break;
    case 4: st = fmi3GetFMUState(NULL, &s); break;
    case 5: st = fmi3EnterStepMode(NULL); break;
    case 6: st = fmi3UpdateDiscreteStates(NULL, NULL, NULL, NULL, NULL, NULL, NULL); break;
    default: fmi3FreeInstance(NULL); st = fmi3Error;
    }
    if (st != fmi3Error) FAIL("a call with a NULL instance returned %d", st);
}

static void oneOp(void) {
    Inst *I = &inst[u8() % NINST];
    int status;
    bool permitted;
    const uint8_t op = u8() % 24;
    if (!I->c && op != 0 && op != 5 && op < 20) {
        if (op % 3 == 0) instantiate(I);
        else bringUp(I);
        return;
    }
    switch (op) {
    case 0: instantiate(I); break;
    case 1: dropInstance(I); break;
    case 2: case 3: {
        const double start = u8() % 4 ? 0.0 : value(), stop = value();
        const bool stopDefined = u8() & 1;
        CALL(I, "fmi3EnterInitializationMode", Instantiated, 2,
             fmi3EnterInitializationMode(I->c, fmi3True, 1e-6, start, (fmi3Boolean)stopDefined, stop));
        if (permitted && I->known) {
            const bool bad = !isfinite(start) || (stopDefined && !(stop >= start));
            if (bad != (status == fmi3Error))
                FAIL("fmi3EnterInitializationMode(%g, %g) returned %d", start, stop, status);
            if (status == fmi3OK) { I->state = InitializationMode; I->time = start; }
        }
        break;
    }
    case 4:
        CALL(I, "fmi3ExitInitializationMode", InitializationMode, 2, fmi3ExitInitializationMode(I->c));
        if (status == fmi3OK && permitted && I->known)
            I->state = I->cs && !I->eventMode ? StepMode : EventMode;
        break;
    case 5: bringUp(I); break;
    case 6: case 7: opSetReal(I); break;
    case 8: opGetReal(I); break;
    case 9: doStep(I, communicationPoint(I), stepSize()); break;
    case 10: case 11: {
        static const double H[4] = {1e-5, 1e-4, 1e-3, 5e-3};
        const double h = H[u8() % 4];
        const int n = 1 + u8() % 64;
        const fmi3ValueReference fc = (fmi3ValueReference)VR_FC;
        int k;
        for (k = 0; k < n && I->known && I->state == StepMode && I->cs && more(); k++) {
            const double f = (double)(int8_t)u8() * (u8() % 2 ? 2.0 : 50.0);
            if (fmi3SetFloat64(I->c, &fc, 1, &f, 1) != fmi3OK) FAIL("fmi3SetFloat64(F_c = %g)", f);
            doStep(I, I->time, h);
        }
        break;
    }
    case 12:
        CALL(I, "fmi3Terminate", EventMode | ContinuousTimeMode | StepMode | ErrorState, 2,
             fmi3Terminate(I->c));
        if (status == fmi3OK && permitted && I->known) I->state = Terminated;
        break;
    case 13:
        CALL(I, "fmi3Reset", ANY, 2, fmi3Reset(I->c));
        if (status == fmi3OK) { I->known = true; I->state = Instantiated; I->time = 0.0; }
        break;
    case 14: case 15: case 16: opState(I); break;
    case 17: case 18: opEvents(I); break;
    case 19: opOther(I); break;
    case 20: opNull(); break;
    default: opSetReal(I);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    int k;
    R.p = data; R.n = size; R.i = 0;
    inputStart = clock();
    memset(inst, 0, sizeof(inst));
    memset(states, 0, sizeof(states));
    nStale = 0; serSize = 0; serKnown = false;
    VR_TIME = variableIndex("time"); VR_X = variableIndex("x");
    VR_V = variableIndex("v"); VR_FC = variableIndex("F_c");
    while (more()) oneOp();
    if (size && data[0] & 1)
        for (k = 0; k < NSTATES; k++)
            if (states[k].p && inst[states[k].owner].c) {
                fmi3FreeFMUState(inst[states[k].owner].c, &states[k].p);
                states[k].p = NULL;
            }
    for (k = 0; k < NINST; k++) dropInstance(&inst[k]);
#ifdef FUZZ_WRAP_ALLOC
    if (liveBlocks != 0)
        FAIL("%ld blocks allocated by the FMU are still live after fmi3FreeInstance", liveBlocks);
#endif
    return 0;
}

/* ------------------------------------------------ regression cases */
/* The FMI 3 face of the bugs the fuzzer found (see fuzz_fmi2.c). */

#define REFUSES(call, needle)                                                   \
    do {                                                                        \
        const long before_ = nLogged;                                           \
        const fmi3Status st_ = (call);                                          \
        if (st_ != fmi3Error || nLogged == before_ || !strstr(lastMessage, needle)) \
            FAIL("%s: status %d, expected Error with a message containing '%s'", \
                 #call, st_, needle);                                           \
    } while (0)

static void regressions(void) {
    Inst J;
    fmi3FMUState s = NULL, copy;
    fmi3Byte buf[4096];
    VR_TIME = variableIndex("time"); VR_X = variableIndex("x");
    VR_V = variableIndex("v"); VR_FC = variableIndex("F_c");
    memset(&J, 0, sizeof(J));
    J.c = fmi3InstantiateCoSimulation("reg", INSTANTIATION_TOKEN, NULL, fmi3False, fmi3False,
                                      fmi3False, fmi3False, NULL, 0, &J, logMessage, NULL);
    CHECK(J.c != NULL);
    CHECK(fmi3EnterInitializationMode(J.c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK);
    CHECK(fmi3ExitInitializationMode(J.c) == fmi3OK);
    /* stale and foreign FMU state pointers are refused, not dereferenced */
    CHECK(fmi3GetFMUState(J.c, &s) == fmi3OK);
    copy = s;
    CHECK(fmi3FreeFMUState(J.c, &s) == fmi3OK && s == NULL);
    REFUSES(fmi3FreeFMUState(J.c, &copy), "not made by this instance");
    REFUSES(fmi3SetFMUState(J.c, copy), "not made by this instance");
    REFUSES(fmi3SetFMUState(J.c, (fmi3FMUState)buf), "not made by this instance");
    /* states still held are freed by fmi3FreeInstance */
    s = NULL;
    CHECK(fmi3GetFMUState(J.c, &s) == fmi3OK);
    s = NULL;
    CHECK(fmi3GetFMUState(J.c, &s) == fmi3OK);
    fmi3FreeInstance(J.c);
#ifdef FUZZ_WRAP_ALLOC
    if (liveBlocks != 0) FAIL("%ld blocks leaked by fmi3FreeInstance with states held", liveBlocks);
#endif
}
