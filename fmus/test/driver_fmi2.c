/*
 * driver_fmi2.c -- scripted FMI 2.0 call sequence against one model, built
 * with -fsanitize=address,undefined (cmake -DFMUS_SANITIZE=ON) and run by
 * tests/test_fmus_sanitizers.py.  Exercises every entry point, the refusals
 * of bad input, state get/set/serialize and contact-rich stepping.  Exit
 * code 0 when every expectation holds; the sanitizers abort on any memory
 * or undefined-behaviour error.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "config.h"

static int failures = 0, nLogged = 0;
static char lastMessage[2048];

#define EXPECT(cond)                                                              \
    do {                                                                          \
        if (!(cond)) {                                                            \
            fprintf(stderr, "FAILED %s:%d: %s (last log: %s)\n", __FILE__, __LINE__, \
                    #cond, lastMessage);                                          \
            failures++;                                                           \
        }                                                                         \
    } while (0)

/* a refused call: fmi2Error and a new log message containing `needle` */
#define REFUSED(call, needle)                                                     \
    do {                                                                          \
        int before = nLogged;                                                     \
        fmi2Status st_ = (call);                                                  \
        EXPECT(st_ == fmi2Error);                                                 \
        EXPECT(nLogged > before);                                                 \
        EXPECT(strstr(lastMessage, needle) != NULL);                              \
    } while (0)

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env; (void)name; (void)status; (void)category;
    va_start(args, message);
    vsnprintf(lastMessage, sizeof(lastMessage), message, args);
    va_end(args);
    nLogged++;
}

static void *allocate(size_t n, size_t size) { return calloc(n, size); }

static const fmi2CallbackFunctions callbacks = {logger, allocate, free, NULL, NULL};

static const fmi2ValueReference VR_X = 1, VR_V = 2, VR_FE = 3, VR_FC = 4, VR_M = 5,
                                VR_B = 6, VR_KE = 7, VR_BE = 8, VR_X0 = 9;

static void badInput(fmi2Component c) {
    const double nan = NAN, inf = INFINITY, zero = 0.0, minus = -1.0, one = 1.0;
    const fmi2ValueReference unknown = 999;
    fmi2Integer ival;
    double value;
    REFUSED(fmi2SetReal(c, &VR_M, 1, &zero), "M (vr 5) = 0");
    REFUSED(fmi2SetReal(c, &VR_M, 1, &minus), "M (vr 5) = -1");
    REFUSED(fmi2SetReal(c, &VR_B, 1, &minus), "b (vr 6) = -1");
    REFUSED(fmi2SetReal(c, &VR_KE, 1, &nan), "k_e (vr 7) = ");
    REFUSED(fmi2SetReal(c, &VR_BE, 1, &inf), "b_e (vr 8) = inf");
    REFUSED(fmi2SetReal(c, &VR_FC, 1, &nan), "F_c (vr 4)");
    REFUSED(fmi2SetReal(c, &unknown, 1, &one), "999");
    REFUSED(fmi2SetReal(c, &VR_X, 1, &one), "output");
    REFUSED(fmi2GetReal(c, &unknown, 1, &value), "999");
    REFUSED(fmi2GetInteger(c, &unknown, 1, &ival), "999");
    REFUSED(fmi2SetReal(c, NULL, 1, &one), "NULL");
    REFUSED(fmi2GetReal(c, &VR_X, 1, NULL), "NULL");
    REFUSED(fmi2SetDebugLogging(c, fmi2True, 1, (const fmi2String[]){"nonsense"}), "nonsense");
    EXPECT(fmi2GetReal(c, &VR_M, 1, &value) == fmi2OK && value == 1.0);  /* unchanged */
}

static double force(long k) { return 120.0 + 150.0 * sin(0.002 * (double)k) * ((k / 300) % 2 ? 1 : -1); }

static void coSimulation(void) {
    fmi2Component c;
    fmi2FMUstate s = NULL, s2 = NULL;
    size_t size = 0;
    fmi2Byte *bytes;
    const double x0 = -5e-4;
    double out[3], a[3], b[3], t = 0.0, h;
    long k;

    EXPECT(fmi2Instantiate("cs", fmi2CoSimulation, "{wrong}", "", &callbacks, 0, 0) == NULL);
    EXPECT(strstr(lastMessage, "{wrong}") != NULL);
    EXPECT(fmi2Instantiate("cs", (fmi2Type)7, INSTANTIATION_TOKEN, "", &callbacks, 0, 0) == NULL);
    EXPECT(fmi2Instantiate("cs", fmi2CoSimulation, INSTANTIATION_TOKEN, "", NULL, 0, 0) == NULL);
    c = fmi2Instantiate("cs", fmi2CoSimulation, INSTANTIATION_TOKEN, "", &callbacks, 0, 1);
    EXPECT(c != NULL);
    if (!c) return;
    EXPECT(strcmp(fmi2GetVersion(), "2.0") == 0);
    EXPECT(fmi2SetDebugLogging(c, fmi2True, 1, (const fmi2String[]){"logEvents"}) == fmi2OK);
    badInput(c);
    REFUSED(fmi2DoStep(c, 0.0, 1e-3, fmi2True), "fmi2DoStep");   /* before init */
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    EXPECT(fmi2SetReal(c, &VR_X0, 1, &x0) == fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
    EXPECT(fmi2GetReal(c, &VR_X, 1, out) == fmi2OK && out[0] == x0);
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
    REFUSED(fmi2SetReal(c, &VR_M, 1, &x0), "fixed parameter");

    /* fixed rate with contact, then variable steps, a zero step, a long step */
    for (k = 0; k < 3000; k++) {
        const double fc = force(k);
        h = k < 2000 ? 1e-5 : (k % 3 == 0 ? 0.0 : 1e-5 * (double)(1 + k % 7));
        EXPECT(fmi2SetReal(c, &VR_FC, 1, &fc) == fmi2OK);
        EXPECT(fmi2DoStep(c, t, h, fmi2True) == fmi2OK);
        t += h;
        if (k == 1500) {
            EXPECT(fmi2GetFMUstate(c, &s) == fmi2OK);
            EXPECT(fmi2GetFMUstate(c, &s) == fmi2OK);   /* reuse the same state */
        }
    }
    EXPECT(fmi2DoStep(c, t, 5e-2, fmi2True) == fmi2OK);
    t += 5e-2;
    {
        const fmi2ValueReference vr[3] = {VR_X, VR_V, VR_FE};
        EXPECT(fmi2GetReal(c, vr, 3, out) == fmi2OK);
        EXPECT(isfinite(out[0]) && isfinite(out[1]) && isfinite(out[2]));
    }
    REFUSED(fmi2DoStep(c, t + 1.0, 1e-5, fmi2True), "currentCommunicationPoint");
    REFUSED(fmi2DoStep(c, t, -1e-5, fmi2True), "communicationStepSize");
    {
        double tl;
        EXPECT(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &tl) == fmi2OK && tl == t);
    }

    /* state: restore, continue twice, compare; serialize round trip */
    EXPECT(fmi2SerializedFMUstateSize(c, s, &size) == fmi2OK && size > 0);
    bytes = (fmi2Byte *)malloc(size + 1);
    EXPECT(fmi2SerializeFMUstate(c, s, bytes + 1, size) == fmi2OK);   /* unaligned */
    REFUSED(fmi2SerializeFMUstate(c, s, bytes, size - 1), "too small");
    REFUSED(fmi2DeSerializeFMUstate(c, bytes + 1, size - 1, &s2), "expected");
    bytes[1] ^= 0x55;
    REFUSED(fmi2DeSerializeFMUstate(c, bytes + 1, size, &s2), "not a state");
    bytes[1] ^= 0x55;
    EXPECT(fmi2DeSerializeFMUstate(c, bytes + 1, size, &s2) == fmi2OK);
    for (int pass = 0; pass < 2; pass++) {
        double tt;
        const fmi2ValueReference vr[3] = {VR_X, VR_V, VR_FE};
        EXPECT(fmi2SetFMUstate(c, pass ? s2 : s) == fmi2OK);
        EXPECT(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &tt) == fmi2OK);
        for (k = 1501; k < 1800; k++) {
            const double fc = force(k);
            fmi2SetReal(c, &VR_FC, 1, &fc);
            EXPECT(fmi2DoStep(c, tt, 1e-5, fmi2True) == fmi2OK);
            tt += 1e-5;
        }
        EXPECT(fmi2GetReal(c, vr, 3, pass ? b : a) == fmi2OK);
    }
    EXPECT(memcmp(a, b, sizeof(a)) == 0);
    free(bytes);
    EXPECT(fmi2FreeFMUstate(c, &s) == fmi2OK && s == NULL);
    EXPECT(fmi2FreeFMUstate(c, &s2) == fmi2OK);
    EXPECT(fmi2Terminate(c) == fmi2OK);
    EXPECT(fmi2Reset(c) == fmi2OK);
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
    EXPECT(fmi2DoStep(c, 0.0, 1e-3, fmi2True) == fmi2OK);
    fmi2FreeInstance(c);
}

static void modelExchange(void) {
    fmi2Component c = fmi2Instantiate("me", fmi2ModelExchange, INSTANTIATION_TOKEN, "",
                                      &callbacks, 0, 0);
    fmi2EventInfo info;
    double x[NX], dx[NX], nom[NX], z[NZ], zOld, t = 0.0, fc = 50.0;
    fmi2Boolean enter, term;
    int k, events = 0;
    EXPECT(c != NULL);
    if (!c) return;
    badInput(c);
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
    EXPECT(fmi2SetReal(c, &VR_FC, 1, &fc) == fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
    EXPECT(fmi2NewDiscreteStates(c, &info) == fmi2OK && !info.newDiscreteStatesNeeded);
    EXPECT(fmi2EnterContinuousTimeMode(c) == fmi2OK);
    REFUSED(fmi2GetContinuousStates(c, x, NX + 1), "nx");
    REFUSED(fmi2DoStep(c, 0.0, 1e-3, fmi2True), "fmi2DoStep");
    EXPECT(fmi2GetNominalsOfContinuousStates(c, nom, NX) == fmi2OK);
    EXPECT(fmi2GetEventIndicators(c, z, NZ) == fmi2OK);
    zOld = z[0];
    /* explicit Euler at a tiny step: enough to cross the wall a few times */
    for (k = 0; k < 40000; k++) {
        const double h = 1e-6;
        int i;
        EXPECT(fmi2GetContinuousStates(c, x, NX) == fmi2OK);
        EXPECT(fmi2GetDerivatives(c, dx, NX) == fmi2OK);
        for (i = 0; i < NX; i++) x[i] += h * dx[i];
        t += h;
        EXPECT(fmi2SetTime(c, t) == fmi2OK);
        EXPECT(fmi2SetContinuousStates(c, x, NX) == fmi2OK);
        EXPECT(fmi2CompletedIntegratorStep(c, fmi2True, &enter, &term) == fmi2OK);
        EXPECT(fmi2GetEventIndicators(c, z, NZ) == fmi2OK);
        if ((z[0] > 0) != (zOld > 0)) {
            events++;
            EXPECT(fmi2EnterEventMode(c) == fmi2OK);
            EXPECT(fmi2NewDiscreteStates(c, &info) == fmi2OK);
            EXPECT(fmi2EnterContinuousTimeMode(c) == fmi2OK);
        }
        zOld = z[0];
        if (k == 20000) { fc = -200.0; fmi2SetReal(c, &VR_FC, 1, &fc); }
    }
    EXPECT(events >= 1);
    {
        fmi2FMUstate s = NULL;
        EXPECT(fmi2GetFMUstate(c, &s) == fmi2OK);
        EXPECT(fmi2SetFMUstate(c, s) == fmi2OK);
        EXPECT(fmi2FreeFMUstate(c, &s) == fmi2OK);
    }
    EXPECT(fmi2Terminate(c) == fmi2OK);
    fmi2FreeInstance(c);
}

int main(void) {
    coSimulation();
    modelExchange();
    fmi2FreeInstance(NULL);
    if (failures) {
        fprintf(stderr, "%s FMI 2.0 driver: %d expectations failed\n",
                MODEL_IDENTIFIER_STRING, failures);
        return 1;
    }
    printf("%s FMI 2.0 driver: all expectations met (%d log messages)\n",
           MODEL_IDENTIFIER_STRING, nLogged);
    return 0;
}
