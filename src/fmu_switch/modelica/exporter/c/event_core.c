/*
 * event_core.c -- event iteration of exported models on the generic event path
 * (fmu_events.h), and the event hooks of fmu_model.h for it (in place of
 * fmus/src/contact_events.c, which serves models with one contact relation).
 *
 * Semantics (Modelica 3, 8.5): a relation in an equation is latched between events and
 * re-evaluated at each event (its latch flips when its indicator changes sign); a
 * when-branch acts when its condition becomes true (false at the last event, true now),
 * not at initialization; inside a pass every event that acts sees the values before the
 * pass (pre()), their changes are merged, and passes repeat until no event acts (the
 * event iteration).  Model Exchange: one pass per fmi2NewDiscreteStates, with
 * newDiscreteStatesNeeded while a pass acted (the master loops).  Co-Simulation: the
 * integrator (event_flow.c) locates the first indicator that disagrees with its latch or
 * memory and calls eventIteration there.
 */
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "fmu_events.h"

#define LIMIT_SLACK 1e-10   /* as contact_events.c: the travel limit at the event update */
/* Model Exchange: the look-ahead of the event update, relative to max(1, |t|) s.  CVODE
   locates a root to 100 ulp of (|t| + |step|); the master may stop just before it, where
   the indicator has not changed sign yet.  An indicator that changes sign within this time
   along the current motion is taken as crossed (the event acts up to 1e-10 s early). */
#define ME_LOOKAHEAD 1e-10

static bool disagrees(const ModelData *d, int k, double g) {
    const bool on = g > 0;
    if (eventLatch[k] >= 0) return on != (d->w[eventLatch[k]] > 0.5);
    return on != (d->cpre[k] > 0.5);
}

bool eventsPending(const ModelData *d, double t, const double z[NX]) {
    double g[NE];
    int k;
    modelIndicators(d, t, z, g);
    for (k = 0; k < NE; k++)
        if (disagrees(d, k, g[k])) return true;
    return false;
}

bool stateEventsPending(const ModelData *d, double t, const double z[NX]) {
    double g[NE];
    int k;
    modelIndicators(d, t, z, g);
    for (k = 0; k < NE; k++)
        if (eventTiming[k] == EVENT_STATE && disagrees(d, k, g[k])) return true;
    return false;
}

static bool timed(int k) { return eventTiming[k] == EVENT_TIME || eventTiming[k] == EVENT_SAMPLE; }

void timedIndicators(const ModelData *d, double t, const double T[NE], double g[NE]) {
    int k;
    for (k = 0; k < NE; k++) {
        if (timed(k)) {
            /* the sign from the instant itself: the event is at T, not where a relation
               evaluated in floating point happens to change sign */
            const bool after = t >= T[k] - TIME_EVENT_SLACK * fabs(T[k]);
            g[k] = after == (eventDirection[k] > 0) ? 1.0 : -1.0;
        } else if (eventTiming[k] == EVENT_INITIAL) {
            g[k] = -1.0;
        } else if (eventTiming[k] == EVENT_CHANGE) {
            g[k] = d->w[eventWatched[k]] != d->cmem[k] ? 1.0 : -1.0;
        }
    }
}

void firstSample(ModelData *d, int count, int next, double start, double interval) {
    /* (3.7.5) instants start + n interval, n = 0, 1, ...; those up to the start time are
       the initialization's, where a when-clause does not act (8.6) */
    const double t = d->tStart, slack = TIME_EVENT_SLACK * fabs(t);
    double n = 0.0;
    if (t >= start) n = floor((t - start) / interval);
    while (n > 0 && start + (n - 1.0) * interval > t - slack) n -= 1.0;
    while (start + n * interval <= t + slack) n += 1.0;
    d->w[count] = n;
    d->w[next] = start + n * interval;
}

double nextTimeEvent(const ModelData *d, double t) {
    double next = INFINITY, T[NE];
    int k;
    modelEventTimes(d, T);
    for (k = 0; k < NE; k++)
        if (timed(k) && T[k] - TIME_EVENT_SLACK * fabs(T[k]) > t && T[k] < next) next = T[k];
    return next;
}

/* what event k does, from the values before the pass (y0, w0: pre()), merged into the
   instance's workspace and into the state y1 of the pass; true when it moved the state */
static bool actFrom(ModelData *d, int k, double t, const double y0[NX], const double w0[NW],
                    double y1[NX]) {
    double yk[NX], wk[NW];
    bool moved = false;
    int i;
    memcpy(wk, w0, sizeof(wk));
    modelTransition(d, k, t, y0, wk, yk);
    for (i = 0; i < NW; i++)
        if (wk[i] != w0[i]) d->w[i] = wk[i];
    for (i = 0; i < NX; i++)
        if (yk[i] != y0[i]) {
            y1[i] = yk[i];
            moved = true;
        }
    return moved;
}

int eventPass(ModelInstance *comp, double t, bool *moved, double tau) {
    ModelData *d = &comp->s.d;
    double g[NE], y0[NX], y1[NX], w0[NW];
    bool actedNow[NE];
    int k, i, acted = 0;
    for (k = 0; k < NE; k++) actedNow[k] = false;
    getStates(d, y0);
    memcpy(y1, y0, sizeof(y1));
    memcpy(w0, d->w, sizeof(w0));
    modelIndicators(d, t, y0, g);
    if (tau > 0) {
        /* an indicator that reaches zero within tau along the motion counts as crossed:
           the master's root finder may stop a hair before the root */
        double u[NU], dz[NX], ya[NX], ga[NE];
        getInputs(d, u);
        derivatives(d, MODE_FREE, y0, u, dz);
        for (i = 0; i < NX; i++) ya[i] = y0[i] + tau * dz[i];
        modelIndicators(d, t + tau, ya, ga);
        for (k = 0; k < NE; k++)   /* a timed event is at its instant: no look-ahead */
            if (eventTiming[k] == EVENT_STATE && fabs(g[k]) <= fabs(ga[k] - g[k])) g[k] = ga[k];
    }
    for (k = 0; k < NE; k++) {
        const bool on = g[k] > 0;
        int j;
        bool earlier = false;
        if (!disagrees(d, k, g[k])) continue;
        if (eventLatch[k] < 0) {
            d->cpre[k] = on ? 1.0 : 0.0;   /* the when-condition's memory follows it */
            if (!on) continue;              /* it became false: nothing to do */
            for (j = 0; j < k; j++)         /* an earlier branch of the clause acted */
                if (eventGroup[j] == eventGroup[k] && actedNow[j]) earlier = true;
            if (earlier) continue;
        }
        actedNow[k] = true;
        if (eventTiming[k] == EVENT_CHANGE) {
            /* seen: the next change of v acts again */
            d->cmem[k] = w0[eventWatched[k]];
            d->cpre[k] = 0.0;
        }
        /* every event of this pass from the values before the pass (pre) */
        if (actFrom(d, k, t, y0, w0, y1)) *moved = true;
        logEvent(comp, "t = %.17g s: %s %s (indicator %.3g).", t,
                 eventLatch[k] >= 0 ? "relation" : "when", eventCondition[k], g[k]);
        acted++;
    }
    setStates(d, y1);
    d->tLast = t;
    return acted;
}

/* initial(): the branches that act at the end of initialization, once, from the values
   before (8.6: a when-clause acts at initialization only through initial()) */
static void initialEvents(ModelInstance *comp) {
    ModelData *d = &comp->s.d;
    double y0[NX], y1[NX], w0[NW];
    int k;
    getStates(d, y0);
    memcpy(y1, y0, sizeof(y1));
    memcpy(w0, d->w, sizeof(w0));
    for (k = 0; k < NE; k++) {
        if (eventTiming[k] != EVENT_INITIAL) continue;
        actFrom(d, k, d->tStart, y0, w0, y1);
        logEvent(comp, "t = %.17g s: when initial().", d->tStart);
    }
    setStates(d, y1);
    /* what initial() changed is the start of change(v)'s memory */
    for (k = 0; k < NE; k++)
        if (eventWatched[k] >= 0) d->cmem[k] = d->w[eventWatched[k]];
}

Status settleEvents(ModelInstance *comp, double t, double z[]) {
    bool moved = false;
    const Status status = eventIteration(comp, t, &moved);
    getStates(&comp->s.d, z);
    comp->flow.nCrossings++;
    return status;
}

/* a time event due at the end of a step of h from t0, covered up to t (within tol of h):
   true, its instant in *at */
static bool timeEventAtEnd(const ModelData *d, double t0, double t, double h, double tol,
                    const double z[], double *at) {
    /* from a little before the end: the end itself may be the instant, by a few ulp */
    const double tn = nextTimeEvent(d, t0 + t - 8.0 * tol);
    if (!(tn - t0 <= h + tol) || !eventsPending(d, tn, z)) return false;
    *at = tn;
    return true;
}

bool latchesAt(const ModelData *d, double t, const double z[NX], double w[NW]) {
    double g[NE];
    bool changed = false;
    int k;
    memcpy(w, d->w, sizeof(double) * NW);
    modelIndicators(d, t, z, g);
    for (k = 0; k < NE; k++)
        if (eventLatch[k] >= 0 && eventTiming[k] == EVENT_STATE &&
            (g[k] > 0) != (w[eventLatch[k]] > 0.5)) {
            w[eventLatch[k]] = g[k] > 0 ? 1.0 : 0.0;
            changed = true;
        }
    return changed;
}

Status eventIteration(ModelInstance *comp, double t, bool *moved) {
    int pass;
    for (pass = 0; pass < MAX_EVENT_PASSES; pass++)
        if (eventPass(comp, t, moved, 0.0) == 0) return OK;
    logError(comp, "t = %.17g s: the event iteration did not converge in %d passes (events "
             "that keep re-triggering each other at one instant).", t, MAX_EVENT_PASSES);
    return Error;
}

/* ---------------------------------------------- the event hooks of fmu_model.h */

Status exitInitializationMode(ModelInstance *comp) {
    double z[NX];
    Status status;
    initialStates(&comp->s.d, z);
    setStates(&comp->s.d, z);
    comp->s.d.tStart = comp->s.d.tLast = comp->s.startTime;
    comp->s.d.initialized = 0.0;
    calculateValues(&comp->s.d, MODE_FREE);   /* discrete starts, latches, memories */
    initialEvents(comp);
    comp->s.d.initialized = 1.0;
    comp->s.d.passes = comp->s.d.moved = 0.0;
    comp->s.mode = MODE_FREE;
    comp->s.modeValid = true;
    status = buildFlow(comp);
    if (status > Warning) return status;
    comp->s.state = comp->type == ModelExchange ? EventMode : StepMode;
    return OK;
}

Status getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    ModelData *d = &comp->s.d;
    double z[NX], u[NU];
    size_t i;
    if (checkCount(comp, "GetDerivatives", "nx", nx, NX) != OK ||
        nullPointer(comp, "GetDerivatives", "derivatives[]", dx))
        return Error;
    ensureMode(comp);
    getStates(d, z);
    getInputs(d, u);
    derivatives(d, MODE_FREE, z, u, dx);
    for (i = 0; i < NX; i++)
        if (!isfinite(dx[i])) break;
    if (i < NX) {
        /* as contact_events.c: a master's trial state past a relation's crossing, where the
           latched branch is not a number: the branches that hold there give finite
           values, which the solver drops once it has located the event */
        ModelData trial = *d;
        if (latchesAt(d, comp->s.time, z, trial.w)) derivatives(&trial, MODE_FREE, z, u, dx);
    }
    return OK;
}

Status getEventIndicators(ModelInstance *comp, double ind[], size_t nz) {
    double z[NX];
    if (checkCount(comp, "GetEventIndicators", "ni", nz, NZ) != OK ||
        nullPointer(comp, "GetEventIndicators", "eventIndicators[]", ind))
        return Error;
    ensureMode(comp);
    getStates(&comp->s.d, z);
    modelIndicators(&comp->s.d, comp->s.time, z, ind);
    ind[NE] = travelLimit(&comp->s.d) - travel(z);
    ind[NE + 1] = travelLimit(&comp->s.d) + travel(z);
    return OK;
}

Status updateDiscreteStates(ModelInstance *comp) {
    ModelData *d = &comp->s.d;
    bool moved = false;
    const int acted = eventPass(comp, comp->s.time, &moved, ME_LOOKAHEAD * fmax(1.0, fabs(comp->s.time)));
    if (moved) d->moved = 1.0;
    /* valuesOfContinuousStatesChanged holds for the whole iteration, so that a master
       reading only the last call's flag re-reads the states too */
    comp->valuesOfContinuousStatesChanged = d->moved > 0.5;
    comp->newDiscreteStatesNeeded = acted > 0;
    if (acted > 0) {
        d->passes += 1.0;
        if (d->passes > MAX_EVENT_PASSES) {
            logError(comp, "t = %.17g s: the event iteration did not converge in %d passes "
                     "(events that keep re-triggering each other at one instant).",
                     comp->s.time, MAX_EVENT_PASSES);
            return Error;
        }
    } else {
        d->passes = 0.0;
        d->moved = 0.0;
    }
    comp->s.mode = MODE_FREE;
    comp->s.modeValid = true;
    calculateValues(d, MODE_FREE);
    {   /* the next time event, for the master to stop at (FMI 2 nextEventTime) */
        const double next = nextTimeEvent(d, comp->s.time);
        comp->nextEventTimeDefined = isfinite(next);
        comp->nextEventTime = isfinite(next) ? next : 0.0;
    }
    comp->terminateSimulation = travelLimitReached(comp, LIMIT_SLACK);
    if (comp->terminateSimulation) logTravelLimit(comp, OK, "logEvents");
    return OK;
}


/* The end of an event-path doStep, for either integrator: a time event at the end
 * acted on, the states (z, the first NX values) and the time advanced (h when within
 * tol of it), the travel limit counted and flagged, a non-finite state refused. */
Status finishEventStep(ModelInstance *comp, double z[], double t, double h, double tol,
                       bool limitHit, double t0, double *advanced, bool stopAtEvent, bool *event) {
    int i;
    double at;
    /* a time event at the end of the step (within tol of it) acts in this step */
    if (!limitHit && !*event && h - t <= tol && timeEventAtEnd(&comp->s.d, t0, t, h, tol, z, &at)) {
        setStates(&comp->s.d, z);
        if (settleEvents(comp, at, z) != OK) return Error;
        if (stopAtEvent) *event = true;
    }
    if (t > h) t = h;
    setStates(&comp->s.d, z);
    comp->s.mode = MODE_FREE;
    comp->s.modeValid = true;
    *advanced = (h - t <= tol) ? h : t;
    if (limitHit) {
        comp->flow.nLimits++;
        comp->s.limitReached = true;
    }
    for (i = 0; i < NX; i++)
        if (!isfinite(z[i])) {
            logError(comp, "DoStep: state %d = %g is not finite at t = %.17g s.", i, z[i],
                     t0 + *advanced);
            return Error;
        }
    return OK;
}
