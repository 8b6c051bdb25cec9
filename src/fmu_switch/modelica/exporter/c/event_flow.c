/*
 * event_flow.c -- adaptive Co-Simulation integrator of exported models on the generic event
 * path (fmu_events.h): any number of relations and when-clauses, events located inside a
 * step, the event iteration applied there, and the integration restarted after each.
 *
 * Behind buildFlow/advanceExact of fmu_model.h, in place of fmus/src/flow.c.  The same
 * integrator as c/rk_flow.c (Dormand-Prince 5(4), FSAL, its 4th-order continuous extension,
 * Hairer-Norsett-Wanner II.6; written here because the FMU carries its own solver), with the
 * single contact gap replaced by the model's indicators: an event is due where some
 * indicator disagrees with its latch (relation) or with the memory of its when-condition.
 * That is watched at the end of every accepted step and at interior points of the
 * extension, and located by bisection on the extension to a few ulp of the time; the state
 * just past the crossing goes through eventIteration (reinit, discrete updates with pre()
 * values, latches), and the step restarts from there with the new right-hand side.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "fmu_events.h"
#include "not_finite.h"
#include "dopri5.h"

#define RTOL          1e-10
#define ATOL          1e-12     /* times the state's nominal */
#define MAX_STEPS     20000000L /* per doStep: bounds the CPU of one call */
#define MAX_CROSSINGS 100000    /* per doStep: guards against chattering (Zeno) */
#define N_PROBE       4         /* interior points of a step watched for a short event */

static const double nominal[NX] = STATE_NOMINALS;


static bool limitOn(const double z[NX], double L) { return fabs(travel(z)) >= L; }

/* which = 0: an event due; 1: the travel limit reached */
static bool on(const ModelData *d, int which, double t, const double z[NX], double L) {
    return which == 0 ? stateEventsPending(d, t, z) : limitOn(z, L);
}

/* first theta in (lo, hi] where the predicate turns on; bisection on the extension */
static double locate(const ModelData *d, const Dense *D, double lo, double hi, int which,
                     double t0, double dt, double L, double tol) {
    double z[NX];
    int it;
    for (it = 0; it < 200 && (hi - lo) * dt > tol; it++) {
        const double mid = 0.5 * (lo + hi);
        dense(D, mid, z);
        if (on(d, which, t0 + mid * dt, z, L)) hi = mid; else lo = mid;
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
    ModelData *d = &comp->s.d;
    double u[NU], z[NX], zn[NX], zt[NX], k1[NX], k2[NX], k3[NX], k4[NX], k5[NX], k6[NX], k7[NX];
    const double t0 = comp->s.time, L = travelLimit(d);
    double t = 0.0, dt, tol;
    long steps = 0;
    int i, nCross = 0;
    bool limitHit = false;

    *event = false;
    *advanced = 0.0;
    if (!F->ready) buildFlow(comp);
    getInputs(d, u);
    getStates(d, z);
    tol = 4.0 * DBL_EPSILON * (fabs(t0) + h);
    /* the last accepted step length, in ModelData: part of the FMU state */
    dt = d->dtLast > 0 ? d->dtLast : h;
    if (limitOn(z, L)) limitHit = true;
    /* an input, parameter or state set since the last step may have moved a relation */
    if (!limitHit && eventsPending(d, t0, z)) {
        if (settleEvents(comp, t0, z) != OK) return Error;
        if (stopAtEvent) *event = true;
    }
    derivatives(d, MODE_FREE, z, u, k1);

    while (!limitHit && !*event && h - t > tol) {
        double err = 0.0, scale, theta = 1.0, lo = 0.0, at;
        Dense D;
        int hit = -1, p;
        bool beyond = false;   /* a stage past a relation: its branch evaluated beyond its event */
        /* a time event inside the step ends the integration step there, exactly */
        const double tn = nextTimeEvent(d, t0 + t);
        const bool timeEvent = tn - t0 < h - tol;
        const double stop = timeEvent ? tn - t0 : h;
        if (dt > stop - t) dt = stop - t;
        if (++steps > MAX_STEPS) {
            logError(comp, "DoStep: more than %ld integrator steps for one step of %g s at "
                     "t = %.17g s; use a shorter communication step.", MAX_STEPS, h, t0);
            return Error;
        }
        for (i = 0; i < NX; i++) zt[i] = z[i] + dt * a21 * k1[i];
        beyond = beyond || stateEventsPending(d, t0 + t + dt, zt);
        derivatives(d, MODE_FREE, zt, u, k2);
        for (i = 0; i < NX; i++) zt[i] = z[i] + dt * (a31 * k1[i] + a32 * k2[i]);
        beyond = beyond || stateEventsPending(d, t0 + t + dt, zt);
        derivatives(d, MODE_FREE, zt, u, k3);
        for (i = 0; i < NX; i++) zt[i] = z[i] + dt * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        beyond = beyond || stateEventsPending(d, t0 + t + dt, zt);
        derivatives(d, MODE_FREE, zt, u, k4);
        for (i = 0; i < NX; i++)
            zt[i] = z[i] + dt * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        beyond = beyond || stateEventsPending(d, t0 + t + dt, zt);
        derivatives(d, MODE_FREE, zt, u, k5);
        for (i = 0; i < NX; i++)
            zt[i] = z[i] + dt * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] +
                                 a65 * k5[i]);
        beyond = beyond || stateEventsPending(d, t0 + t + dt, zt);
        derivatives(d, MODE_FREE, zt, u, k6);
        for (i = 0; i < NX; i++)
            zn[i] = z[i] + dt * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] +
                                 a76 * k6[i]);
        beyond = beyond || stateEventsPending(d, t0 + t + dt, zn);
        derivatives(d, MODE_FREE, zn, u, k7);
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
                /* a branch not a number past its own event (as in rk_flow.c): the crossing
                   is within tol of here; step just past it along the derivative */
                double sp = tol;
                int j;
                for (j = 0; j < 64; j++, sp *= 2.0) {
                    for (i = 0; i < NX; i++) zt[i] = z[i] + sp * k1[i];
                    if (stateEventsPending(d, t0 + t + sp, zt)) break;
                }
                if (j < 64 && sp < 1e6 * tol) {
                    memcpy(z, zt, sizeof(z));
                    t += sp;
                    at = t0 + t;
                    hit = 0;
                    goto event_here;
                }
            }
            if (dt < tol) {
                if (!isfinite(err)) {
                    char what[1024];
                    notFiniteAlong(d, MODE_FREE, z, k1, u, dt / scale, what, sizeof(what));
                    logError(comp, "DoStep: a value of the model is not a number at t = %.17g s "
                             "inside its current branches, with no event to end them: %s.",
                             t0 + t, what);
                }
                else
                    logError(comp, "DoStep: the integrator step fell below %g s at t = %.17g s "
                             "(the model is too stiff).", tol, t0 + t);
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
        /* the first probe point (interior ones, then the end) where something is due;
           then whichever of event and travel limit comes first inside (lo, th] */
        for (p = 1; p <= N_PROBE && hit < 0; p++) {
            const double th = (double)p / N_PROBE;
            double zp[NX];
            bool ev, lim;
            if (p == N_PROBE) memcpy(zp, zn, sizeof(zp)); else dense(&D, th, zp);
            ev = stateEventsPending(d, t0 + t + th * dt, zp);
            lim = limitOn(zp, L);
            if (ev && lim) {
                const double te = locate(d, &D, lo, th, 0, t0 + t, dt, L, tol);
                const double tl = locate(d, &D, lo, th, 1, t0 + t, dt, L, tol);
                if (te < tl) { hit = 0; theta = te; } else { hit = 1; theta = tl; }
            } else if (ev) {
                hit = 0;
                theta = locate(d, &D, lo, th, 0, t0 + t, dt, L, tol);
            } else if (lim) {
                hit = 1;
                theta = locate(d, &D, lo, th, 1, t0 + t, dt, L, tol);
            }
            lo = th;
        }
        if (hit < 0) {                           /* accepted, nothing due */
            memcpy(z, zn, sizeof(z));
            memcpy(k1, k7, sizeof(k1));
            t += dt;
            d->dtLast = dt;
            scale = err > 0 ? fmin(5.0, fmax(0.2, 0.9 * pow(err, -0.2))) : 5.0;
            dt *= scale;
            if (!timeEvent || t < stop - tol) continue;
            t = stop;                            /* at the time event: its instant exactly */
            at = tn;
        } else {
            if (theta >= 1.0) memcpy(z, zn, sizeof(z)); else dense(&D, theta, z);
            t += theta * dt;
            at = t0 + t;
        }
    event_here:
        setStates(d, z);
        if (hit == 1) { limitHit = true; break; }
        if (settleEvents(comp, at, z) != OK) return Error;
        if (++nCross > MAX_CROSSINGS) {
            logError(comp, "DoStep: more than %d events within one step of %g s at t = %.17g s "
                     "(chattering, or a Zeno accumulation of events).", MAX_CROSSINGS, h, t0);
            return Error;
        }
        derivatives(d, MODE_FREE, z, u, k1);
        if (limitOn(z, L)) { limitHit = true; break; }
        if (stopAtEvent) *event = true;
    }
    return finishEventStep(comp, z, t, h, tol, limitHit, t0, advanced, stopAtEvent, event);
}
