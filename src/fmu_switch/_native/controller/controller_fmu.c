/*
 * controller_fmu.c -- the switched controller (3a)/(3b) of Heck et al. as an
 * FMI 2.0 or FMI 3.0 Co-Simulation FMU, in C (fmu_switch.native_controller).
 *
 * One source for both FMI versions: compiled with -DFMI_VERSION=2 or 3 and
 * the generated controller_config.h, which holds the law (the C that
 * fmu_switch.fastpath generates from fmu_switch/controller.py, or a user's
 * law from fastpath.user_law_c), the variables' start values, the build-time
 * values of ke_hat, be_hat, h, t0, the variant and the instantiation token.
 * The reference (4) at the samples t_k = t0 + k h, k = 0 .. N_ROWS - 1, is
 * resources/reference.bin, computed by fmu_switch.trajectory (exact at the
 * samples; the last row is at or after the trajectory's last knot, where it
 * holds its end values, so it serves every later sample).
 *
 * Semantics, as the pythonfmu controller (fmu_switch.controller_fmu):
 *  - sample k = nearbyint((t - t0) / h) (round half to even, as Python's round);
 *  - feedthrough: F_c = law(inputs now, reference at sample k), computed when read;
 *  - delay 1: doStep(t_k, H) computes F_c from the inputs present then and the
 *    reference at sample k + 1 and holds it; before the first step (and during
 *    initialisation) F_c is the law at the current sample, as feedthrough.
 *
 * Compile without FMA contraction (-ffp-contract=off): every operation of the
 * law rounds as in Python/numpy, so the outputs are the pythonfmu FMU's bit for bit.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if FMI_VERSION == 2
#include "fmi2Functions.h"
#elif FMI_VERSION == 3
#include "fmi3Functions.h"
#else
#error "compile with -DFMI_VERSION=2 or -DFMI_VERSION=3"
#endif

#include "controller_config.h"

/* value references (the same in both versions; FMI 3.0 adds time) */
enum { VR_X, VR_V, VR_FE, VR_FC, VR_XD, VR_DXD, VR_DDXD, VR_FD, VR_MA, VR_KP, VR_KD, VR_KF, VR_BF,
       VR_KE, VR_BE, VR_H, VR_T0, N_VARS, VR_TIME = N_VARS };

#if FMI_VERSION == 2
typedef fmi2CallbackLogger Logger;
#else
typedef fmi3LogMessageCallback Logger;
#endif

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } State;
typedef enum { S_OK, S_WARNING, S_DISCARD, S_ERROR, S_FATAL } Status;   /* = fmi2Status = fmi3Status */

typedef struct {
    double var[N_VARS];
    double *table;              /* N_ROWS x (x_d, dx_d, ddx_d, F_d) */
    long long k;                /* current sample */
    double time;                /* last communication point reached */
    double start_time;
    double held;                /* F_c of the delay variant, after the first step */
    int have_held;
    State state;
    int logging;
    char *name;
    Logger logger;
    void *env;
} Controller;

static void log_message(Controller *c, Status status, const char *category, const char *fmt, ...) {
    char text[512];
    va_list args;
    if (!c || !c->logger || (status == S_OK && !c->logging)) return;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
#if FMI_VERSION == 2
    c->logger(c->env, c->name, (fmi2Status)status, category, "%s", text);
#else
    c->logger(c->env, (fmi3Status)status, category, text);
#endif
}

static Status fail(Controller *c, const char *fmt, const char *fn, const char *detail) {
    log_message(c, S_ERROR, "logStatusError", fmt, fn, detail);
    return S_ERROR;
}

/* ---------------------------------------------------------------- the law and the reference */

static const double *reference(const Controller *c, long long k) {
    /* rows past the table: the trajectory holds the value of its last row; k < 0 is refused before */
    if (k >= FMU_SWITCH_N_ROWS) k = FMU_SWITCH_N_ROWS - 1;
    return c->table + 4 * k;
}

static double law_at(const Controller *c, long long k) {
    const double *V = c->var, *r = reference(c, k);
#ifdef FMU_SWITCH_USER_LAW
    return fmu_switch_user(fmu_switch_p, V[VR_X], V[VR_V], V[VR_FE], r[0], r[1], r[2], r[3]);
#else
    if (FMU_SWITCH_SWITCH_ON_FE ? V[VR_FE] > 0.0 : V[VR_X] > 0.0)
        return fmu_switch_force(V[VR_V], V[VR_FE], r[3], V[VR_KF], V[VR_BF]);                    /* (3b) */
    return fmu_switch_motion(V[VR_X], V[VR_V], r[0], r[1], r[2], V[VR_MA], V[VR_KP], V[VR_KD]);  /* (3a) */
#endif
}

static double F_c(const Controller *c) {
    if (FMU_SWITCH_FEEDTHROUGH || c->state == ST_INSTANTIATED || c->state == ST_INIT || !c->have_held)
        return law_at(c, c->k);
    return c->held;
}

static long long sample_at(const Controller *c, double t) {
    return (long long)nearbyint((t - c->var[VR_T0]) / c->var[VR_H]);
}

/* ---------------------------------------------------------------- instance */

static char *decoded_path(const char *location) {
    /* FMI 2.0: a file URI (file:///dir, file://localhost/dir, file:/dir), percent-encoded;
       FMI 3.0: a native path. Either way the folder, without a trailing slash. */
    size_t n = strlen(location), i, j = 0;
    char *out = (char *)malloc(n + 1);
    const char *p = location;
    if (!out) return NULL;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file:///", 8) == 0) p += 7;
    else if (strncmp(p, "file:/", 6) == 0) p += 5;
    n = strlen(p);
    for (i = 0; i < n; i++) {
        if (p[i] == '%' && i + 2 < n) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            out[j++] = (char)strtol(hex, NULL, 16);
            i += 2;
        } else {
            out[j++] = p[i];
        }
    }
    while (j > 1 && (out[j - 1] == '/' || out[j - 1] == '\\')) j--;
    out[j] = 0;
#ifdef _WIN32
    if (out[0] == '/' && out[1] && out[2] == ':') memmove(out, out + 1, j);   /* file:///C:/dir */
#endif
    return out;
}

static int load_table(Controller *c, const char *location) {
    static const char magic[8] = {'F', 'M', 'U', 'S', 'W', 'R', 'E', 'F'};
    char head[16];
    uint64_t rows;
    FILE *f;
    char *folder, *file;
    size_t want = (size_t)4 * FMU_SWITCH_N_ROWS;
    if (!location || !*location) {
        log_message(c, S_ERROR, "logStatusError", "instantiate: no resource location (the reference table "
                    "is resources/reference.bin)");
        return 0;
    }
    folder = decoded_path(location);
    if (!folder) return 0;
    file = (char *)malloc(strlen(folder) + 32);
    if (!file) { free(folder); return 0; }
    sprintf(file, "%s/reference.bin", folder);
    free(folder);
    f = fopen(file, "rb");
    if (!f) {
        log_message(c, S_ERROR, "logStatusError", "instantiate: cannot open the reference table %s", file);
        free(file);
        return 0;
    }
    c->table = (double *)malloc(want * sizeof(double));
    rows = 0;
    if (!c->table || fread(head, 1, 16, f) != 16 || memcmp(head, magic, 8) != 0
        || (memcpy(&rows, head + 8, 8), rows != (uint64_t)FMU_SWITCH_N_ROWS)
        || fread(c->table, sizeof(double), want, f) != want) {
        log_message(c, S_ERROR, "logStatusError", "instantiate: %s is not this FMU's reference table "
                    "(%llu rows, expected %lld)", file, (unsigned long long)rows, (long long)FMU_SWITCH_N_ROWS);
        fclose(f);
        free(file);
        return 0;
    }
    fclose(f);
    free(file);
    return 1;
}

static void reset(Controller *c) {
    memcpy(c->var, fmu_switch_start, sizeof c->var);
    c->k = 0;
    c->time = c->start_time = c->var[VR_T0];
    c->held = 0.0;
    c->have_held = 0;
    c->state = ST_INSTANTIATED;
}

static Controller *create(const char *name, const char *token, const char *resources, int logging,
                          Logger logger, void *env) {
    Controller *c = (Controller *)calloc(1, sizeof(Controller));
    if (!c) return NULL;
    c->name = (char *)malloc(strlen(name ? name : "") + 1);
    if (!c->name) { free(c); return NULL; }
    strcpy(c->name, name ? name : "");
    c->logger = logger;
    c->env = env;
    c->logging = logging;
    if (!token || strcmp(token, FMU_SWITCH_TOKEN) != 0) {
        log_message(c, S_ERROR, "logStatusError", "instantiate: token %s is not this FMU's %s",
                    token ? token : "(null)", FMU_SWITCH_TOKEN);
        free(c->name); free(c);
        return NULL;
    }
    if (!load_table(c, resources)) {
        free(c->table); free(c->name); free(c);
        return NULL;
    }
    reset(c);
    return c;
}

static void destroy(Controller *c) {
    if (!c) return;
    free(c->table);
    free(c->name);
    free(c);
}

/* ---------------------------------------------------------------- the calls of both versions */

static Status enter_init(Controller *c, double start) {
    if (c->state != ST_INSTANTIATED) return fail(c, "%s: must be called once, after instantiate%s",
                                                 "enterInitializationMode", "");
    c->start_time = start;
    c->k = sample_at(c, start) < 0 ? 0 : sample_at(c, start);     /* before sample 0: refused at the exit */
    c->state = ST_INIT;
    return S_OK;
}

static Status exit_init(Controller *c) {
    /* the embedded reference was sampled for these values: another one would need another table */
    static const char *names[4] = {"ke_hat", "be_hat", "h", "t0"};
    static const int refs[4] = {VR_KE, VR_BE, VR_H, VR_T0};
    int i;
    if (c->state != ST_INIT) return fail(c, "%s: not in initialization mode%s", "exitInitializationMode", "");
    for (i = 0; i < 4; i++) {
        if (!(c->var[refs[i]] == fmu_switch_start[refs[i]])) {
            log_message(c, S_ERROR, "logStatusError", "exitInitializationMode: parameter %s = %.17g is not "
                        "allowed; expected %.17g, the value the embedded reference (4) was sampled for "
                        "(export the controller again with the new value)",
                        names[i], c->var[refs[i]], fmu_switch_start[refs[i]]);
            c->state = ST_ERROR;
            return S_ERROR;
        }
    }
    c->k = sample_at(c, c->start_time);
    if (c->k < 0) {
        log_message(c, S_ERROR, "logStatusError", "exitInitializationMode: start time %.17g is before "
                    "sample 0 at t0 = %.17g; expected a start time >= t0", c->start_time, c->var[VR_T0]);
        c->state = ST_ERROR;
        return S_ERROR;
    }
    c->time = c->start_time;
    c->have_held = 0;
    c->state = ST_STEP;
    return S_OK;
}

static Status do_step(Controller *c, double t, double H) {
    long long k_now, k_next;
    if (c->state != ST_STEP) return fail(c, "%s: not in step mode (after exitInitializationMode)%s", "doStep", "");
    if (!(H >= 0.0)) {
        log_message(c, S_ERROR, "logStatusError", "doStep: communicationStepSize = %.17g is not allowed; "
                    "expected >= 0", H);
        return S_ERROR;
    }
    k_now = sample_at(c, t);
    k_next = sample_at(c, t + H);
    if (k_now < 0) {
        log_message(c, S_ERROR, "logStatusError", "doStep: currentCommunicationPoint = %.17g is before "
                    "t0 = %.17g", t, c->var[VR_T0]);
        return S_ERROR;
    }
    if (!FMU_SWITCH_FEEDTHROUGH) {
        /* one sample of delay: the measurements of t_k give F_c over [t_(k+1), t_(k+2)) */
        double next = k_next > k_now ? law_at(c, k_now + 1) : F_c(c);
        c->held = next;
        c->have_held = 1;
    }
    c->k = k_next;
    c->time = t + H;
    return S_OK;
}

static Status get_real(Controller *c, const unsigned int vr[], size_t n, double value[]) {
    size_t i;
    if (n > 0 && (!vr || !value)) return fail(c, "%s: NULL array%s", "getReal", "");
    for (i = 0; i < n; i++) {
        unsigned int r = vr[i];
        if (r == VR_FC) value[i] = F_c(c);
        else if (r >= VR_XD && r <= VR_FD) value[i] = reference(c, c->k)[r - VR_XD];   /* (4) at sample k */
        else if (r < N_VARS) value[i] = c->var[r];
#if FMI_VERSION == 3
        else if (r == VR_TIME) value[i] = c->time;
#endif
        else {
            log_message(c, S_ERROR, "logStatusError", "getReal: value reference %u is not allowed; expected "
                        "0..%d", r, (int)(FMI_VERSION == 3 ? VR_TIME : N_VARS - 1));
            return S_ERROR;
        }
    }
    return S_OK;
}

static Status set_real(Controller *c, const unsigned int vr[], size_t n, const double value[]) {
    size_t i;
    if (n > 0 && (!vr || !value)) return fail(c, "%s: NULL array%s", "setReal", "");
    for (i = 0; i < n; i++) {
        unsigned int r = vr[i];
        if (r <= VR_FE) {
            c->var[r] = value[i];
        } else if (r >= VR_MA && r < N_VARS) {
            if (c->state != ST_INSTANTIATED && c->state != ST_INIT) {
                log_message(c, S_ERROR, "logStatusError", "setReal: parameter (value reference %u) is fixed "
                            "after initialisation", r);
                return S_ERROR;
            }
            c->var[r] = value[i];
        } else {
            log_message(c, S_ERROR, "logStatusError", "setReal: value reference %u is not allowed; expected "
                        "an input (0..2) or a parameter (8..16)", r);
            return S_ERROR;
        }
    }
    return S_OK;
}

#define C_ ((Controller *)instance)
#define NO_INSTANCE if (!instance) return (STATUS)S_ERROR

/* ================================================================ FMI 2.0 */
#if FMI_VERSION == 2
#define STATUS fmi2Status

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component instance, fmi2Boolean loggingOn, size_t n, const fmi2String cat[]) {
    NO_INSTANCE;
    (void)n; (void)cat;
    C_->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    if (type != fmi2CoSimulation) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "instantiate: fmuType = %d is not allowed; expected fmi2CoSimulation", (int)type);
        return NULL;
    }
    return create(name, guid, resources, loggingOn, functions ? functions->logger : NULL,
                  functions ? functions->componentEnvironment : NULL);
}

void fmi2FreeInstance(fmi2Component instance) { destroy(C_); }

fmi2Status fmi2SetupExperiment(fmi2Component instance, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    NO_INSTANCE;
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (C_->state != ST_INSTANTIATED) return (fmi2Status)fail(C_, "%s: must be called before %s",
                                                             "setupExperiment", "enterInitializationMode");
    C_->start_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component instance) {
    NO_INSTANCE;
    return (fmi2Status)enter_init(C_, C_->start_time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component instance) { NO_INSTANCE; return (fmi2Status)exit_init(C_); }

fmi2Status fmi2Terminate(fmi2Component instance) { NO_INSTANCE; C_->state = ST_TERMINATED; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component instance) { NO_INSTANCE; reset(C_); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component instance, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    NO_INSTANCE;
    return (fmi2Status)get_real(C_, vr, n, value);
}

fmi2Status fmi2SetReal(fmi2Component instance, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    NO_INSTANCE;
    return (fmi2Status)set_real(C_, vr, n, value);
}

/* no Integer, Boolean or String variables: only an empty call succeeds */
#define NONE2(f, T) fmi2Status f(fmi2Component instance, const fmi2ValueReference vr[], size_t n, T value[]) { \
    NO_INSTANCE; (void)vr; (void)value;                                                                          \
    if (n == 0) return fmi2OK;                                                                                   \
    return (fmi2Status)fail(C_, "%s: this FMU has no variable of that type%s", #f, ""); }
NONE2(fmi2GetInteger, fmi2Integer)
NONE2(fmi2GetBoolean, fmi2Boolean)
NONE2(fmi2GetString, fmi2String)
NONE2(fmi2SetInteger, const fmi2Integer)
NONE2(fmi2SetBoolean, const fmi2Boolean)
NONE2(fmi2SetString, const fmi2String)

#define NOT_PROVIDED2(f) return (fmi2Status)fail(C_, "%s: not provided%s", #f, "")
fmi2Status fmi2GetFMUstate(fmi2Component instance, fmi2FMUstate *s) { NO_INSTANCE; (void)s; NOT_PROVIDED2(fmi2GetFMUstate); }
fmi2Status fmi2SetFMUstate(fmi2Component instance, fmi2FMUstate s) { NO_INSTANCE; (void)s; NOT_PROVIDED2(fmi2SetFMUstate); }
fmi2Status fmi2FreeFMUstate(fmi2Component instance, fmi2FMUstate *s) { NO_INSTANCE; (void)s; NOT_PROVIDED2(fmi2FreeFMUstate); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component instance, fmi2FMUstate s, size_t *n) {
    NO_INSTANCE; (void)s; (void)n; NOT_PROVIDED2(fmi2SerializedFMUstateSize); }
fmi2Status fmi2SerializeFMUstate(fmi2Component instance, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    NO_INSTANCE; (void)s; (void)b; (void)n; NOT_PROVIDED2(fmi2SerializeFMUstate); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component instance, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    NO_INSTANCE; (void)s; (void)b; (void)n; NOT_PROVIDED2(fmi2DeSerializeFMUstate); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component instance, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dz[], fmi2Real du[]) {
    NO_INSTANCE; (void)u; (void)nu; (void)z; (void)nz; (void)dz; (void)du; NOT_PROVIDED2(fmi2GetDirectionalDerivative); }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component instance, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    NO_INSTANCE; (void)vr; (void)n; (void)order; (void)value; NOT_PROVIDED2(fmi2SetRealInputDerivatives); }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component instance, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    NO_INSTANCE; (void)vr; (void)n; (void)order; (void)value; NOT_PROVIDED2(fmi2GetRealOutputDerivatives); }

fmi2Status fmi2DoStep(fmi2Component instance, fmi2Real t, fmi2Real H, fmi2Boolean noSetPrior) {
    NO_INSTANCE;
    (void)noSetPrior;
    return (fmi2Status)do_step(C_, t, H);
}

fmi2Status fmi2CancelStep(fmi2Component instance) { NO_INSTANCE; NOT_PROVIDED2(fmi2CancelStep); }

fmi2Status fmi2GetStatus(fmi2Component instance, const fmi2StatusKind s, fmi2Status *value) {
    NO_INSTANCE; (void)s; (void)value; NOT_PROVIDED2(fmi2GetStatus); }
fmi2Status fmi2GetRealStatus(fmi2Component instance, const fmi2StatusKind s, fmi2Real *value) {
    NO_INSTANCE;
    if (s == fmi2LastSuccessfulTime && value) { *value = C_->time; return fmi2OK; }
    NOT_PROVIDED2(fmi2GetRealStatus);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component instance, const fmi2StatusKind s, fmi2Integer *value) {
    NO_INSTANCE; (void)s; (void)value; NOT_PROVIDED2(fmi2GetIntegerStatus); }
fmi2Status fmi2GetBooleanStatus(fmi2Component instance, const fmi2StatusKind s, fmi2Boolean *value) {
    NO_INSTANCE;
    if (s == fmi2Terminated && value) { *value = fmi2False; return fmi2OK; }
    NOT_PROVIDED2(fmi2GetBooleanStatus);
}
fmi2Status fmi2GetStringStatus(fmi2Component instance, const fmi2StatusKind s, fmi2String *value) {
    NO_INSTANCE; (void)s; (void)value; NOT_PROVIDED2(fmi2GetStringStatus); }

/* ================================================================ FMI 3.0 */
#else
#define STATUS fmi3Status
#define NOT_PROVIDED3(f) return (fmi3Status)fail(C_, "%s: not provided%s", #f, "")
#define VRS const fmi3ValueReference vr[], size_t nvr

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String cat[]) {
    NO_INSTANCE;
    (void)n; (void)cat;
    C_->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    (void)token; (void)resources; (void)visible; (void)loggingOn;
    if (log) log(env, fmi3Error, "logStatusError", "instantiate: this FMU is Co-Simulation only");
    (void)name;
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed; (void)required; (void)nRequired; (void)update;
    return create(name, token, resources, loggingOn, log, env);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lock, fmi3UnlockPreemptionCallback unlock) {
    (void)name; (void)token; (void)resources; (void)visible; (void)loggingOn; (void)clockUpdate; (void)lock;
    (void)unlock;
    if (log) log(env, fmi3Error, "logStatusError", "instantiate: this FMU is Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { destroy(C_); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDef, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDef, fmi3Float64 stop) {
    NO_INSTANCE;
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    return (fmi3Status)enter_init(C_, start);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { NO_INSTANCE; return (fmi3Status)exit_init(C_); }
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { NO_INSTANCE; NOT_PROVIDED3(fmi3EnterEventMode); }
fmi3Status fmi3Terminate(fmi3Instance instance) { NO_INSTANCE; C_->state = ST_TERMINATED; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { NO_INSTANCE; reset(C_); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, VRS, fmi3Float64 values[], size_t nValues) {
    NO_INSTANCE;
    if (nValues != nvr) return (fmi3Status)fail(C_, "%s: nValues != nValueReferences%s", "fmi3GetFloat64", "");
    return (fmi3Status)get_real(C_, vr, nvr, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, VRS, const fmi3Float64 values[], size_t nValues) {
    NO_INSTANCE;
    if (nValues != nvr) return (fmi3Status)fail(C_, "%s: nValues != nValueReferences%s", "fmi3SetFloat64", "");
    return (fmi3Status)set_real(C_, vr, nvr, values);
}

/* no variables of the other types: only an empty call succeeds */
#define NONE3(f, T) fmi3Status f(fmi3Instance instance, VRS, T values[], size_t nValues) { \
    NO_INSTANCE; (void)vr; (void)values; (void)nValues;                                  \
    if (nvr == 0) return fmi3OK;                                                         \
    return (fmi3Status)fail(C_, "%s: this FMU has no variable of that type%s", #f, ""); }
NONE3(fmi3GetFloat32, fmi3Float32)
NONE3(fmi3GetInt8, fmi3Int8)
NONE3(fmi3GetUInt8, fmi3UInt8)
NONE3(fmi3GetInt16, fmi3Int16)
NONE3(fmi3GetUInt16, fmi3UInt16)
NONE3(fmi3GetInt32, fmi3Int32)
NONE3(fmi3GetUInt32, fmi3UInt32)
NONE3(fmi3GetInt64, fmi3Int64)
NONE3(fmi3GetUInt64, fmi3UInt64)
NONE3(fmi3GetBoolean, fmi3Boolean)
NONE3(fmi3GetString, fmi3String)
NONE3(fmi3SetFloat32, const fmi3Float32)
NONE3(fmi3SetInt8, const fmi3Int8)
NONE3(fmi3SetUInt8, const fmi3UInt8)
NONE3(fmi3SetInt16, const fmi3Int16)
NONE3(fmi3SetUInt16, const fmi3UInt16)
NONE3(fmi3SetInt32, const fmi3Int32)
NONE3(fmi3SetUInt32, const fmi3UInt32)
NONE3(fmi3SetInt64, const fmi3Int64)
NONE3(fmi3SetUInt64, const fmi3UInt64)
NONE3(fmi3SetBoolean, const fmi3Boolean)
NONE3(fmi3SetString, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, VRS, size_t sizes[], fmi3Binary values[], size_t nValues) {
    NO_INSTANCE; (void)vr; (void)sizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    NOT_PROVIDED3(fmi3GetBinary);
}
fmi3Status fmi3SetBinary(fmi3Instance instance, VRS, const size_t sizes[], const fmi3Binary values[], size_t nValues) {
    NO_INSTANCE; (void)vr; (void)sizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    NOT_PROVIDED3(fmi3SetBinary);
}
fmi3Status fmi3GetClock(fmi3Instance instance, VRS, fmi3Clock values[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)values; NOT_PROVIDED3(fmi3GetClock); }
fmi3Status fmi3SetClock(fmi3Instance instance, VRS, const fmi3Clock values[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)values; NOT_PROVIDED3(fmi3SetClock); }

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference v, size_t *n) {
    NO_INSTANCE; (void)v; (void)n; NOT_PROVIDED3(fmi3GetNumberOfVariableDependencies); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t e1[],
                                       fmi3ValueReference independents[], size_t e2[], fmi3DependencyKind kinds[],
                                       size_t n) {
    NO_INSTANCE; (void)dependent; (void)e1; (void)independents; (void)e2; (void)kinds; (void)n;
    NOT_PROVIDED3(fmi3GetVariableDependencies);
}
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *s) { NO_INSTANCE; (void)s; NOT_PROVIDED3(fmi3GetFMUState); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState s) { NO_INSTANCE; (void)s; NOT_PROVIDED3(fmi3SetFMUState); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *s) { NO_INSTANCE; (void)s; NOT_PROVIDED3(fmi3FreeFMUState); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState s, size_t *n) {
    NO_INSTANCE; (void)s; (void)n; NOT_PROVIDED3(fmi3SerializedFMUStateSize); }
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState s, fmi3Byte b[], size_t n) {
    NO_INSTANCE; (void)s; (void)b; (void)n; NOT_PROVIDED3(fmi3SerializeFMUState); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte b[], size_t n, fmi3FMUState *s) {
    NO_INSTANCE; (void)s; (void)b; (void)n; NOT_PROVIDED3(fmi3DeserializeFMUState); }
#define DERIVATIVE3(f) fmi3Status f(fmi3Instance instance, const fmi3ValueReference u[], size_t nu,          \
                                    const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[],         \
                                    size_t ns, fmi3Float64 out[], size_t no) {                                 \
    NO_INSTANCE; (void)u; (void)nu; (void)k; (void)nk; (void)seed; (void)ns; (void)out; (void)no;              \
    NOT_PROVIDED3(f); }
DERIVATIVE3(fmi3GetDirectionalDerivative)
DERIVATIVE3(fmi3GetAdjointDerivative)
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { NO_INSTANCE; NOT_PROVIDED3(fmi3EnterConfigurationMode); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { NO_INSTANCE; NOT_PROVIDED3(fmi3ExitConfigurationMode); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, VRS, fmi3Float64 i[], fmi3IntervalQualifier q[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)i; (void)q; NOT_PROVIDED3(fmi3GetIntervalDecimal); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, VRS, fmi3UInt64 c[], fmi3UInt64 r[],
                                   fmi3IntervalQualifier q[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)c; (void)r; (void)q; NOT_PROVIDED3(fmi3GetIntervalFraction); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, VRS, fmi3Float64 s[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)s; NOT_PROVIDED3(fmi3GetShiftDecimal); }
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, VRS, fmi3UInt64 c[], fmi3UInt64 r[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)c; (void)r; NOT_PROVIDED3(fmi3GetShiftFraction); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, VRS, const fmi3Float64 i[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)i; NOT_PROVIDED3(fmi3SetIntervalDecimal); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, VRS, const fmi3UInt64 c[], const fmi3UInt64 r[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)c; (void)r; NOT_PROVIDED3(fmi3SetIntervalFraction); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, VRS, const fmi3Float64 s[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)s; NOT_PROVIDED3(fmi3SetShiftDecimal); }
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, VRS, const fmi3UInt64 c[], const fmi3UInt64 r[]) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)c; (void)r; NOT_PROVIDED3(fmi3SetShiftFraction); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { NO_INSTANCE; NOT_PROVIDED3(fmi3EvaluateDiscreteStates); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *c,
                                    fmi3Boolean *d, fmi3Boolean *e, fmi3Float64 *f) {
    NO_INSTANCE; (void)a; (void)b; (void)c; (void)d; (void)e; (void)f; NOT_PROVIDED3(fmi3UpdateDiscreteStates); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { NO_INSTANCE; NOT_PROVIDED3(fmi3EnterContinuousTimeMode); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean no, fmi3Boolean *a, fmi3Boolean *b) {
    NO_INSTANCE; (void)no; (void)a; (void)b; NOT_PROVIDED3(fmi3CompletedIntegratorStep); }
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 t) { NO_INSTANCE; (void)t; NOT_PROVIDED3(fmi3SetTime); }
#define STATES3(f, T) fmi3Status f(fmi3Instance instance, T x[], size_t n) { \
    NO_INSTANCE; (void)x; (void)n; NOT_PROVIDED3(f); }
STATES3(fmi3SetContinuousStates, const fmi3Float64)
STATES3(fmi3GetContinuousStateDerivatives, fmi3Float64)
STATES3(fmi3GetEventIndicators, fmi3Float64)
STATES3(fmi3GetContinuousStates, fmi3Float64)
STATES3(fmi3GetNominalsOfContinuousStates, fmi3Float64)
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    NO_INSTANCE; if (n) *n = 0; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    NO_INSTANCE; if (n) *n = 0; return fmi3OK; }
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { NO_INSTANCE; NOT_PROVIDED3(fmi3EnterStepMode); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, VRS, const fmi3Int32 orders[], fmi3Float64 v[], size_t n) {
    NO_INSTANCE; (void)vr; (void)nvr; (void)orders; (void)v; (void)n; NOT_PROVIDED3(fmi3GetOutputDerivatives); }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 H, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Status s;
    NO_INSTANCE;
    (void)noSetPrior;
    s = do_step(C_, t, H);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = C_->time;
    return (fmi3Status)s;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clock, fmi3Float64 t) {
    NO_INSTANCE; (void)clock; (void)t; NOT_PROVIDED3(fmi3ActivateModelPartition); }
#endif
