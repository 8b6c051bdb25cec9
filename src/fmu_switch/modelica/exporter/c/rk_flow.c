/*
 * rk_flow.c -- adaptive Co-Simulation integrator with located events, for exported
 * models that are not piecewise affine (fmu_switch.modelica.exporter).
 *
 * Drop-in for fmus/src/flow.c behind the same two functions of fmu_model.h
 * (buildFlow, advanceExact): the FMI layer (fmu_core.c, fmi2Functions.c) is unchanged.
 * Where flow.c integrates each contact mode with its exact matrix exponential, this file
 * integrates dz/dt = f(z, u) (u held over the step, the mode fixed between events) with
 * the embedded Runge-Kutta pair of Dormand and Prince, 5(4), FSAL, with its 4th-order
 * continuous extension (Hairer, Norsett, Wanner, Solving ODEs I, II.6), written here
 * because the FMU must carry its own solver (no SUNDIALS on every machine).
 *
 * Error control per component: |err_i| <= ATOL * nominal_i + RTOL * |z_i|.
 * Events: the contact gap g(z) (contact for g > 0) and the travel limit
 * |travel(z)| = travelLimit are watched on every accepted step, at its end and at
 * interior points of the continuous extension (so that a contact shorter than a step is
 * seen), and located by bisection on the continuous extension to a few ulp of the time;
 * the integration restarts in the new mode from just past the crossing, as flow.c does.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "not_finite.h"
#include "dopri5.h"

#define RTOL          1e-10
#define ATOL          1e-12     /* times the state's nominal */
#define MAX_STEPS     20000000L /* per doStep: bounds the CPU of one call */
#define MAX_CROSSINGS 100000    /* per doStep: guards against chattering */
#define N_PROBE       4         /* interior points of a step watched for a graze */

static const double nominal[NX] = STATE_NOMINALS;

typedef struct {
    const ModelData *d;
    int mode;
    double u[NU];
} Rhs;

static void f(const Rhs *r, const double z[NX], double dz[NX]) {
    derivatives(r->d, r->mode, z, r->u, dz);
}


/* is the event of this mode on at z?  contact made (free: g > 0), contact broken
   (contact: g <= 0), travel limit reached */
static bool contactChange(int mode, const double z[NX]) {
    const double g = contactGap(z);
    return mode == MODE_CONTACT ? !(g > 0) : g > 0;
}

static bool limitOn(const double z[NX], double L) { return fabs(travel(z)) >= L; }

/* first theta in (0, 1] where the predicate turns on; bisection on the extension */
static double locate(const Dense *D, double lo, double hi, int mode, int which, double L,
                     double dt, double tol) {
    double z[NX];
    int it;
    for (it = 0; it < 200 && (hi - lo) * dt > tol; it++) {
        const double mid = 0.5 * (lo + hi);
        bool on;
        dense(D, mid, z);
        on = which == 0 ? contactChange(mode, z) : limitOn(z, L);
        if (on) hi = mid; else lo = mid;
    }
    return hi;
}

Status buildFlow(ModelInstance *comp) {
    comp->flow.ready = true;
    comp->flow.built = comp->s.d;
    return OK;
}

Status advanceExact(ModelInstance *comp, double h, bool stopAtEvent,
                    double *advanced, bool *event) {
    Flow *F = &comp->flow;
    Rhs r;
    double z[NX], zn[NX], zt[NX], k1[NX], k2[NX], k3[NX], k4[NX], k5[NX], k6[NX], k7[NX];
    double t = 0.0, dt, tol;
    const double L = travelLimit(&comp->s.d);
    long steps = 0;
    int i, nCross = 0;
    bool limitHit = false;

    *event = false;
    *advanced = 0.0;
    if (!F->ready) buildFlow(comp);
    r.d = &comp->s.d;
    getInputs(&comp->s.d, r.u);
    getStates(&comp->s.d, z);
    r.mode = modeFromState(comp);
    tol = 4.0 * DBL_EPSILON * (fabs(comp->s.time) + h);
    /* the last accepted step length is kept between calls (cache[0].h is free here) */
    dt = F->cache[0].h > 0 ? F->cache[0].h : h;
    if (limitOn(z, L)) limitHit = true;
    f(&r, z, k1);

    while (!limitHit && h - t > tol) {
        double err = 0.0, scale;
        Dense D;
        int hit = -1;
        double theta = 1.0;
        bool beyond = false;   /* a stage past the mode's relation: its branch evaluated beyond its event */
        if (dt > h - t) dt = h - t;
        if (++steps > MAX_STEPS) {
            logError(comp, "DoStep: more than %ld integrator steps for one step of %g s at "
                     "t = %.17g s; use a shorter communication step.", MAX_STEPS, h,
                     comp->s.time);
            return Error;
        }
        for (i = 0; i < NX; i++) zt[i] = z[i] + dt * a21 * k1[i];
        beyond |= contactChange(r.mode, zt);
        f(&r, zt, k2);
        for (i = 0; i < NX; i++) zt[i] = z[i] + dt * (a31 * k1[i] + a32 * k2[i]);
        beyond |= contactChange(r.mode, zt);
        f(&r, zt, k3);
        for (i = 0; i < NX; i++) zt[i] = z[i] + dt * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        beyond |= contactChange(r.mode, zt);
        f(&r, zt, k4);
        for (i = 0; i < NX; i++)
            zt[i] = z[i] + dt * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        beyond |= contactChange(r.mode, zt);
        f(&r, zt, k5);
        for (i = 0; i < NX; i++)
            zt[i] = z[i] + dt * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] +
                                 a65 * k5[i]);
        beyond |= contactChange(r.mode, zt);
        f(&r, zt, k6);
        for (i = 0; i < NX; i++)
            zn[i] = z[i] + dt * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] +
                                 a76 * k6[i]);
        beyond |= contactChange(r.mode, zn);
        f(&r, zn, k7);
        for (i = 0; i < NX; i++) {
            const double e = dt * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] +
                                   e6 * k6[i] + e7 * k7[i]);
            const double sc = ATOL * nominal[i] + RTOL * fmax(fabs(z[i]), fabs(zn[i]));
            const double q = fabs(e) / sc;
            if (!(q <= err)) err = q;            /* NaN propagates as a rejection */
        }
        if (!(err <= 1.0)) {                     /* rejected (or not finite) */
            scale = isfinite(err) ? fmax(0.2, 0.9 * pow(err, -0.2)) : 0.1;
            dt *= scale;
            if (dt < tol && !isfinite(err) && beyond) {
                /* The mode's branch is not a number past its own event (x^1.5 of a
                   negative x): every step long enough to reach the crossing was refused,
                   and the crossing is within tol of here. Step just past it along the
                   derivative (as the bisection below steps just past a located event). */
                double s = tol;
                int j;
                for (j = 0; j < 64; j++, s *= 2.0) {
                    for (i = 0; i < NX; i++) zt[i] = z[i] + s * k1[i];
                    if (contactChange(r.mode, zt)) break;
                }
                if (j < 64 && s < 1e6 * tol) {
                    memcpy(z, zt, sizeof(z));
                    t += s;
                    goto switch_mode;
                }
            }
            if (dt < tol) {
                if (!isfinite(err)) {
                    char what[1024];
                    notFiniteAlong(r.d, r.mode, z, k1, r.u, dt / scale, what, sizeof(what));
                    logError(comp, "DoStep: a value of the model is not a number at t = %.17g s "
                             "inside its current branch (%s), with no event to end it: %s.",
                             comp->s.time + t, r.mode == MODE_CONTACT ? "contact" : "free", what);
                }
                else
                    logError(comp, "DoStep: the integrator step fell below %g s at t = %.17g s "
                             "(the model is too stiff).", tol, comp->s.time + t);
                return Error;
            }
            continue;
        }
        for (i = 0; i < NX; i++) {
            const double diff = zn[i] - z[i], bspl = dt * k1[i] - diff;
            D.r1[i] = z[i];
            D.r2[i] = diff;
            D.r3[i] = bspl;
            D.r4[i] = diff - dt * k7[i] - bspl;
            D.r5[i] = dt * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] +
                            d7 * k7[i]);
        }
        /* events: the first probe point (interior ones, then the end) where one is on */
        {
            int p;
            double lo = 0.0;
            for (p = 1; p <= N_PROBE && hit < 0; p++) {
                const double th = (double)p / N_PROBE;
                double zp[NX];
                dense(&D, th, zp);
                if (p == N_PROBE) memcpy(zp, zn, sizeof(zp));
                if (limitOn(zp, L)) hit = 1;
                if (contactChange(r.mode, zp)) {
                    /* whichever comes first */
                    const double tc = locate(&D, lo, th, r.mode, 0, L, dt, tol);
                    if (hit == 1) {
                        const double tl = locate(&D, lo, th, r.mode, 1, L, dt, tol);
                        if (tc < tl) { hit = 0; theta = tc; } else theta = tl;
                    } else {
                        hit = 0;
                        theta = tc;
                    }
                } else if (hit == 1) {
                    theta = locate(&D, lo, th, r.mode, 1, L, dt, tol);
                }
                lo = th;
            }
        }
        if (hit < 0) {                           /* accepted, no event */
            memcpy(z, zn, sizeof(z));
            memcpy(k1, k7, sizeof(k1));
            t += dt;
            F->cache[0].h = dt;
            scale = err > 0 ? fmin(5.0, fmax(0.2, 0.9 * pow(err, -0.2))) : 5.0;
            dt *= scale;
            continue;
        }
        dense(&D, theta, z);                     /* just past the event */
        t += theta * dt;
        if (hit == 1) { limitHit = true; break; }
    switch_mode:
        r.mode = 1 - r.mode;
        F->nCrossings++;
        logEvent(comp, "t = %.17g s: contact %s inside DoStep (gap %.3g m).",
                 comp->s.time + t, r.mode == MODE_CONTACT ? "made" : "broken", contactGap(z));
        if (++nCross > MAX_CROSSINGS) {
            logError(comp, "DoStep: more than %d contact changes within one step of %g s at "
                     "t = %.17g s (chattering).", MAX_CROSSINGS, h, comp->s.time);
            return Error;
        }
        f(&r, z, k1);
        if (limitOn(z, L)) { limitHit = true; break; }
        if (stopAtEvent) { *event = true; break; }
    }
    if (t > h) t = h;
    setStates(&comp->s.d, z);
    comp->s.mode = r.mode;
    comp->s.modeValid = true;
    *advanced = (h - t <= tol) ? h : t;
    if (limitHit) {
        F->nLimits++;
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
