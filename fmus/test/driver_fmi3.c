/*
 * driver_fmi3.c -- scripted FMI 3.0 call sequence against one model, built
 * with -fsanitize=address,undefined (cmake -DFMUS_SANITIZE=ON) and run by
 * tests/test_fmus_sanitizers.py: Co-Simulation with event mode and early
 * return, Model Exchange, FMU state, refusal of bad input.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "config.h"

static int failures = 0, nLogged = 0, nUpdates = 0;
static char lastMessage[2048];

#define EXPECT(cond)                                                              \
    do {                                                                          \
        if (!(cond)) {                                                            \
            fprintf(stderr, "FAILED %s:%d: %s (last log: %s)\n", __FILE__, __LINE__, \
                    #cond, lastMessage);                                          \
            failures++;                                                           \
        }                                                                         \
    } while (0)

#define REFUSED(call, needle)                                                     \
    do {                                                                          \
        int before = nLogged;                                                     \
        fmi3Status st_ = (call);                                                  \
        EXPECT(st_ == fmi3Error);                                                 \
        EXPECT(nLogged > before);                                                 \
        EXPECT(strstr(lastMessage, needle) != NULL);                              \
    } while (0)

static void logMessage(fmi3InstanceEnvironment env, fmi3Status status,
                       fmi3String category, fmi3String message) {
    (void)env; (void)status; (void)category;
    snprintf(lastMessage, sizeof(lastMessage), "%s", message);
    nLogged++;
}

static void update(fmi3InstanceEnvironment env, fmi3Float64 time, fmi3Boolean setRequested,
                   fmi3Boolean getAllowed, fmi3Boolean stepFinished, fmi3Boolean canReturn,
                   fmi3Boolean *earlyReturnRequested, fmi3Float64 *earlyReturnTime) {
    (void)env; (void)time; (void)setRequested; (void)getAllowed; (void)stepFinished;
    (void)canReturn; (void)earlyReturnTime;
    *earlyReturnRequested = fmi3False;
    nUpdates++;
}

static const fmi3ValueReference VR_X = 1, VR_V = 2, VR_FE = 3, VR_FC = 4, VR_M = 5,
                                VR_KE = 7, VR_X0 = 9;

static void coSimulation(void) {
    fmi3Instance c;
    fmi3FMUState s = NULL, s2 = NULL;
    fmi3Boolean event, term, early;
    fmi3Float64 last, t = 0.0, out[3];
    const fmi3ValueReference vr[3] = {VR_X, VR_V, VR_FE};
    const double x0 = -2e-4, bad = -3.0, nan = NAN;
    size_t size;
    fmi3Byte *bytes;
    int k, returns = 0;

    EXPECT(fmi3InstantiateCoSimulation("cs", "{wrong}", "", 0, 0, 1, 1, NULL, 0, NULL,
                                       logMessage, update) == NULL);
    EXPECT(fmi3InstantiateScheduledExecution("se", INSTANTIATION_TOKEN, "", 0, 0, NULL,
                                             logMessage, NULL, NULL, NULL) == NULL);
    c = fmi3InstantiateCoSimulation("cs", INSTANTIATION_TOKEN, "", 0, 0, fmi3True, fmi3True,
                                    NULL, 0, NULL, logMessage, update);
    EXPECT(c != NULL);
    if (!c) return;
    EXPECT(strcmp(fmi3GetVersion(), "3.0") == 0);
    REFUSED(fmi3SetFloat64(c, &VR_M, 1, &bad, 1), "M (vr 5) = -3");
    REFUSED(fmi3SetFloat64(c, &VR_KE, 1, &nan, 1), "k_e (vr 7)");
    REFUSED(fmi3SetFloat64(c, &VR_M, 1, &x0, 2), "nValues");
    REFUSED(fmi3GetFloat64(c, (const fmi3ValueReference[]){77}, 1, out, 1), "77");
    REFUSED(fmi3GetInt32(c, &VR_M, 1, NULL, 1), "unknown value reference");
    REFUSED(fmi3EnterConfigurationMode(c), "not provided");
    EXPECT(fmi3SetFloat64(c, &VR_X0, 1, &x0, 1) == fmi3OK);
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK);
    EXPECT(fmi3UpdateDiscreteStates(c, &event, &term, &early, &early, &event, &last) == fmi3OK);
    EXPECT(fmi3EnterStepMode(c) == fmi3OK);
    for (k = 0; k < 50; k++) {
        const double h = 1e-3, tEnd = (k + 1) * h;
        const double fc = (k % 2 ? -1.0 : 1.0) * (200.0 + 8.0 * k) + 40.0;
        EXPECT(fmi3SetFloat64(c, &VR_FC, 1, &fc, 1) == fmi3OK);
        for (;;) {
            EXPECT(fmi3DoStep(c, t, tEnd - t, fmi3True, &event, &term, &early, &last) == fmi3OK);
            t = last;
            if (!early) break;
            returns++;
            EXPECT(event);
            EXPECT(fmi3EnterEventMode(c) == fmi3OK);
            EXPECT(fmi3UpdateDiscreteStates(c, &event, &term, &early, &early, &event, &last) ==
                   fmi3OK);
            EXPECT(fmi3EnterStepMode(c) == fmi3OK);
        }
        EXPECT(t == tEnd || fabs(t - tEnd) < 1e-15);
        t = tEnd;
        if (k == 25) EXPECT(fmi3GetFMUState(c, &s) == fmi3OK);
    }
    EXPECT(returns > 0 && nUpdates == returns);
    EXPECT(fmi3GetFloat64(c, vr, 3, out, 3) == fmi3OK);
    EXPECT(fmi3SerializedFMUStateSize(c, s, &size) == fmi3OK);
    bytes = (fmi3Byte *)malloc(size);
    EXPECT(fmi3SerializeFMUState(c, s, bytes, size) == fmi3OK);
    EXPECT(fmi3DeserializeFMUState(c, bytes, size, &s2) == fmi3OK);
    REFUSED(fmi3DeserializeFMUState(c, bytes, size / 2, &s2), "expected");
    EXPECT(fmi3SetFMUState(c, s2) == fmi3OK);
    free(bytes);
    EXPECT(fmi3FreeFMUState(c, &s) == fmi3OK);
    EXPECT(fmi3FreeFMUState(c, &s2) == fmi3OK);
    EXPECT(fmi3Terminate(c) == fmi3OK);
    fmi3FreeInstance(c);
}

static void modelExchange(void) {
    fmi3Instance c = fmi3InstantiateModelExchange("me", INSTANTIATION_TOKEN, "", 0, 0, NULL,
                                                  logMessage);
    fmi3Boolean a, b, d, e, f;
    fmi3Float64 x[NX], dx[NX], z[NZ], zOld, t = 0.0, nextT, fc = 80.0;
    size_t n;
    int k, i, events = 0;
    EXPECT(c != NULL);
    if (!c) return;
    EXPECT(fmi3GetNumberOfContinuousStates(c, &n) == fmi3OK && n == NX);
    EXPECT(fmi3GetNumberOfEventIndicators(c, &n) == fmi3OK && n == NZ);
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK);
    EXPECT(fmi3SetFloat64(c, &VR_FC, 1, &fc, 1) == fmi3OK);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK);
    EXPECT(fmi3UpdateDiscreteStates(c, &a, &b, &d, &e, &f, &nextT) == fmi3OK);
    EXPECT(fmi3EnterContinuousTimeMode(c) == fmi3OK);
    REFUSED(fmi3EnterStepMode(c), "fmi3EnterStepMode");
    EXPECT(fmi3GetEventIndicators(c, z, NZ) == fmi3OK);
    zOld = z[0];
    for (k = 0; k < 30000; k++) {
        EXPECT(fmi3GetContinuousStates(c, x, NX) == fmi3OK);
        EXPECT(fmi3GetContinuousStateDerivatives(c, dx, NX) == fmi3OK);
        for (i = 0; i < NX; i++) x[i] += 1e-6 * dx[i];
        t += 1e-6;
        EXPECT(fmi3SetTime(c, t) == fmi3OK);
        EXPECT(fmi3SetContinuousStates(c, x, NX) == fmi3OK);
        EXPECT(fmi3CompletedIntegratorStep(c, fmi3True, &a, &b) == fmi3OK);
        EXPECT(fmi3GetEventIndicators(c, z, NZ) == fmi3OK);
        if ((z[0] > 0) != (zOld > 0)) {
            events++;
            EXPECT(fmi3EnterEventMode(c) == fmi3OK);
            EXPECT(fmi3UpdateDiscreteStates(c, &a, &b, &d, &e, &f, &nextT) == fmi3OK);
            EXPECT(fmi3EnterContinuousTimeMode(c) == fmi3OK);
        }
        zOld = z[0];
    }
    EXPECT(events >= 1);
    EXPECT(fmi3Terminate(c) == fmi3OK);
    EXPECT(fmi3Reset(c) == fmi3OK);
    fmi3FreeInstance(c);
}

int main(void) {
    coSimulation();
    modelExchange();
    fmi3FreeInstance(NULL);
    if (failures) {
        fprintf(stderr, "%s FMI 3.0 driver: %d expectations failed\n",
                MODEL_IDENTIFIER_STRING, failures);
        return 1;
    }
    printf("%s FMI 3.0 driver: all expectations met (%d log messages, %d early returns)\n",
           MODEL_IDENTIFIER_STRING, nLogged, nUpdates);
    return 0;
}
