/* PandaPlant: the 7-joint Franka Panda against a Kelvin-Voigt surface (2), FMI 2.0 Co-Simulation.
 *
 *   M(q) ddq + h(q, dq) + b dq = tau - J_n(q)^T F_e,
 *   F_e = 0 for x_n <= 0,  k_e x_n + b_e v_n for x_n > 0                     (2)
 *
 * with x_n = n . p(q) - d_w the tool point along the unit normal n (into the
 * surface) and v_n = J_n dq. M by CRBA, h by RNEA (panda_dynamics.c, compiled
 * before this file after the generated constants of the URDF and the variable
 * table: fmu_switch.arm.panda.compiled), ddq by a Cholesky solve.
 *
 * Why its own FMI layer and not fmus/src: the shared layer's event hooks take
 * the contact gap as a function of the state alone, affine in it
 * (contactGap(z), modeFromState); the arm's gap is its forward kinematics
 * with the surface's parameters. The FMI 2 state machine is kept as small
 * as Co-Simulation allows; the integrator is PlanarArm's (fmus/PlanarArm/
 * integrator.c) on the shared Dormand-Prince 5(4) tableau (fmus/include/
 * dopri5.h): embedded pair, FSAL, error max_i |err_i| / (tol 1e-3 + tol
 * max(|z_i|, |z_i'|)) <= 1 (scipy's rtol = tol, atol = tol 1e-3, as the
 * pythonfmu plant); contact make and break located by Illinois regula falsi
 * on tau -> x_n(one step of length tau) to 4 ulp of the time, a graze inside
 * an accepted step found from the cubic Hermite of (x_n, v_n) (both PlanarArm's,
 * fmus/include/contact_locate.h); the integration restarts in the other branch
 * of (2) from just past the crossing.
 */
#include <float.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"

#define NX (2 * PANDA_NJ)
#include "dopri5.h"
#include "dopri5_step.h"
#include "contact_locate.h"

#define MAX_STEPS 2000000L          /* per doStep */
#define MAX_CROSSINGS 100000

enum { ST_INSTANTIATED = 1, ST_INIT = 2, ST_STEP = 4, ST_TERMINATED = 8, ST_ERROR = 16 };
#define ANY (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_TERMINATED | ST_ERROR)

typedef struct {                    /* everything an FMU state copies */
    double v[NV];                   /* the variables, by value reference */
    double z[NX];                   /* q, dq */
    double n[3];                    /* the unit normal */
    double time, h_int;             /* h_int: the integrator's next step size */
    int mode;                       /* 1: contact, as in (2) */
    int state;
} PandaState;

typedef struct {
    PandaState s;
    fmi2CallbackFunctions cb;
    char *name;
    int logOn;
} Panda;

static const char *stateName(int st)
{
    switch (st) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT: return "initialization mode";
    case ST_STEP: return "step mode";
    case ST_TERMINATED: return "terminated";
    default: return "error";
    }
}

static void pandaLog(Panda *c, fmi2Status status, const char *category, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    if (c == NULL || c->cb.logger == NULL || (!c->logOn && status == fmi2OK)) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", msg);
}
#define logError(c, ...) pandaLog(c, fmi2Error, "logStatusError", __VA_ARGS__)

static int invalid(Panda *c, const char *fn, int allowed)
{
    if (c == NULL) return 1;
    if (c->s.state & allowed) return 0;
    logError(c, "%s: must not be called in state %s.", fn, stateName(c->s.state));
    return 1;
}

/* ------------------------------------------------------------------ the model */
static void outputsOf(PandaState *s);

static void setStartValues(PandaState *s)
{
    int i;
    for (i = 0; i < NV; i++) s->v[i] = panda_var_start[i];
    s->time = 0.0;
    s->h_int = 0.0;
    s->mode = 0;
    s->v[V_t_event] = -1.0;
    s->v[V_events] = 0.0;
}

/* the gap x_n and its rate v_n at z */
static void gapOf(const PandaState *s, const double *z, double *g, double *gd)
{
    PandaKin K;
    double J[6 * PANDA_NJ], Jn[PANDA_NJ], r = 0.0;
    int j;
    panda_kinematics(z, &K);
    *g = pd_dot3(s->n, K.p) - s->v[V_d_w];
    if (gd == NULL) return;
    panda_jacobian(&K, J);
    panda_normal_jacobian(J, s->n, Jn);
    for (j = 0; j < PANDA_NJ; j++) r += Jn[j] * z[PANDA_NJ + j];
    *gd = r;
}

/* dz = f(z) in the mode, tau held; false when M is not positive definite (never for this arm) */
static int derivatives(const PandaState *s, int mode, const double *z, const double *tau, double *dz)
{
    PandaKin K;
    double M[PANDA_NJ * PANDA_NJ], L[PANDA_NJ * PANDA_NJ], h[PANDA_NJ], r[PANDA_NJ];
    const double *dq = z + PANDA_NJ;
    int j;
    panda_kinematics(z, &K);
    panda_inertias(&K);
    panda_mass_matrix(&K, M);
    panda_bias(&K, dq, s->v[V_g], h);
    for (j = 0; j < PANDA_NJ; j++) r[j] = tau[j] - h[j] - s->v[V_b] * dq[j];
    if (mode) {
        double J[6 * PANDA_NJ], Jn[PANDA_NJ], v_n = 0.0, F_e;
        panda_jacobian(&K, J);
        panda_normal_jacobian(J, s->n, Jn);
        for (j = 0; j < PANDA_NJ; j++) v_n += Jn[j] * dq[j];
        F_e = s->v[V_k_e] * (pd_dot3(s->n, K.p) - s->v[V_d_w]) + s->v[V_b_e] * v_n;     /* (2) */
        for (j = 0; j < PANDA_NJ; j++) r[j] -= Jn[j] * F_e;
    }
    if (pd_cholesky(PANDA_NJ, M, L) != 0) {
        for (j = 0; j < NX; j++) dz[j] = NAN;
        return 0;
    }
    pd_chol_solve(PANDA_NJ, L, r, dz + PANDA_NJ);
    memcpy(dz, dq, PANDA_NJ * sizeof(double));
    return 1;
}

/* the outputs from the state and the mode */
static void outputsOf(PandaState *s)
{
    PandaKin K;
    double J[6 * PANDA_NJ], Jn[PANDA_NJ], M[PANDA_NJ * PANDA_NJ], L[PANDA_NJ * PANDA_NJ], v_n = 0.0;
    int j;
    panda_kinematics(s->z, &K);
    panda_jacobian(&K, J);
    panda_normal_jacobian(J, s->n, Jn);
    for (j = 0; j < PANDA_NJ; j++) {
        s->v[V_q1 + j] = s->z[j];
        s->v[V_dq1 + j] = s->z[PANDA_NJ + j];
        v_n += Jn[j] * s->z[PANDA_NJ + j];
    }
    s->v[V_p_x] = K.p[0]; s->v[V_p_y] = K.p[1]; s->v[V_p_z] = K.p[2];
    s->v[V_x_n] = pd_dot3(s->n, K.p) - s->v[V_d_w];
    s->v[V_v_n] = v_n;
    s->v[V_F_e] = s->mode ? s->v[V_k_e] * s->v[V_x_n] + s->v[V_b_e] * v_n : 0.0;      /* (2) */
    panda_inertias(&K);
    panda_mass_matrix(&K, M);
    s->v[V_Lambda_n] = pd_cholesky(PANDA_NJ, M, L) == 0 ? panda_normal_inertia(L, Jn) : NAN;
    s->v[V_contact] = s->mode ? 1.0 : 0.0;
}

/* ------------------------------------------------------------- the integrator */
/* a step from z in mode m (k1 = f(z)) */
typedef struct { const PandaState *s; int m; const double *z, *u, *k1; } StepFrom;

static void rhs(const void *p, const double *y, double *dy)
{
    const StepFrom *f = (const StepFrom *)p;
    derivatives(f->s, f->m, y, f->u, dy);
}

/* one Dormand-Prince step of length h (dopri5_step.h): zn, k7 = f(zn), err */
static void dpStep(const StepFrom *f, double h, double *zn, double *k7, double *err)
{
    dopri5Step(rhs, f, f->z, f->k1, h, zn, k7, err);
}

static double errorNorm(const PandaState *s, const double *z, const double *zn, const double *err)
{
    const double tol = s->v[V_tol];
    double e = 0.0;
    int i;
    for (i = 0; i < NX; i++) {
        const double r = fabs(err[i]) / (tol * 1e-3 + tol * fmax(fabs(z[i]), fabs(zn[i])));
        if (!(r <= e)) e = r;        /* NaN propagates */
    }
    return e;
}

/* for contact_locate.h: the state tau into the step */
static void stepTo(const void *p, double tau, double *zt)
{
    double k7[NX], err[NX];
    dpStep((const StepFrom *)p, tau, zt, k7, err);
}

/* > 0 on the other side of the surface than the mode's */
static double beyond(const void *p, const double *z)
{
    const StepFrom *f = (const StepFrom *)p;
    double g;
    gapOf(f->s, z, &g, NULL);
    return f->m ? -g : g;
}

static int crossed(const void *p, const double *z)
{
    const StepFrom *f = (const StepFrom *)p;
    double g;
    gapOf(f->s, z, &g, NULL);
    return f->m ? !(g > 0.0) : g > 0.0;
}

static void gapRate(const void *p, const double *z, double *g, double *rate)
{
    gapOf(((const StepFrom *)p)->s, z, g, rate);
}

/* hold tau over [time, time + h) */
static fmi2Status advance(Panda *c, double h)
{
    PandaState *s = &c->s;
    double z[NX], u[PANDA_NJ], k1[NX], zn[NX], k7[NX], err[NX], zb[NX];
    const double tol = 4.0 * DBL_EPSILON * (fabs(s->time) + h), hmax = s->v[V_max_step];
    double tloc = 0.0, hs;
    long steps = 0;
    int m = s->mode, i, nCross = 0;
    memcpy(z, s->z, sizeof z);
    for (i = 0; i < PANDA_NJ; i++) u[i] = s->v[V_tau1 + i];
    derivatives(s, m, z, u, k1);
    hs = s->h_int > 0.0 ? s->h_int : h;
    while (h - tloc > tol) {
        double en, fac, rem = h - tloc, tg, zt[NX];
        StepFrom sf;
        ContactCrossing cc;
        if (hmax > 0.0 && hs > hmax) hs = hmax;
        if (hs >= rem || rem - hs <= tol) hs = rem;
        if (++steps > MAX_STEPS) {
            logError(c, "DoStep: more than %ld integration steps for one step of %g s at t = %.17g s.",
                     MAX_STEPS, h, s->time);
            return fmi2Error;
        }
        sf = (StepFrom){s, m, z, u, k1};
        dpStep(&sf, hs, zn, k7, err);
        en = errorNorm(s, z, zn, err);
        if (!(en <= 1.0)) {
            fac = isfinite(en) ? fmax(0.2, 0.9 * pow(en, -0.2)) : 0.2;
            hs *= fac;
            if (hs <= 16.0 * DBL_EPSILON * (fabs(s->time) + h)) {
                logError(c, "DoStep: step size %g s underflows at t = %.17g s (the state does not stay finite).",
                         hs, s->time + tloc);
                return fmi2Error;
            }
            continue;
        }
        cc = (ContactCrossing){&sf, NX, m == 0, stepTo, beyond, crossed, gapRate};
        tg = contactInStep(&cc, z, zn, hs, zt);
        if (tg > 0.0) {
            tg = contactLocate(&cc, z, 0.0, tg, tol, zb, zt);
            tloc += tg;
            memcpy(z, zb, sizeof z);
            m = 1 - m;
            s->v[V_t_event] = s->time + tloc;
            s->v[V_events] += 1.0;
            if (++nCross > MAX_CROSSINGS) {
                logError(c, "DoStep: more than %d contact changes within one step of %g s at t = %.17g s "
                         "(chattering).", MAX_CROSSINGS, h, s->time);
                return fmi2Error;
            }
            if (c->logOn)
                pandaLog(c, fmi2OK, "logEvents", "t = %.17g s: contact %s inside DoStep.", s->time + tloc,
                         m ? "made" : "broken");
            derivatives(s, m, z, u, k1);
            continue;                  /* keep hs: the step size suits the dynamics */
        }
        tloc += hs;
        memcpy(z, zn, sizeof z);
        memcpy(k1, k7, sizeof k1);
        fac = en > 0.0 ? fmin(5.0, 0.9 * pow(en, -0.2)) : 5.0;
        if (rem - hs > tol || fac < 1.0) s->h_int = hs * fac;   /* not a truncated last step */
        hs *= fac;
    }
    for (i = 0; i < NX; i++)
        if (!isfinite(z[i])) {
            logError(c, "DoStep: state %d = %g is not finite at t = %.17g s.", i, z[i], s->time + h);
            return fmi2Error;
        }
    memcpy(s->z, z, sizeof z);
    s->mode = m;
    return fmi2OK;
}

/* the parameters' ranges, checked at the end of initialisation */
static int checkParameters(Panda *c)
{
    PandaState *s = &c->s;
    double nn;
    int i;
    if (!(s->v[V_k_e] > 0.0 && isfinite(s->v[V_k_e]))) {
        logError(c, "parameter k_e = %.17g is not allowed; expected > 0", s->v[V_k_e]); return 0; }
    if (!(s->v[V_b_e] > 0.0 && isfinite(s->v[V_b_e]))) {
        logError(c, "parameter b_e = %.17g is not allowed; expected > 0", s->v[V_b_e]); return 0; }
    if (!(s->v[V_b] >= 0.0 && isfinite(s->v[V_b]))) {
        logError(c, "parameter b = %.17g is not allowed; expected >= 0", s->v[V_b]); return 0; }
    if (!(s->v[V_tol] > 0.0 && s->v[V_tol] <= 1e-3)) {
        logError(c, "parameter tol = %.17g is not allowed; expected in (0, 1e-3]", s->v[V_tol]); return 0; }
    if (!(s->v[V_max_step] >= 0.0 && isfinite(s->v[V_max_step]))) {
        logError(c, "parameter max_step = %.17g is not allowed; expected >= 0 (0: free)", s->v[V_max_step]);
        return 0;
    }
    for (i = 0; i < NV; i++)
        if (panda_var_kind[i] == 0 && !isfinite(s->v[i])) {
            logError(c, "parameter %s = %g is not allowed; expected a finite number", panda_var_names[i], s->v[i]);
            return 0;
        }
    nn = sqrt(s->v[V_n_x] * s->v[V_n_x] + s->v[V_n_y] * s->v[V_n_y] + s->v[V_n_z] * s->v[V_n_z]);
    if (!(nn > 1e-12)) {
        logError(c, "normal (%g, %g, %g) is not allowed; expected a non-zero vector", s->v[V_n_x], s->v[V_n_y],
                 s->v[V_n_z]);
        return 0;
    }
    s->n[0] = s->v[V_n_x] / nn; s->n[1] = s->v[V_n_y] / nn; s->n[2] = s->v[V_n_z] / nn;
    return 1;
}

/* ------------------------------------------------------------------- FMI 2.0 */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String cat[])
{
    Panda *c = (Panda *)comp;
    (void)n; (void)cat;
    if (invalid(c, "fmi2SetDebugLogging", ANY)) return fmi2Error;
    c->logOn = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String resourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Panda *c;
    (void)resourceLocation; (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) return NULL;
    if (instanceName == NULL || instanceName[0] == '\0') {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, "?", fmi2Error, "logStatusError",
                              "fmi2Instantiate: missing instance name.");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL || strcmp(fmuGUID, PANDA_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              fmuType != fmi2CoSimulation ? "fmi2Instantiate: PandaPlant is Co-Simulation only."
                                                          : "fmi2Instantiate: wrong GUID %s, expected %s.",
                              fmuGUID ? fmuGUID : "(null)", PANDA_GUID);
        return NULL;
    }
    c = (Panda *)functions->allocateMemory(1, sizeof(Panda));
    if (c == NULL) return NULL;
    c->cb = *functions;
    c->name = (char *)functions->allocateMemory(strlen(instanceName) + 1, 1);
    if (c->name == NULL) { functions->freeMemory(c); return NULL; }
    strcpy(c->name, instanceName);
    c->logOn = loggingOn ? 1 : 0;
    setStartValues(&c->s);
    c->s.state = ST_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Panda *c = (Panda *)comp;
    if (c == NULL) return;
    c->cb.freeMemory(c->name);
    c->cb.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Panda *c = (Panda *)comp;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (invalid(c, "fmi2SetupExperiment", ST_INSTANTIATED)) return fmi2Error;
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2EnterInitializationMode", ST_INSTANTIATED)) return fmi2Error;
    c->s.state = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Panda *c = (Panda *)comp;
    double g;
    int i;
    if (invalid(c, "fmi2ExitInitializationMode", ST_INIT)) return fmi2Error;
    if (!checkParameters(c)) { c->s.state = ST_ERROR; return fmi2Error; }
    for (i = 0; i < PANDA_NJ; i++) {
        c->s.z[i] = c->s.v[V_q1_0 + i];
        c->s.z[PANDA_NJ + i] = c->s.v[V_dq1_0 + i];
    }
    gapOf(&c->s, c->s.z, &g, NULL);
    c->s.mode = g > 0.0;
    c->s.h_int = 0.0;
    outputsOf(&c->s);
    c->s.state = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2Terminate", ST_STEP | ST_ERROR)) return fmi2Error;
    c->s.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2Reset", ANY)) return fmi2Error;
    setStartValues(&c->s);
    c->s.state = ST_INSTANTIATED;
    return fmi2OK;
}

static int badReference(Panda *c, const char *fn, const fmi2ValueReference vr[], size_t nvr)
{
    size_t i;
    for (i = 0; i < nvr; i++)
        if (vr[i] >= NV) {
            logError(c, "%s: unexpected value reference: %u.", fn, vr[i]);
            return 1;
        }
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Panda *c = (Panda *)comp;
    size_t i;
    if (invalid(c, "fmi2GetReal", ST_INIT | ST_STEP | ST_TERMINATED | ST_ERROR)) return fmi2Error;
    if (nvr > 0 && (vr == NULL || value == NULL)) return fmi2Error;
    if (badReference(c, "fmi2GetReal", vr, nvr)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = c->s.v[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Panda *c = (Panda *)comp;
    size_t i;
    if (invalid(c, "fmi2SetReal", ST_INSTANTIATED | ST_INIT | ST_STEP)) return fmi2Error;
    if (nvr > 0 && (vr == NULL || value == NULL)) return fmi2Error;
    if (badReference(c, "fmi2SetReal", vr, nvr)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        const int kind = panda_var_kind[vr[i]];
        if (kind == 2 || (kind == 0 && !(c->s.state & (ST_INSTANTIATED | ST_INIT)))) {
            logError(c, "fmi2SetReal: variable %s (value reference %u) %s.", panda_var_names[vr[i]], vr[i],
                     kind == 2 ? "is an output and cannot be set" : "is a fixed parameter: set it before "
                     "fmi2ExitInitializationMode");
            return fmi2Error;
        }
    }
    for (i = 0; i < nvr; i++) c->s.v[vr[i]] = value[i];
    return fmi2OK;
}

#define NO_SUCH(type, fn)                                                                               \
    fmi2Status fn(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, type value[])          \
    {                                                                                                   \
        Panda *c = (Panda *)comp;                                                                       \
        (void)value;                                                                                    \
        if (invalid(c, #fn, ANY)) return fmi2Error;                                                     \
        if (nvr == 0) return fmi2OK;                                                                    \
        logError(c, "%s: unexpected value reference: %u (PandaPlant has Real variables only).", #fn,    \
                 vr ? vr[0] : 0u);                                                                      \
        return fmi2Error;                                                                               \
    }
NO_SUCH(fmi2Integer, fmi2GetInteger)
NO_SUCH(fmi2Boolean, fmi2GetBoolean)
NO_SUCH(fmi2String, fmi2GetString)
NO_SUCH(const fmi2Integer, fmi2SetInteger)
NO_SUCH(const fmi2Boolean, fmi2SetBoolean)
NO_SUCH(const fmi2String, fmi2SetString)

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2GetFMUstate", ANY) || state == NULL) return fmi2Error;
    if (*state == NULL) *state = c->cb.allocateMemory(1, sizeof(PandaState));
    if (*state == NULL) return fmi2Error;
    memcpy(*state, &c->s, sizeof(PandaState));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2SetFMUstate", ANY) || state == NULL) return fmi2Error;
    memcpy(&c->s, state, sizeof(PandaState));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2FreeFMUstate", ANY) || state == NULL) return fmi2Error;
    c->cb.freeMemory(*state);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    Panda *c = (Panda *)comp;
    (void)state;
    if (invalid(c, "fmi2SerializedFMUstateSize", ANY) || size == NULL) return fmi2Error;
    *size = sizeof(PandaState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2SerializeFMUstate", ANY) || state == NULL || size < sizeof(PandaState)) return fmi2Error;
    memcpy(bytes, state, sizeof(PandaState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2DeSerializeFMUstate", ANY) || state == NULL || size != sizeof(PandaState)) {
        if (c) logError(c, "fmi2DeSerializeFMUstate: %zu bytes, expected %zu.", size, sizeof(PandaState));
        return fmi2Error;
    }
    if (*state == NULL) *state = c->cb.allocateMemory(1, sizeof(PandaState));
    if (*state == NULL) return fmi2Error;
    memcpy(*state, bytes, sizeof(PandaState));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    logError((Panda *)comp, "fmi2GetDirectionalDerivative: not provided by PandaPlant.");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    logError((Panda *)comp, "fmi2SetRealInputDerivatives: the torques are held (canInterpolateInputs = false).");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    logError((Panda *)comp, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder = 0.");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Panda *c = (Panda *)comp;
    fmi2Status status;
    int i;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (invalid(c, "fmi2DoStep", ST_STEP)) return fmi2Error;
    if (!(h > 0.0)) {
        logError(c, "fmi2DoStep: communication step size %g s at t = %.17g s must be > 0.", h, t);
        return fmi2Error;
    }
    if (fabs(t - c->s.time) > 1e-9 * (1.0 + fabs(t))) {
        logError(c, "fmi2DoStep: currentCommunicationPoint = %.17g s, but the FMU is at %.17g s.", t, c->s.time);
        return fmi2Error;
    }
    for (i = 0; i < PANDA_NJ; i++)
        if (!isfinite(c->s.v[V_tau1 + i])) {
            logError(c, "t = %.17g s: a joint torque is not finite (tau%d = %g).", t, i + 1, c->s.v[V_tau1 + i]);
            return fmi2Error;
        }
    c->s.time = t;
    status = advance(c, h);
    if (status != fmi2OK) { c->s.state = ST_ERROR; return status; }
    c->s.time = t + h;
    outputsOf(&c->s);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    logError((Panda *)comp, "fmi2CancelStep: fmi2DoStep never returns fmi2Pending.");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s; (void)value;
    logError((Panda *)comp, "fmi2GetStatus: not provided (fmi2DoStep never returns fmi2Pending).");
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2GetRealStatus", ANY) || value == NULL) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = c->s.time; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Panda *c = (Panda *)comp;
    if (invalid(c, "fmi2GetBooleanStatus", ANY) || value == NULL) return fmi2Error;
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

/* Model Exchange is not provided; these exist so that a tool binding every FMI 2 symbol loads the binary */
#define NO_ME(fn, ...)                                                                                  \
    fmi2Status fn(__VA_ARGS__)                                                                          \
    {                                                                                                   \
        logError((Panda *)comp, "%s: PandaPlant is Co-Simulation only.", #fn);                          \
        return fmi2Error;                                                                               \
    }
NO_ME(fmi2EnterEventMode, fmi2Component comp)
NO_ME(fmi2NewDiscreteStates, fmi2Component comp, fmi2EventInfo *info)
NO_ME(fmi2EnterContinuousTimeMode, fmi2Component comp)
NO_ME(fmi2CompletedIntegratorStep, fmi2Component comp, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *term)
NO_ME(fmi2SetTime, fmi2Component comp, fmi2Real time)
NO_ME(fmi2SetContinuousStates, fmi2Component comp, const fmi2Real x[], size_t nx)
NO_ME(fmi2GetDerivatives, fmi2Component comp, fmi2Real dx[], size_t nx)
NO_ME(fmi2GetEventIndicators, fmi2Component comp, fmi2Real z[], size_t nz)
NO_ME(fmi2GetContinuousStates, fmi2Component comp, fmi2Real x[], size_t nx)
NO_ME(fmi2GetNominalsOfContinuousStates, fmi2Component comp, fmi2Real x[], size_t nx)
