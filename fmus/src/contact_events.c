/*
 * contact_events.c -- the event hooks of fmu_model.h for a model with one contact
 * relation: the reference FMUs (RigidContact, CompliantContact, PlanarArm) and exported
 * models with one switching relation of the states.  The mode is the contact mode of (2),
 * decided by the gap's sign (modeFromState); event indicators: the gap, then the travel
 * limit margins.  Exported models with any number of relations, when-clauses and time
 * events provide the same four functions in the exporter's event_core.c instead; exactly
 * one of the two is linked into an FMU.
 */
#include <math.h>
#include "fmu_model.h"

Status exitInitializationMode(ModelInstance *comp) {
    Status status;
    applyInitialStates(comp);
    comp->s.mode = modeFromState(comp);
    comp->s.modeValid = true;
    calculateValues(&comp->s.d, comp->s.mode);
    status = buildFlow(comp);
    if (status > Warning) return status;
    comp->s.state = comp->type == ModelExchange ? EventMode : StepMode;
    return OK;
}

/* Model Exchange: the event update terminates when |x| >= x_limit (1 - slack);
   relative, far below any solver's root tolerance, far above rounding */
#define LIMIT_SLACK 1e-10

Status getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    double z[NX], u[NU];
    if (checkCount(comp, "GetDerivatives", "nx", nx, NX) != OK ||
        nullPointer(comp, "GetDerivatives", "derivatives[]", dx))
        return Error;
    ensureMode(comp);
    getStates(&comp->s.d, z);
    getInputs(&comp->s.d, u);
    derivatives(&comp->s.d, comp->s.mode, z, u, dx);
    {   /* A master's solver evaluates f at trial states past the crossing before it
           locates the event (CVODE's corrector, its difference-quotient Jacobian); the
           latched mode's branch is then evaluated beyond its own event.  Those values are
           dropped once the event is located; where they are not a number (a wall written
           c*x^1.5 for x > 0), the mode that holds at the trial state gives finite ones. */
        size_t i;
        const int there = contactGap(z) > 0 ? MODE_CONTACT : MODE_FREE;
        for (i = 0; i < NX; i++)
            if (!isfinite(dx[i])) break;
        if (i < NX && there != comp->s.mode) derivatives(&comp->s.d, there, z, u, dx);
    }
    return OK;
}

Status getEventIndicators(ModelInstance *comp, double ind[], size_t nz) {
    double z[NX];
    if (checkCount(comp, "GetEventIndicators", "ni", nz, NZ) != OK) return Error;
    if (nz == 0) return OK;
    if (nullPointer(comp, "GetEventIndicators", "eventIndicators[]", ind)) return Error;
    ensureMode(comp);
    getStates(&comp->s.d, z);
    ind[0] = contactGap(z);
    ind[1] = travelLimit(&comp->s.d) - travel(z);   /* x_limit - x */
    ind[2] = travelLimit(&comp->s.d) + travel(z);   /* x_limit + x */
    return OK;
}

Status updateDiscreteStates(ModelInstance *comp) {
    int mode = modeFromState(comp);
    if (mode != comp->s.mode) {
        double z[NX];
        getStates(&comp->s.d, z);
        logEvent(comp, "t = %.17g s: contact %s (gap %.17g m).", comp->s.time,
                 mode == MODE_CONTACT ? "made" : "broken", contactGap(z));
    }
    comp->s.mode = mode;
    comp->s.modeValid = true;
    calculateValues(&comp->s.d, mode);
    comp->newDiscreteStatesNeeded = false;
    /* the travel limit: an event of indicator 1 or 2, located by the
       solver to its tolerance (it may stop a hair before the root) */
    comp->terminateSimulation = travelLimitReached(comp, LIMIT_SLACK);
    if (comp->terminateSimulation) logTravelLimit(comp, OK, "logEvents");
    comp->valuesOfContinuousStatesChanged = false;
    return OK;
}
