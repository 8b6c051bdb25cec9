/*
 * fmu_events.h -- the generic event path of exported models (fmu_switch.modelica.exporter):
 * every relation and every when-condition of the model an event indicator, the discrete
 * state (latched relations, discrete variables, the memory of each when-condition) in
 * ModelData, and the event iteration on the front end's transition code.
 *
 * The FMI layer (fmus/src/fmi2Functions.c, fmi3Functions.c) and fmus/src/fmu_core.c are
 * used unchanged: fmu_core_events.c compiles fmu_core.c with the three functions that know
 * about the single contact relation renamed out of the way, and event_core.c provides them
 * for any number of events.  The shared layer's contact mode stays MODE_FREE.
 *
 * config.h of such a model defines NE (model events), NZ = NE + 2 (then the travel limit
 * margins) and ModelData with w[NW] (workspace of the generated code: observed slots, the
 * discrete variables among them, then the latches), cpre[NE] (the when-conditions' values
 * at the last event), initialized, passes and moved.
 */
#ifndef FMU_EVENTS_H
#define FMU_EVENTS_H

#include "fmu_model.h"

/* ---------- implemented by model.c ---------- */
/* per event: the workspace slot of a relation's latch, -1 for a when-branch */
extern const int eventLatch[NE];
/* per event: the when-clause a branch belongs to (its branches in order: an elsewhen acts
   only where no earlier branch of the clause acts), -1 for a relation */
extern const int eventGroup[NE];
/* per event: the condition in Modelica, for the log */
extern const char *const eventCondition[NE];
/* the indicators of the model's events at (t, z): > 0 exactly while the condition holds */
void modelIndicators(const ModelData *d, double t, const double z[NX], double g[NE]);
/* what event k does at (t, z) with the pre-event workspace w: writes the changed discrete
   variables / latch into w and the (reinitialised) state into out */
void modelTransition(const ModelData *d, int k, double t, const double z[NX], double w[NW],
                     double out[NX]);
/* discrete start values, then latches and when-memories from the current state */
void initialDiscrete(ModelData *d);

/* ---------- event_core.c ---------- */
/* does some indicator disagree with its latch or when-memory at (t, z)? */
bool   eventsPending(const ModelData *d, double t, const double z[NX]);
/* one pass of the event iteration at time t (all events with the pre-pass values, as
   Modelica's simultaneous semantics asks): the number of events that acted; *moved is set
   when a reinit changed the continuous state.  tau > 0: an indicator that changes sign
   within tau along the current motion counts as crossed (Model Exchange) */
int    eventPass(ModelInstance *comp, double t, bool *moved, double tau);
/* passes until none acts (at most MAX_EVENT_PASSES, else Error, logged) */
Status eventIteration(ModelInstance *comp, double t, bool *moved);
/* the end of an event-path doStep (event_exact.c, event_flow.c) */
Status finishEventStep(ModelInstance *comp, const double z[], double t, double h, double tol,
                       bool limitHit, double t0, double *advanced);

#define MAX_EVENT_PASSES 100

#endif
