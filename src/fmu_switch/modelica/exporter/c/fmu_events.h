/*
 * fmu_events.h -- the generic event path of exported models (fmu_switch.modelica.exporter):
 * every relation and every when-condition of the model an event indicator, the discrete
 * state (latched relations, discrete variables, the memory of each when-condition) in
 * ModelData, and the event iteration on the front end's transition code.
 *
 * The FMI layer (fmus/src/fmi2Functions.c, fmi3Functions.c, fmu_core.c) is used
 * unchanged; event_core.c provides the event hooks of fmu_model.h for any number of events,
 * in place of fmus/src/contact_events.c (one contact relation).  The shared layer's
 * contact mode stays MODE_FREE.
 *
 * config.h of such a model defines NE (model events), NZ = NE + 2 (then the travel limit
 * margins) and ModelData with w[NW] (workspace of the generated code: observed slots, the
 * discrete variables among them, then the latches), cpre[NE] (the when-conditions' values
 * at the last event), initialized, passes and moved.
 */
#ifndef FMU_EVENTS_H
#define FMU_EVENTS_H

#include <float.h>
#include "fmu_model.h"

/* ---------- implemented by model.c ---------- */
/* per event: the workspace slot of a relation's latch, -1 for a when-branch */
extern const int eventLatch[NE];
/* per event: the when-clause a branch belongs to (its branches in order: an elsewhen acts
   only where no earlier branch of the clause acts), -1 for a relation */
extern const int eventGroup[NE];
/* per event: the condition in Modelica, for the log */
extern const char *const eventCondition[NE];
/* per event: how it is timed (EVENT_STATE ... EVENT_CHANGE below) */
extern const int eventTiming[NE];
/* per time event: +1 if its condition holds from the instant on (time >= T), -1 if until it */
extern const int eventDirection[NE];
/* per change(v) event: the workspace slot of v, else -1 */
extern const int eventWatched[NE];
/* the instant of each time event (EVENT_TIME, EVENT_SAMPLE) from the parameters and the
   discrete state, INFINITY for the other events */
void   modelEventTimes(const ModelData *d, double T[NE]);
/* the indicators of the model's events at (t, z): > 0 exactly while the condition holds */
void modelIndicators(const ModelData *d, double t, const double z[NX], double g[NE]);
/* what event k does at (t, z) with the pre-event workspace w: writes the changed discrete
   variables / latch into w and the (reinitialised) state into out */
void modelTransition(const ModelData *d, int k, double t, const double z[NX], double w[NW],
                     double out[NX]);
/* discrete start values, then latches and when-memories from the current state */
void initialDiscrete(ModelData *d);

/* how an event is timed (Modelica 3.5, 3.7.5 and 8.5) */
enum {
    EVENT_STATE = 0,   /* a relation of the state (and time): located on the motion */
    EVENT_TIME = 1,    /* time >= T, T of parameters (and discrete variables): at T exactly */
    EVENT_SAMPLE = 2,  /* sample(start, interval): at start + n interval exactly */
    EVENT_INITIAL = 3, /* initial(): acts once, at the end of initialization */
    EVENT_CHANGE = 4   /* change(v): acts in the event iteration where v changed */
};
/* a time event's condition holds from T - TIME_EVENT_SLACK |T| on: the instant as the
   master's time arithmetic reaches it (t0 + (T - t0) may be T less one ulp) */
#define TIME_EVENT_SLACK (4.0 * DBL_EPSILON)

/* ---------- event_core.c ---------- */
/* the timed events' indicators at time t, in place of the relation's value: +1/-1 from the
   instant T[k] itself (time events), -1 (initial()), +1 where v changed (change(v)) */
void   timedIndicators(const ModelData *d, double t, const double T[NE], double g[NE]);
/* a sample's count and next instant: the first instant after the start time */
void   firstSample(ModelData *d, int count, int next, double start, double interval);
/* the earliest instant of a time event after t, INFINITY if none */
double nextTimeEvent(const ModelData *d, double t);
/* like eventsPending, for the events located on the motion only (EVENT_STATE) */
bool   stateEventsPending(const ModelData *d, double t, const double z[NX]);
/* does some indicator disagree with its latch or when-memory at (t, z)? */
bool   eventsPending(const ModelData *d, double t, const double z[NX]);
/* one pass of the event iteration at time t (all events with the pre-pass values, as
   Modelica's simultaneous semantics asks): the number of events that acted; *moved is set
   when a reinit changed the continuous state.  tau > 0: an indicator that changes sign
   within tau along the current motion counts as crossed (Model Exchange) */
int    eventPass(ModelInstance *comp, double t, bool *moved, double tau);
/* passes until none acts (at most MAX_EVENT_PASSES, else Error, logged) */
Status eventIteration(ModelInstance *comp, double t, bool *moved);
/* the event iteration of a Co-Simulation step at time t, counted; z: the state after it */
Status settleEvents(ModelInstance *comp, double t, double z[]);
/* the workspace with each relation's latch as its indicator says at (t, z): a master's trial
   state past a crossing (Model Exchange); true when some latch differs from the model's */
bool   latchesAt(const ModelData *d, double t, const double z[NX], double w[NW]);
/* the end of an event-path doStep (event_exact.c, event_flow.c), a time event due at its
   end included */
Status finishEventStep(ModelInstance *comp, double z[], double t, double h, double tol,
                       bool limitHit, double t0, double *advanced, bool stopAtEvent,
                       bool *event);

#define MAX_EVENT_PASSES 100

#endif
