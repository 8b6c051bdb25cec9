/*
 * fuzz_fmi2.c -- fuzz target: random FMI 2.0 call sequences (Co-Simulation
 * and Model Exchange) against one reference model, linked statically with
 * its sources and built with sanitizers by tests/test_fuzz_fmus.py.  The
 * script language, the oracles, the harness model with the FMU-state
 * operations and the driver are in fuzz_common.h.
 */
#include "fmi2Functions.h"

/* the FMI 2.0 names of what the shared harness in fuzz_common.h calls */
#define FMI_INSTANCE      fmi2Component
#define FMI_STATE         fmi2FMUstate
#define FMI_BYTE          fmi2Byte
#define FMI_FREE_INSTANCE fmi2FreeInstance
#define FMI_GET_STATE     fmi2GetFMUstate
#define FMI_SET_STATE     fmi2SetFMUstate
#define FMI_FREE_STATE    fmi2FreeFMUstate
#define FMI_STATE_SIZE    fmi2SerializedFMUstateSize
#define FMI_SERIALIZE     fmi2SerializeFMUstate
#define FMI_DESERIALIZE   fmi2DeSerializeFMUstate
#define FMI_GET_REAL      fmi2GetReal
#define FMI_GET_REALS(c, vr, n, y) fmi2GetReal(c, vr, n, y)
#define FUZZ_COUNTS_BLOCKS   /* every block allocated through the callbacks */
#include "fuzz_common.h"

/* ------------------------------------------------ allocation accounting */

static void *allocate(size_t n, size_t size) {
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (p) liveBlocks++;
    return p;
}

static void release(void *p) {
    if (p) liveBlocks--;
    free(p);
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char buf[2048];
    va_list args;
    (void)env;
    if (!name) FAIL("logger: instanceName is NULL");
    if (status < fmi2OK || status > fmi2Pending) FAIL("logger: illegal status %d", (int)status);
    if (!message) FAIL("logger: message is NULL");
    va_start(args, message);
    vsnprintf(buf, sizeof(buf), message, args);
    va_end(args);
    noteMessage(category, buf);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, allocate, release, NULL, NULL};
static const fmi2CallbackFunctions NO_LOGGER = {NULL, allocate, release, NULL, NULL};
static const fmi2CallbackFunctions NO_ALLOC = {logger, NULL, release, NULL, NULL};

static void instantiate(Inst *I) {
    static const char *names[] = {"fuzz", "", NULL, "a-longer instance name"};
    const uint8_t a = u8(), b = u8();
    const char *name = names[a % 4];
    const int g = (a >> 2) % 8;
    const char *guid = g == 0 ? "{00000000-wrong}" : g == 1 ? NULL : INSTANTIATION_TOKEN;
    const int type = b % 8 == 0 ? 7 : (b % 2 ? fmi2CoSimulation : fmi2ModelExchange);
    const fmi2CallbackFunctions *cb = (b >> 3) % 16 == 0 ? NULL : (b >> 3) % 16 == 1 ? &NO_ALLOC
                                      : (b >> 3) % 16 == 2 ? &NO_LOGGER : &CALLBACKS;
    const bool expectOk = name && name[0] && g > 1 && type != 7 &&
                          cb && cb->allocateMemory;
    const long before = nLogged;
    fmi2Component c;
    dropInstance(I);
    c = fmi2Instantiate(name, (fmi2Type)type, guid, "file:///nonexistent", cb, fmi2False,
                        (fmi2Boolean)(a >> 5 & 1));
    if (expectOk != (c != NULL))
        FAIL("fmi2Instantiate returned %p, expected %s", c, expectOk ? "an instance" : "NULL");
    if (!c && cb && cb->logger && cb->allocateMemory && nLogged == before)
        FAIL("fmi2Instantiate refused without a log message");
    if (!c) return;
    I->c = c;
    I->cs = type == fmi2CoSimulation;
    I->logs = cb->logger != NULL;
    I->known = true;
    I->state = Instantiated;
    I->time = 0.0;
}

static void bringUp(Inst *I) {
    int k, n;
    if (!I->c) {
        const bool cs = u8() % 4 != 0;
        I->c = fmi2Instantiate("up", cs ? fmi2CoSimulation : fmi2ModelExchange,
                               INSTANTIATION_TOKEN, "", &CALLBACKS, fmi2False, fmi2False);
        if (!I->c) FAIL("fmi2Instantiate failed");
        I->cs = cs; I->logs = true; I->known = true; I->state = Instantiated; I->time = 0.0;
    }
    if (fmi2SetupExperiment(I->c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK)
        I->time = I->start = 0.0;
    n = u8() % 4;
    for (k = 0; k < n; k++) {
        const fmi2ValueReference vr = valueReference();
        const double x = value();
        fmi2SetReal(I->c, &vr, 1, &x);
    }
    if (fmi2EnterInitializationMode(I->c) == fmi2OK) {
        I->state = InitializationMode;
        I->time = I->start;
    }
    /* refused e.g. for parameters that give a non-finite mode matrix: stays */
    if (fmi2ExitInitializationMode(I->c) == fmi2OK) I->state = I->cs ? StepMode : EventMode;
    if (!I->cs && fmi2EnterContinuousTimeMode(I->c) == fmi2OK && I->known)
        I->state = ContinuousTimeMode;
}

static void doStep(Inst *I, double cp, double h) {
    int status;
    bool permitted;
    const bool argBad = !isfinite(h) || h < 0 ||
                        !(fabs(cp - I->time) <= 1e-9 * fmax(1.0, fabs(I->time)));
    CALL(I, "fmi2DoStep", StepMode, 1, fmi2DoStep(I->c, cp, h, (fmi2Boolean)(u8() & 1)));
    if (!permitted || !I->known) return;
    if (I->limit) {   /* stepFailed after the travel limit: no more steps */
        if (status != fmi2Error) FAIL("fmi2DoStep after the travel limit returned %d", status);
        return;
    }
    if (argBad) {
        if (status != fmi2Error) FAIL("fmi2DoStep(cp %g, h %g) at t %g was not refused", cp, h, I->time);
        return;
    }
    if (status == fmi2OK) {
        I->time = cp + h;
        checkFinite(I);
    } else if (status == fmi2Discard) {   /* stopped at the travel limit */
        fmi2Boolean term = fmi2False;
        double last = NAN;
        if (fmi2GetBooleanStatus(I->c, fmi2Terminated, &term) != fmi2OK || term != fmi2True)
            FAIL("fmi2DoStep returned Discard, but fmi2Terminated is %d", (int)term);
        if (fmi2GetRealStatus(I->c, fmi2LastSuccessfulTime, &last) != fmi2OK ||
            !(last >= cp && last <= cp + h))
            FAIL("Discard at lastSuccessfulTime %.17g outside [%.17g, %.17g]", last, cp, cp + h);
        I->time = last;
        I->limit = true;
        checkFinite(I);
    } else if (status == fmi2Error) {
        I->state = ErrorState;   /* the FMU has taken the master's time cp */
        I->time = cp;
    } else {
        FAIL("fmi2DoStep returned %d", status);
    }
}

/* ------------------------------------------------------------ the ops */

static void opSetReal(Inst *I) {
    fmi2ValueReference vr[4];
    double x[4];
    const size_t n = u8() % 5;
    size_t k;
    bool expectOk = true;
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
        CALL(I, "fmi2SetReal", WRITABLE, 2,
             fmi2SetReal(I->c, nullVr ? NULL : vr, n, nullX ? NULL : x));
    }
    if (permitted && I->known && expectOk != (status == fmi2OK))
        FAIL("fmi2SetReal of %zu values returned %d, expected %s", n, status,
             expectOk ? "OK" : "Error");
}

static void opGetReal(Inst *I) {
    fmi2ValueReference vr[4];
    double y[4];
    const size_t n = u8() % 5;
    size_t k;
    bool expectOk = true;
    int status;
    bool permitted;
    const bool nullArgs = u8() % 16 == 0;
    for (k = 0; k < n; k++) {
        vr[k] = valueReference();
        expectOk = expectOk && variable(vr[k]) != NULL;
    }
    CALL(I, "fmi2GetReal", ANY, 2, fmi2GetReal(I->c, nullArgs ? NULL : vr, n, nullArgs ? NULL : y));
    if (!permitted || !I->known) return;
    if (n > 0 && nullArgs) expectOk = false;
    if (expectOk != (status == fmi2OK))
        FAIL("fmi2GetReal of %zu references returned %d, expected %s", n, status,
             expectOk ? "OK" : "Error");
    if (status == fmi2OK)
        for (k = 0; k < n; k++)
            if ((int)vr[k] == VR_TIME && y[k] != I->time)
                FAIL("time = %.17g, but the master is at %.17g", y[k], I->time);
}

static void opME(Inst *I) {
    int status;
    bool permitted;
    double x[8], t;
    fmi2EventInfo info;
    fmi2Boolean enter, term;
    size_t nx = u8() % 8 == 0 ? (size_t)(u8() % 8) : (size_t)NX;
    const bool null = u8() % 16 == 0;
    size_t k;
    switch (u8() % 10) {
    case 0:
        CALL(I, "fmi2EnterEventMode", EventMode | ContinuousTimeMode, 0, fmi2EnterEventMode(I->c));
        if (status == fmi2OK && permitted && I->known) I->state = EventMode;
        break;
    case 1:
        CALL(I, "fmi2NewDiscreteStates", EventMode, 0,
             fmi2NewDiscreteStates(I->c, null ? NULL : &info));
        break;
    case 2:
        CALL(I, "fmi2EnterContinuousTimeMode", EventMode, 0, fmi2EnterContinuousTimeMode(I->c));
        if (status == fmi2OK && permitted && I->known) I->state = ContinuousTimeMode;
        break;
    case 3:
        CALL(I, "fmi2CompletedIntegratorStep", ContinuousTimeMode, 0,
             fmi2CompletedIntegratorStep(I->c, fmi2True, null ? NULL : &enter, &term));
        break;
    case 4:
        t = u8() % 2 ? I->time + 1e-3 : value();
        CALL(I, "fmi2SetTime", Instantiated | InitializationMode | EventMode | ContinuousTimeMode,
             0, fmi2SetTime(I->c, t));
        if (permitted && I->known && !isfinite(t) && status != fmi2Error)
            FAIL("fmi2SetTime(%g) accepted", t);
        if (status == fmi2OK && permitted && I->known) I->time = t;
        break;
    case 5:
        for (k = 0; k < 8; k++) x[k] = value();
        CALL(I, "fmi2SetContinuousStates", ContinuousTimeMode | EventMode, 0,
             fmi2SetContinuousStates(I->c, null ? NULL : x, nx));
        break;
    case 6:
        CALL(I, "fmi2GetContinuousStates", POST_INIT | InitializationMode, 0,
             fmi2GetContinuousStates(I->c, null ? NULL : x, nx));
        break;
    case 7:
        CALL(I, "fmi2GetDerivatives", POST_INIT | InitializationMode, 0,
             fmi2GetDerivatives(I->c, null ? NULL : x, nx));
        break;
    case 8:
        CALL(I, "fmi2GetEventIndicators", POST_INIT | InitializationMode, 0,
             fmi2GetEventIndicators(I->c, null ? NULL : x, u8() % 8 ? (size_t)NZ : nx));
        break;
    default:
        CALL(I, "fmi2GetNominalsOfContinuousStates", ANY, 0,
             fmi2GetNominalsOfContinuousStates(I->c, null ? NULL : x, nx));
    }
}

static void opOther(Inst *I) {
    int status;
    bool permitted;
    fmi2ValueReference vr[2] = {valueReference(), valueReference()};
    const size_t n = u8() % 3;
    fmi2Integer iv[2];
    fmi2Boolean bv[2];
    fmi2String sv[2] = {"a", "b"};
    fmi2Status st;
    double r;
    fmi2Integer order[2] = {1, 1};
    const fmi2StatusKind kind = (fmi2StatusKind)(u8() % 5);
    (void)permitted;
    switch (u8() % 14) {
    case 0: CALL(I, "fmi2GetInteger", ANY, 2, fmi2GetInteger(I->c, vr, n, iv)); break;
    case 1: CALL(I, "fmi2GetBoolean", ANY, 2, fmi2GetBoolean(I->c, vr, n, bv)); break;
    case 2: CALL(I, "fmi2GetString", ANY, 2, fmi2GetString(I->c, vr, n, sv)); break;
    case 3: CALL(I, "fmi2SetInteger", ANY, 2, fmi2SetInteger(I->c, vr, n, iv)); break;
    case 4: CALL(I, "fmi2SetBoolean", ANY, 2, fmi2SetBoolean(I->c, vr, n, bv)); break;
    case 5: CALL(I, "fmi2SetString", ANY, 2, fmi2SetString(I->c, vr, n, sv)); break;
    case 6: CALL(I, "fmi2GetStatus", StepMode | Terminated | ErrorState, 2,
                 fmi2GetStatus(I->c, kind, u8() % 8 ? &st : NULL)); break;
    case 7: CALL(I, "fmi2GetRealStatus", StepMode | Terminated | ErrorState, 2,
                 fmi2GetRealStatus(I->c, kind, &r));
            if (status == fmi2OK && I->known && kind == fmi2LastSuccessfulTime && r != I->time)
                FAIL("lastSuccessfulTime %.17g, master at %.17g", r, I->time);
            break;
    case 8: CALL(I, "fmi2GetBooleanStatus", StepMode | Terminated | ErrorState, 2,
                 fmi2GetBooleanStatus(I->c, kind, bv)); break;
    case 9: CALL(I, "fmi2CancelStep", StepMode, 2, fmi2CancelStep(I->c)); break;
    case 10: CALL(I, "fmi2SetRealInputDerivatives", ANY, 2,
                  fmi2SetRealInputDerivatives(I->c, vr, n, order, &r)); break;
    case 11: CALL(I, "fmi2GetRealOutputDerivatives", ANY, 2,
                  fmi2GetRealOutputDerivatives(I->c, vr, n, order, &r)); break;
    case 12: CALL(I, "fmi2GetDirectionalDerivative", ANY, 2,
                  fmi2GetDirectionalDerivative(I->c, vr, n, vr, n, &r, &r)); break;
    default: {
        static const char *cats[] = {"logEvents", "logStatusError", "nonsense", NULL};
        const fmi2String c2[2] = {cats[u8() % 4], cats[u8() % 4]};
        CALL(I, "fmi2SetDebugLogging", ANY, 2,
             fmi2SetDebugLogging(I->c, (fmi2Boolean)(u8() & 1), n, u8() % 16 ? c2 : NULL));
    }
    }
}

/* NULL instance: every function must refuse it without touching memory */
static void opNull(void) {
    double y = 0.0;
    fmi2ValueReference vr = 1;
    fmi2FMUstate s = NULL;
    int st = fmi2OK;
    switch (u8() % 8) {
    case 0: st = fmi2DoStep(NULL, 0.0, 1e-3, fmi2True); break;
    case 1: st = fmi2GetReal(NULL, &vr, 1, &y); break;
    case 2: st = fmi2SetReal(NULL, &vr, 1, &y); break;
    case 3: st = fmi2Terminate(NULL); break;
    case 4: st = fmi2GetFMUstate(NULL, &s); break;
    case 5: st = fmi2ExitInitializationMode(NULL); break;
    case 6: st = fmi2NewDiscreteStates(NULL, NULL); break;
    default: fmi2FreeInstance(NULL); st = fmi2Error;
    }
    if (st != fmi2Error) FAIL("a call with a NULL instance returned %d", st);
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
    case 2: {
        const double start = u8() % 4 ? 0.0 : value(), stop = value();
        const bool stopDefined = u8() & 1;
        CALL(I, "fmi2SetupExperiment", Instantiated, 2,
             fmi2SetupExperiment(I->c, fmi2True, 1e-6, start, (fmi2Boolean)stopDefined, stop));
        if (permitted && I->known) {
            const bool bad = !isfinite(start) || (stopDefined && !(stop >= start));
            if (bad != (status == fmi2Error)) FAIL("fmi2SetupExperiment(%g, %g) returned %d", start, stop, status);
            if (status == fmi2OK) I->time = I->start = start;
        }
        break;
    }
    case 3:
        CALL(I, "fmi2EnterInitializationMode", Instantiated, 2, fmi2EnterInitializationMode(I->c));
        if (status == fmi2OK && permitted && I->known) {
            I->state = InitializationMode;
            I->time = I->start;
        }
        break;
    case 4:
        CALL(I, "fmi2ExitInitializationMode", InitializationMode, 2,
             fmi2ExitInitializationMode(I->c));
        if (status == fmi2OK && permitted && I->known) I->state = I->cs ? StepMode : EventMode;
        break;
    case 5: bringUp(I); break;
    case 6: case 7: opSetReal(I); break;
    case 8: opGetReal(I); break;
    case 9: doStep(I, communicationPoint(I), stepSize()); break;
    case 10: case 11: {   /* a fixed-rate run with a varying force */
        static const double H[4] = {1e-5, 1e-4, 1e-3, 5e-3};
        const double h = H[u8() % 4];
        const int n = 1 + u8() % 64;
        const fmi2ValueReference fc = (fmi2ValueReference)VR_FC;
        int k;
        for (k = 0; k < n && I->known && I->state == StepMode && I->cs && !I->limit && more();
             k++) {
            const double f = (double)(int8_t)u8() * (u8() % 2 ? 2.0 : 50.0);
            if (fmi2SetReal(I->c, &fc, 1, &f) != fmi2OK) FAIL("fmi2SetReal(F_c = %g)", f);
            doStep(I, I->time, h);
        }
        break;
    }
    case 12:
        CALL(I, "fmi2Terminate", EventMode | ContinuousTimeMode | StepMode | ErrorState, 2,
             fmi2Terminate(I->c));
        if (status == fmi2OK && permitted && I->known) I->state = Terminated;
        break;
    case 13:
        CALL(I, "fmi2Reset", ANY, 2, fmi2Reset(I->c));
        if (status == fmi2OK) {
            I->known = true; I->state = Instantiated; I->time = I->start = 0.0;
            I->limit = false;
        }
        break;
    case 14: case 15: case 16: opState(I); break;
    case 17: opME(I); break;
    case 18: opOther(I); break;
    case 19: opNull(); break;
    default: opSetReal(I);
    }
}

/* ------------------------------------------------ regression cases */
/* Bugs the fuzzer found, as readable call sequences (the inputs that found
   them are in fmus/test/fuzz_corpus/). */

static fmi2Component upCs(const char *pars[], const double vals[], int n) {
    fmi2Component c = fmi2Instantiate("reg", fmi2CoSimulation, INSTANTIATION_TOKEN, "",
                                      &CALLBACKS, fmi2False, fmi2False);
    int k;
    CHECK(c != NULL);
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    for (k = 0; k < n; k++) {
        const int vr = variableIndex(pars[k]);
        if (vr >= 0) {
            const fmi2ValueReference r = (fmi2ValueReference)vr;
            CHECK(fmi2SetReal(c, &r, 1, &vals[k]) == fmi2OK);
        }
    }
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK);
    CHECK(fmi2ExitInitializationMode(c) == fmi2OK);
    return c;
}

static void regressions(void) {
    fmi2Component c;
    fmi2FMUstate s = NULL, copy, d = NULL;
    fmi2Byte buf[4096];
    size_t size = 0;
    clock_t t0;
    findVariables();

    /* 1. leak: FMU states the master still holds are freed by fmi2FreeInstance */
    c = upCs(NULL, NULL, 0);
    CHECK(fmi2GetFMUstate(c, &s) == fmi2OK);
    s = NULL;
    CHECK(fmi2GetFMUstate(c, &s) == fmi2OK);
    fmi2FreeInstance(c);
    if (liveBlocks != 0) FAIL("%ld blocks leaked by fmi2FreeInstance with states held", liveBlocks);

    /* 2. double free / use after free: a freed (stale) or foreign FMU state
          pointer is refused, not dereferenced */
    c = upCs(NULL, NULL, 0);
    s = NULL;
    CHECK(fmi2GetFMUstate(c, &s) == fmi2OK);
    copy = s;
    CHECK(fmi2FreeFMUstate(c, &s) == fmi2OK && s == NULL);
    REFUSES(fmi2FreeFMUstate(c, &copy), "not made by this instance");
    REFUSES(fmi2SetFMUstate(c, copy), "not made by this instance");
    REFUSES(fmi2GetFMUstate(c, &copy), "not made by this instance");
    REFUSES(fmi2SerializeFMUstate(c, copy, buf, sizeof(buf)), "not made by this instance");
    REFUSES(fmi2SetFMUstate(c, (fmi2FMUstate)buf), "not made by this instance");

    /* 3. corrupt serialized state: bool, enum and parameter fields are
          checked before use (UBSan: load of an invalid bool/enum value) */
    s = NULL;
    CHECK(fmi2GetFMUstate(c, &s) == fmi2OK);
    CHECK(fmi2SerializedFMUstateSize(c, s, &size) == fmi2OK && size <= sizeof(buf));
    CHECK(fmi2SerializeFMUstate(c, s, buf, size) == fmi2OK);
    {
        const size_t body = size - sizeof(Snapshot);
        fmi2Byte bad[4096];
        const double nan = NAN, zero = 0.0;
        const unsigned int weird = 0x300u;
        memcpy(bad, buf, size);
        bad[body + offsetof(Snapshot, modeValid)] = 7;
        REFUSES(fmi2DeSerializeFMUstate(c, bad, size, &d), "corrupt state");
        memcpy(bad, buf, size);
        memcpy(bad + body + offsetof(Snapshot, state), &weird, sizeof(weird));
        REFUSES(fmi2DeSerializeFMUstate(c, bad, size, &d), "corrupt state");
        memcpy(bad, buf, size);
        memcpy(bad + body + offsetof(Snapshot, d) + offsetof(ModelData, M), &zero, sizeof(zero));
        REFUSES(fmi2DeSerializeFMUstate(c, bad, size, &d), "M = 0");
        memcpy(bad, buf, size);
        memcpy(bad + body + offsetof(Snapshot, time), &nan, sizeof(nan));
        REFUSES(fmi2DeSerializeFMUstate(c, bad, size, &d), "corrupt state");
        CHECK(d == NULL);
        CHECK(fmi2DeSerializeFMUstate(c, buf, size, &d) == fmi2OK && d != NULL);
    }
    fmi2FreeInstance(c);   /* frees s and d */
    CHECK(liveBlocks == 0);

    /* 4. float-cast overflow in expm: a tiny mass makes the free-motion
          flow nilpotent (rate bound 0, one sub-interval) and A h overflow */
    {
        const char *p[5] = {"M", "k_e", "b_e", "k_t", "b_t"};
        const double v[5] = {1e-308, 1e-300, 1e-300, 1e-300, 0.0};
        const fmi2ValueReference fc = (fmi2ValueReference)VR_FC;
        const double f = 1.0;
        c = upCs(p, v, 5);
        CHECK(fmi2SetReal(c, &fc, 1, &f) == fmi2OK);
        REFUSES(fmi2DoStep(c, 0.0, 1e3, fmi2True), "DoStep");
        fmi2FreeInstance(c);
    }

    /* 5. hang: a stiff contact (tiny mass) and a long step are refused
          quickly instead of taking ~10^8 sub-intervals */
    {
        const char *p[3] = {"M", "x0", "x_t0"};
        const double v[3] = {1e-8, 0.01, 0.01};
        c = upCs(p, v, 3);
        t0 = clock();
        REFUSES(fmi2DoStep(c, 0.0, 0.02, fmi2True), "sub-intervals");
        if ((double)(clock() - t0) / CLOCKS_PER_SEC > 1.0) FAIL("refusing a long step took > 1 s");
        fmi2FreeInstance(c);
    }
    CHECK(liveBlocks == 0);

    /* 6. travel limit: the step that reaches |x| = x_limit returns Discard
          with fmi2Terminated, the time there; later steps are refused */
    {
        const char *p[1] = {"x_limit"};
        const double v[1] = {0.02};
        const fmi2ValueReference fc = (fmi2ValueReference)VR_FC;
        const double f = -10.0;
        fmi2Boolean term = fmi2False;
        double last = 0.0;
        fmi2Status st = fmi2OK;
        int k;
        c = upCs(p, v, 1);
        CHECK(fmi2SetReal(c, &fc, 1, &f) == fmi2OK);
        for (k = 0; k < 100 && st == fmi2OK; k++) st = fmi2DoStep(c, k * 1e-3, 1e-3, fmi2True);
        CHECK(st == fmi2Discard);
        CHECK(fmi2GetBooleanStatus(c, fmi2Terminated, &term) == fmi2OK && term == fmi2True);
        CHECK(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last) == fmi2OK);
        CHECK(last > (k - 1) * 1e-3 && last < k * 1e-3);
        REFUSES(fmi2DoStep(c, last, 1e-3, fmi2True), "asked to terminate");
        CHECK(fmi2Terminate(c) == fmi2OK);
        fmi2FreeInstance(c);
    }
    CHECK(liveBlocks == 0);
}
