/*
 * fuzz_fmi3.c -- fuzz target: random FMI 3.0 call sequences (Co-Simulation
 * with and without event mode, early return and intermediate update, and
 * Model Exchange) against one reference model, linked statically with its
 * sources and built with sanitizers by tests/test_fuzz_fmus.py.  The script
 * language, the oracles, the harness model with the FMU-state operations
 * and the driver are in fuzz_common.h.
 */
#include "fmi3Functions.h"

/* the FMI 3.0 names of what the shared harness in fuzz_common.h calls */
#define FMI_INSTANCE      fmi3Instance
#define FMI_STATE         fmi3FMUState
#define FMI_BYTE          fmi3Byte
#define FMI_FREE_INSTANCE fmi3FreeInstance
#define FMI_GET_STATE     fmi3GetFMUState
#define FMI_SET_STATE     fmi3SetFMUState
#define FMI_FREE_STATE    fmi3FreeFMUState
#define FMI_STATE_SIZE    fmi3SerializedFMUStateSize
#define FMI_SERIALIZE     fmi3SerializeFMUState
#define FMI_DESERIALIZE   fmi3DeserializeFMUState
#define FMI_GET_REAL      fmi3GetFloat64
#define FMI_GET_REALS(c, vr, n, y) fmi3GetFloat64(c, vr, n, y, n)
#ifdef FUZZ_WRAP_ALLOC
#define FUZZ_COUNTS_BLOCKS   /* every block the FMU callocs (see below) */
#endif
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
    if (I->limit && nul != 0) {   /* after the travel limit: no more steps */
        if (status != fmi3Error || !term)
            FAIL("fmi3DoStep after the travel limit returned %d, terminateSimulation %d",
                 status, (int)term);
        return;
    }
    if (argBad) {
        if (status != fmi3Error) FAIL("fmi3DoStep(cp %g, h %g) at t %g was not refused", cp, h, I->time);
        return;
    }
    if (status == fmi3OK) {
        if (!early && !term && last != cp + h)
            FAIL("lastSuccessfulTime %.17g, expected %.17g", last, cp + h);
        if ((early || term) && !(last >= cp && last <= cp + h))
            FAIL("%s at %.17g outside [%.17g, %.17g]", early ? "early return" : "terminate",
                 last, cp, cp + h);
        if (term) I->limit = true;   /* stopped at the travel limit */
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
        CALL(I, "fmi3SetFloat64", WRITABLE, 2,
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
        CALL(I, "fmi3GetContinuousStates", POST_INIT | InitializationMode, 0,
             fmi3GetContinuousStates(I->c, null ? NULL : x, nx));
        break;
    case 8:
        CALL(I, "fmi3GetContinuousStateDerivatives", POST_INIT | InitializationMode, 0,
             fmi3GetContinuousStateDerivatives(I->c, null ? NULL : x, nx));
        break;
    case 9:
        CALL(I, "fmi3GetEventIndicators", POST_INIT | InitializationMode, 0,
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
    case 5: CALL(I, "fmi3SetInt32", WRITABLE, 2, fmi3SetInt32(I->c, vr, n, v.i, n)); break;
    case 6: CALL(I, "fmi3SetString", WRITABLE, 2, fmi3SetString(I->c, vr, n, v.s, n)); break;
    case 7: CALL(I, "fmi3SetBoolean", WRITABLE, 2, fmi3SetBoolean(I->c, vr, n, v.b, n)); break;
    case 8: CALL(I, "fmi3GetBinary", ANY, 2, fmi3GetBinary(I->c, vr, n, sizes, v.bin, n)); break;
    case 9: CALL(I, "fmi3SetBinary", WRITABLE, 2,
                 fmi3SetBinary(I->c, vr, n, sizes, (const fmi3Binary *)v.bin, n)); break;
    case 10: CALL(I, "fmi3GetClock", ANY, 2, fmi3GetClock(I->c, vr, n, v.c)); break;
    case 11: CALL(I, "fmi3SetClock", WRITABLE, 2, fmi3SetClock(I->c, vr, n, v.c)); break;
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
    Inst *I = pick();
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
        for (k = 0; k < n && I->known && I->state == StepMode && I->cs && !I->limit && more();
             k++) {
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
        if (status == fmi3OK) {
            I->known = true; I->state = Instantiated; I->time = 0.0; I->limit = false;
        }
        break;
    case 14: case 15: case 16: opState(I); break;
    case 17: case 18: opEvents(I); break;
    case 19: opOther(I); break;
    case 20: opNull(); break;
    default: opSetReal(I);
    }
}

/* ------------------------------------------------ regression cases */
/* The FMI 3 face of the bugs the fuzzer found (see fuzz_fmi2.c). */

static void regressions(void) {
    Inst J;
    fmi3FMUState s = NULL, copy;
    fmi3Byte buf[4096];
    findVariables();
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
    /* travel limit: terminateSimulation at |x| = x_limit, lastSuccessfulTime
       there (earlyReturn only when allowed); later steps are refused */
    {
        const fmi3ValueReference lim = (fmi3ValueReference)variableIndex("x_limit");
        const fmi3ValueReference fc = (fmi3ValueReference)VR_FC;
        const double x_limit = 0.02, f = -10.0;
        fmi3Boolean ev = fmi3False, term = fmi3False, early = fmi3False;
        double last = 0.0;
        int k, allow;
        for (allow = 0; allow < 2; allow++) {
            memset(&J, 0, sizeof(J));
            ev = term = early = fmi3False;
            J.c = fmi3InstantiateCoSimulation("reg", INSTANTIATION_TOKEN, NULL, fmi3False,
                                              fmi3False, fmi3False, (fmi3Boolean)allow, NULL, 0,
                                              &J, logMessage, NULL);
            CHECK(J.c != NULL);
            CHECK(fmi3SetFloat64(J.c, &lim, 1, &x_limit, 1) == fmi3OK);
            CHECK(fmi3EnterInitializationMode(J.c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK);
            CHECK(fmi3ExitInitializationMode(J.c) == fmi3OK);
            CHECK(fmi3SetFloat64(J.c, &fc, 1, &f, 1) == fmi3OK);
            for (k = 0; k < 100 && !term; k++)
                CHECK(fmi3DoStep(J.c, k * 1e-3, 1e-3, fmi3True, &ev, &term, &early, &last) ==
                      fmi3OK);
            CHECK(term && (bool)early == (bool)allow && !ev);
            CHECK(last > (k - 1) * 1e-3 && last < k * 1e-3);
            REFUSES(fmi3DoStep(J.c, last, 1e-3, fmi3True, &ev, &term, &early, &last),
                    "asked to terminate");
            CHECK(fmi3Terminate(J.c) == fmi3OK);
            fmi3FreeInstance(J.c);
        }
    }
}
