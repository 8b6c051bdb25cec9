/*
 * event_exact.c -- exact-flow Co-Simulation of exported models on the generic event path
 * (fmu_events.h) that are affine in (state, input) for every discrete configuration
 * (latches and discrete variables held): the two-sided wall, the bouncing ball.
 *
 * Behind buildFlow/advanceExact of fmu_model.h, in place of fmus/src/flow.c (one contact
 * relation), with its matrix exponential (fmus/src/expm.c: Pade 13 with scaling and
 * squaring) and matvec (fmus/include/dense.h).  Between events
 * the state follows w(t) = exp(Aug t) w(0), w = [z; u; 1], Aug extracted from the
 * generated derivatives at unit vectors for the current discrete configuration.  Each
 * communication step is covered in N_SUB equal sub-steps (one cached exponential); where
 * an indicator disagrees with its latch or when-memory at the end of a sub-step, the
 * crossing is located by bisection on the exact flow to a few ulp of the time, the event
 * iteration (eventIteration) acts there, Aug is rebuilt and the step goes on.  A crossing
 * and re-crossing inside one sub-step (a graze shorter than h / N_SUB) is not seen: unlike
 * flow.c, which bounds the gap's motion with its derivatives, the indicators here are any
 * functions of the state.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "dense.h"
#include "fmu_events.h"

#define N_SUB         4         /* sub-steps per communication step, watched for events */
#define MAX_EVENTS    100000    /* per doStep: guards against chattering (Zeno) */

/* Aug of the current discrete configuration (d->w) */
static void augmented(const ModelData *d, double *Aug) {
    double z[NX], u[NU], c[NX], dz[NX];
    int i, j;
    memset(Aug, 0, sizeof(double) * NA * NA);
    for (i = 0; i < NX; i++) z[i] = 0.0;
    for (j = 0; j < NU; j++) u[j] = 0.0;
    derivatives(d, MODE_FREE, z, u, c);
    for (j = 0; j < NX + NU; j++) {
        if (j < NX) z[j] = 1.0; else u[j - NX] = 1.0;
        derivatives(d, MODE_FREE, z, u, dz);
        for (i = 0; i < NX; i++) Aug[i * NA + j] = dz[i] - c[i];
        if (j < NX) z[j] = 0.0; else u[j - NX] = 0.0;
    }
    for (i = 0; i < NX; i++) Aug[i * NA + NA - 1] = c[i];
}

Status buildFlow(ModelInstance *comp) {
    comp->flow.ready = true;
    comp->flow.built = comp->s.d;
    comp->flow.cache[0].h = 0.0;
    return OK;
}

/* exp(Aug hs), cached in flow.cache[0] with the Aug it belongs to in flow.Aug[0] */
static const double *subStep(Flow *F, const double *Aug, double hs) {
    if (F->cache[0].h != hs || memcmp(F->Aug[0], Aug, sizeof(double) * NA * NA) != 0) {
        memcpy(F->Aug[0], Aug, sizeof(double) * NA * NA);
        expmTimes(NA, Aug, hs, F->cache[0].Phi);
        F->cache[0].h = hs;
        F->nExpm++;
    }
    return F->cache[0].Phi;
}

static void flowTo(Flow *F, const double *Aug, double tau, const double *w0, double *w) {
    double E[NA * NA];
    expmTimes(NA, Aug, tau, E);
    F->nExpm++;
    matvec(NA, E, w0, w);
}

static bool limitReachedAt(const double *w, double L) { return fabs(travel(w)) >= L; }

Status advanceExact(ModelInstance *comp, double h, bool stopAtEvent,
                    double *advanced, bool *event) {
    Flow *F = &comp->flow;
    ModelData *d = &comp->s.d;
    double Aug[NA * NA], w[NA], wn[NA], u[NU];
    const double t0 = comp->s.time, L = travelLimit(d);
    const double tol = 4.0 * DBL_EPSILON * (fabs(t0) + h);
    double t = 0.0;
    int i, nEvents = 0;
    bool limitHit = false;

    *event = false;
    *advanced = 0.0;
    if (!F->ready) buildFlow(comp);
    getInputs(d, u);
    getStates(d, w);
    if (limitReachedAt(w, L)) limitHit = true;
    if (!limitHit && eventsPending(d, t0, w)) {
        if (settleEvents(comp, t0, w) != OK) return Error;
        if (stopAtEvent) *event = true;
    }
    for (i = 0; i < NU; i++) w[NX + i] = u[i];
    w[NA - 1] = 1.0;
    augmented(d, Aug);

    while (!limitHit && !*event && h - t > tol) {
        /* a time event inside the step ends the sub-step there, exactly */
        const double tn = nextTimeEvent(d, t0 + t);
        const bool timeEvent = tn - t0 < h - tol && tn - t0 <= t + h / N_SUB;
        const double hs = timeEvent ? tn - t0 - t : fmin(h / N_SUB, h - t);
        double at;
        bool ev, lim;
        matvec(NA, subStep(F, Aug, hs), w, wn);
        ev = stateEventsPending(d, t0 + t + hs, wn);
        lim = limitReachedAt(wn, L);
        if (!ev && !lim) {
            memcpy(w, wn, sizeof(w));
            t += hs;
            if (!timeEvent) continue;
            at = tn;                             /* at the time event: its instant exactly */
        } else {   /* the first instant in (0, hs] where an event is due or the limit reached */
            double lo = 0.0, hi = hs, wm[NA];
            int it;
            for (it = 0; it < 200 && hi - lo > tol; it++) {
                const double mid = 0.5 * (lo + hi);
                flowTo(F, Aug, mid, w, wm);
                if (stateEventsPending(d, t0 + t + mid, wm) || limitReachedAt(wm, L)) {
                    hi = mid;
                    memcpy(wn, wm, sizeof(wn));
                } else {
                    lo = mid;
                }
            }
            memcpy(w, wn, sizeof(w));
            t += hi;
            at = t0 + t;
        }
        setStates(d, w);
        if (limitReachedAt(w, L)) { limitHit = true; break; }
        if (settleEvents(comp, at, w) != OK) return Error;
        if (++nEvents > MAX_EVENTS) {
            logError(comp, "DoStep: more than %d events within one step of %g s at t = %.17g s "
                     "(chattering, or a Zeno accumulation of events).", MAX_EVENTS, h, t0);
            return Error;
        }
        augmented(d, Aug);
        if (limitReachedAt(w, L)) { limitHit = true; break; }
        if (stopAtEvent) *event = true;
    }
    return finishEventStep(comp, w, t, h, tol, limitHit, t0, advanced, stopAtEvent, event);
}
