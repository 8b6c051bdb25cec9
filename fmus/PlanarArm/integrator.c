/*
 * integrator.c -- Co-Simulation integrator of PlanarArm, in place of the
 * shared flow.c (whose exact flows need dynamics affine in the state).
 *
 * The arm's dynamics are nonlinear, so doStep integrates them with the
 * embedded Dormand-Prince 5(4) pair (Dormand & Prince 1980; the coefficients
 * of Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2), local
 * extrapolation, FSAL, and the standard step-size control: a step is
 * accepted when max_i |err_i| / (tol (nominal_i + max(|z_i|, |z_i'|))) <= 1.
 * Written by hand because the FMU is self-contained C (no external library).
 *
 * Contact make and break: the gap is the state x_n.  An accepted step that
 * ends on the other side of the wall, or whose cubic Hermite interpolant of
 * (x_n, v_n) has an extremum beyond it (a graze inside the step), is cut
 * back: the crossing time is bracketed and found by Illinois regula falsi on
 * tau -> x_n(one Dormand-Prince step of length tau), to 4 ulp of the
 * absolute time; the integration restarts in the new mode from the end of
 * the bracket just past the crossing (the state always lies on the side of
 * its mode, as in (2)).  The travel limit |x_n| = x_limit is located the
 * same way and stops the step, as in flow.c.  The locator and the grazing
 * check are fmus/include/contact_locate.h, shared with the Panda's FMU.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "dopri5.h"
#include "dopri5_step.h"
#include "contact_locate.h"

#define MAX_STEPS      2000000L  /* per doStep */
#define MAX_CROSSINGS  100000

static const double nominal[NX] = STATE_NOMINALS;

/* a step from z in mode m (k1 = f(z)), against one boundary: the contact gap
   (kind 0) or the travel limit (kind 1) */
typedef struct { const ModelData *d; int kind, m; const double *z, *u, *k1; } StepFrom;

static void rhs(const void *p, const double *y, double *dy) {
    const StepFrom *f = (const StepFrom *)p;
    derivatives(f->d, f->m, y, f->u, dy);
}

/* one Dormand-Prince step of length h (dopri5_step.h): zn, k7 = f(zn), err */
static void dpStep(const StepFrom *f, double h, double zn[NX], double k7[NX], double err[NX]) {
    dopri5Step(rhs, f, f->z, f->k1, h, zn, k7, err);
}

static double errorNorm(const ModelData *d, const double z[NX], const double zn[NX],
                        const double err[NX]) {
    double e = 0.0;
    int i;
    for (i = 0; i < NX; i++) {
        const double s = d->tol * (nominal[i] + fmax(fabs(z[i]), fabs(zn[i])));
        const double r = fabs(err[i]) / s;
        if (!(r <= e)) e = r;     /* NaN propagates */
    }
    return e;
}

/* which side of a boundary: the contact gap (kind 0, crossed when the mode
   changes) or the travel limit (kind 1, |x_n| >= x_limit) */
static bool crossedAt(const ModelData *d, int kind, int m, const double z[NX]) {
    if (kind == 1) return fabs(travel(z)) >= travelLimit(d);
    return m == MODE_FREE ? contactGap(z) > 0.0 : !(contactGap(z) > 0.0);
}

/* signed distance, > 0 on the crossed side */
static double beyond(const ModelData *d, int kind, int m, const double z[NX]) {
    if (kind == 1) return fabs(travel(z)) - travelLimit(d);
    return m == MODE_FREE ? contactGap(z) : -contactGap(z);
}

/* for contact_locate.h: the state tau into the step */
static void stepTo(const void *p, double tau, double *zt) {
    double k7[NX], err[NX];
    dpStep((const StepFrom *)p, tau, zt, k7, err);
}

static double beyondOf(const void *p, const double *z) {
    const StepFrom *f = (const StepFrom *)p;
    return beyond(f->d, f->kind, f->m, z);
}

static int crossedOf(const void *p, const double *z) {
    const StepFrom *f = (const StepFrom *)p;
    return crossedAt(f->d, f->kind, f->m, z);
}

/* the contact gap x_n and its rate v_n are states */
static void gapOf(const void *p, const double *z, double *g, double *rate) {
    (void)p;
    *g = z[0];
    *rate = z[2];
}

Status buildFlow(ModelInstance *comp) {
    const ModelData *d = &comp->s.d;
    const double s2 = sin(d->q2_0);
    if (!(fabs(s2) > 1e-6)) {
        logError(comp, "q2_0 = %g rad puts the arm on its stretched/folded singularity "
                 "(|sin q2_0| must be > 1e-6).", d->q2_0);
        return Error;
    }
    if (!(d->m2 * d->lc2 * d->lc2 + d->I2 > 0.0)) {
        logError(comp, "m2 lc2^2 + I2 = %g must be > 0 (link 2 needs inertia about its joint).",
                 d->m2 * d->lc2 * d->lc2 + d->I2);
        return Error;
    }
    comp->flow.built = comp->s.d;
    comp->flow.ready = true;
    return OK;
}

/* not used by this model (declared by the shared header for flow.c) */
void expmTimes(int dim, const double *A, double tau, double *E) {
    (void)dim; (void)A; (void)tau; (void)E;
}

Status advanceExact(ModelInstance *comp, double h, bool stopAtEvent,
                    double *advanced, bool *event) {
    ModelData *d = &comp->s.d;
    double z[NX], u[NU], k1[NX], zn[NX], k7[NX], err[NX], zb[NX];
    double tloc = 0.0, hs, tol;
    long steps = 0;
    int m, i, nCross = 0;
    bool limitHit;

    *event = false;
    *advanced = 0.0;
    if (!comp->flow.ready && buildFlow(comp) != OK) return Error;
    getStates(d, z);
    getInputs(d, u);
    m = modeFromState(comp);
    tol = 4.0 * DBL_EPSILON * (fabs(comp->s.time) + h);
    limitHit = crossedAt(d, 1, m, z);
    derivatives(d, m, z, u, k1);
    hs = d->h_int > 0.0 ? d->h_int : h;

    while (!limitHit && h - tloc > tol) {
        double en, fac, rem = h - tloc, tg, zt[NX];
        int kind;
        StepFrom sc, sl;
        ContactCrossing cc, cl;
        if (hs >= rem || rem - hs <= tol) hs = rem;
        if (++steps > MAX_STEPS) {
            logError(comp, "DoStep: more than %ld integration steps for one step of %g s at "
                     "t = %.17g s; use a shorter communication step or a larger tol.",
                     MAX_STEPS, h, comp->s.time);
            return Error;
        }
        sc = (StepFrom){d, 0, m, z, u, k1};
        sl = (StepFrom){d, 1, m, z, u, k1};
        dpStep(&sc, hs, zn, k7, err);
        en = errorNorm(d, z, zn, err);
        if (!(en <= 1.0)) {                       /* rejected (or not finite) */
            if (!isfinite(en)) {
                for (i = 0; i < NX && isfinite(k1[i]); i++) {}
                if (i < NX) {
                    logError(comp, "DoStep: the end effector (x_n = %g m, x_tan = %g m) is out "
                             "of the arm's reach or on a singularity at t = %.17g s.",
                             z[0], z[1], comp->s.time + tloc);
                    return Error;
                }
                fac = 0.2;
            } else {
                fac = fmax(0.2, 0.9 * pow(en, -0.2));
            }
            hs *= fac;
            if (hs <= 16.0 * DBL_EPSILON * (fabs(comp->s.time) + h)) {
                logError(comp, "DoStep: step size %g s underflows at t = %.17g s, x_n = %g m, "
                         "x_tan = %g m (the arm is at a singularity, stretched or folded, or "
                         "its state does not stay finite).", hs, comp->s.time + tloc, z[0], z[1]);
                return Error;
            }
            continue;
        }
        /* accepted: a contact change or the travel limit inside? */
        cc = (ContactCrossing){&sc, NX, m == MODE_FREE, stepTo, beyondOf, crossedOf, gapOf};
        cl = (ContactCrossing){&sl, NX, m == MODE_FREE, stepTo, beyondOf, crossedOf, NULL};  /* no graze */
        tg = contactInStep(&cc, z, zn, hs, zt);
        kind = tg > 0.0 ? 0 : -1;
        if (crossedAt(d, 1, m, zn)) {
            double zl[NX];
            double tl = contactLocate(&cl, z, 0.0, hs, tol, zl, zt);
            double tc = kind == 0 ? contactLocate(&cc, z, 0.0, tg, tol, zb, zt) : 2.0 * hs;
            if (tl <= tc) {
                tloc += tl;
                memcpy(z, zl, sizeof(z));
                limitHit = true;
                break;
            }
            tg = tc;
        } else if (kind == 0) {
            tg = contactLocate(&cc, z, 0.0, tg, tol, zb, zt);
        }
        if (kind == 0) {
            tloc += tg;
            memcpy(z, zb, sizeof(z));
            m = 1 - m;
            comp->flow.nCrossings++;
            logEvent(comp, "t = %.17g s: contact %s inside DoStep (x_n = %.3g m, "
                     "v_n = %.6g m/s).", comp->s.time + tloc,
                     m == MODE_CONTACT ? "made" : "broken", z[0], z[2]);
            derivatives(d, m, z, u, k1);
            limitHit = crossedAt(d, 1, m, z);
            if (++nCross > MAX_CROSSINGS) {
                logError(comp, "DoStep: more than %d contact changes within one step of "
                         "%g s at t = %.17g s (chattering).", MAX_CROSSINGS, h, comp->s.time);
                return Error;
            }
            if (stopAtEvent) { *event = true; break; }
            continue;                  /* keep hs: the step size suits the dynamics */
        }
        tloc += hs;
        memcpy(z, zn, sizeof(z));
        memcpy(k1, k7, sizeof(k1));
        fac = en > 0.0 ? fmin(5.0, 0.9 * pow(en, -0.2)) : 5.0;
        if (rem - hs > tol || fac < 1.0) d->h_int = hs * fac;   /* not a truncated last step */
        hs *= fac;
    }
    if (tloc > h) tloc = h;
    setStates(d, z);
    comp->s.mode = m;
    comp->s.modeValid = true;
    *advanced = (h - tloc <= tol) ? h : tloc;
    if (limitHit) {
        comp->flow.nLimits++;
        comp->s.limitReached = true;
    }
    for (i = 0; i < NX; i++)
        if (!isfinite(z[i])) {
            logError(comp, "DoStep: state %d = %g is not finite at t = %.17g s.", i, z[i],
                     comp->s.time + *advanced);
            return Error;
        }
    return OK;
}
