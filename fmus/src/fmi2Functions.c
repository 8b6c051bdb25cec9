/*
 * fmi2Functions.c -- the FMI 2.0 API (Model Exchange and Co-Simulation in one
 * binary) on top of fmu_core.c and flow.c.  Each function checks the state
 * machine, its arguments, then forwards.
 *
 * Travel limit (parameter x_limit).  Co-Simulation: fmi2DoStep stops at the
 * first instant in the step where |x| = x_limit, logs why (status Discard,
 * category logStatusDiscard) and returns fmi2Discard; then
 * fmi2GetBooleanStatus(fmi2Terminated) is fmi2True, fmi2GetRealStatus(
 * fmi2LastSuccessfulTime) is that instant (the FMU's time and state are
 * there) and fmi2GetStatus(fmi2DoStepStatus) is fmi2Discard.  The standard's
 * state after a Discard is stepFailed, in which fmi2DoStep is not allowed:
 * a later fmi2DoStep returns fmi2Error with a message naming the reason and
 * changes nothing; the master calls fmi2Terminate (or fmi2SetFMUstate to an
 * earlier state).  Model Exchange: event indicators 1 and 2 are x_limit - x
 * and x_limit + x; fmi2NewDiscreteStates sets terminateSimulation when |x|
 * reaches x_limit, and fmi2CompletedIntegratorStep asks for Event Mode
 * if a step went past it.
 */
#include <math.h>
#include <string.h>
#include "fmi2Functions.h"
#include "fmu_model.h"

/* ------------------------------------------------------------------------
 * The FMI 2.0 state machine, as one table: for every function, the set of
 * states (ModelState bits, fmu_model.h) it may be called in.  ENTER(f)
 * refuses a call of f with a NULL instance, or in a state outside MASK_f,
 * with fmi2Error and the message "f: must not be called in state S.".
 * Whether a function is for Model Exchange or Co-Simulation only is checked
 * after the state (CHECK_ME / CHECK_CS).
 */

/* life cycle */
#define MASK_fmi2SetDebugLogging               ANY_ACTIVE
#define MASK_fmi2SetupExperiment               Instantiated
#define MASK_fmi2EnterInitializationMode       Instantiated
#define MASK_fmi2ExitInitializationMode        InitializationMode
#define MASK_fmi2Terminate                     (EventMode | ContinuousTimeMode | StepMode | \
                                                ErrorState)
#define MASK_fmi2Reset                         ANY_ACTIVE
/* get and set (Integer, Boolean, String: no such variables, any state) */
#define MASK_fmi2GetReal                       ANY_ACTIVE
#define MASK_fmi2GetInteger                    ANY_ACTIVE
#define MASK_fmi2GetBoolean                    ANY_ACTIVE
#define MASK_fmi2GetString                     ANY_ACTIVE
#define MASK_fmi2SetReal                       SETTABLE
#define MASK_fmi2SetInteger                    ANY_ACTIVE
#define MASK_fmi2SetBoolean                    ANY_ACTIVE
#define MASK_fmi2SetString                     ANY_ACTIVE
/* FMU state, derivatives */
#define MASK_fmi2GetFMUstate                   ANY_ACTIVE
#define MASK_fmi2SetFMUstate                   ANY_ACTIVE
#define MASK_fmi2FreeFMUstate                  ANY_ACTIVE
#define MASK_fmi2SerializedFMUstateSize        ANY_ACTIVE
#define MASK_fmi2SerializeFMUstate             ANY_ACTIVE
#define MASK_fmi2DeSerializeFMUstate           ANY_ACTIVE
#define MASK_fmi2GetDirectionalDerivative      ANY_ACTIVE
/* Model Exchange */
#define MASK_fmi2EnterEventMode                (EventMode | ContinuousTimeMode)
#define MASK_fmi2NewDiscreteStates             EventMode
#define MASK_fmi2EnterContinuousTimeMode       EventMode
#define MASK_fmi2CompletedIntegratorStep       ContinuousTimeMode
#define MASK_fmi2SetTime                       (Instantiated | InitializationMode | EventMode | \
                                                ContinuousTimeMode)
#define MASK_fmi2SetContinuousStates           (ContinuousTimeMode | EventMode)
#define MASK_fmi2GetDerivatives                (AFTER_INIT | InitializationMode)
#define MASK_fmi2GetEventIndicators            (AFTER_INIT | InitializationMode)
#define MASK_fmi2GetContinuousStates           (AFTER_INIT | InitializationMode)
#define MASK_fmi2GetNominalsOfContinuousStates ANY_ACTIVE
/* Co-Simulation */
#define MASK_fmi2SetRealInputDerivatives       ANY_ACTIVE
#define MASK_fmi2GetRealOutputDerivatives      ANY_ACTIVE
#define MASK_fmi2DoStep                        StepMode
#define MASK_fmi2CancelStep                    StepMode
#define MASK_fmi2GetStatus                     (StepMode | Terminated | ErrorState)
#define MASK_fmi2GetRealStatus                 (StepMode | Terminated | ErrorState)
#define MASK_fmi2GetIntegerStatus              (StepMode | Terminated | ErrorState)
#define MASK_fmi2GetBooleanStatus              (StepMode | Terminated | ErrorState)
#define MASK_fmi2GetStringStatus               (StepMode | Terminated | ErrorState)

#define COMP ((ModelInstance *)c)
/* f is the plain function name: # and ## keep it from being expanded to the
   (possibly prefixed) name of fmi2Functions.h */
#define ENTER(f) ENTER_AS(#f, MASK_##f)
#define ENTER_AS(name, mask)                                             \
    do {                                                                 \
        if (!c) return fmi2Error;                                        \
        if (invalidState(COMP, name, mask)) return fmi2Error;            \
    } while (0)


static void logFmi2(ModelInstance *comp, Status status, const char *category,
                 const char *message) {
    const fmi2CallbackFunctions *f = (const fmi2CallbackFunctions *)comp->fmiEnv;
    if (f && f->logger)
        f->logger(f->componentEnvironment, comp->instanceName, (fmi2Status)status,
                  category, "%s", message);
}

static void *alloc2(ModelInstance *comp, size_t n) {
    const fmi2CallbackFunctions *f = (const fmi2CallbackFunctions *)comp->fmiEnv;
    return f->allocateMemory(1, n);
}

static void dealloc2(ModelInstance *comp, void *p) {
    const fmi2CallbackFunctions *f = (const fmi2CallbackFunctions *)comp->fmiEnv;
    if (p) f->freeMemory(p);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                               size_t nCategories, const fmi2String categories[]) {
    ENTER(fmi2SetDebugLogging);
    return (fmi2Status)setDebugLogging(COMP, loggingOn != fmi2False, nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                              fmi2String fmuGUID, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    ModelInstance *comp;
    fmi2CallbackFunctions *env;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory)
        return NULL;  /* nothing to allocate or log with */
    /* keep our own copy of the callbacks: the caller's struct may go away */
    env = (fmi2CallbackFunctions *)functions->allocateMemory(1, sizeof(*env));
    if (!env) return NULL;
    memcpy(env, functions, sizeof(*env));
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        if (env->logger)
            env->logger(env->componentEnvironment, instanceName ? instanceName : "?",
                        fmi2Error, "logStatusError",
                        "fmi2Instantiate: unknown fmuType %d.", (int)fmuType);
        functions->freeMemory(env);
        return NULL;
    }
    comp = createInstance(instanceName,
                          fmuType == fmi2ModelExchange ? ModelExchange : CoSimulation, 2,
                          fmuGUID, loggingOn != fmi2False, logFmi2, env, alloc2, dealloc2);
    if (!comp) functions->freeMemory(env);
    return comp;
}

void fmi2FreeInstance(fmi2Component c) {
    fmi2CallbackFunctions *env;
    void (*freeMemory)(void *);
    if (!c) return;
    env = (fmi2CallbackFunctions *)COMP->fmiEnv;
    freeMemory = env->freeMemory;
    freeInstance(COMP);
    freeMemory(env);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance;  /* exact flow: nothing to tune */
    ENTER(fmi2SetupExperiment);
    if (!isfinite(startTime)) {
        logError(COMP, "fmi2SetupExperiment: startTime = %g is not finite.", startTime);
        return fmi2Error;
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logError(COMP, "fmi2SetupExperiment: stopTime = %g must be >= startTime = %g.",
                 stopTime, startTime);
        return fmi2Error;
    }
    COMP->s.startTime = startTime;
    COMP->s.time = startTime;
    COMP->s.stopTimeDefined = stopTimeDefined != fmi2False;
    COMP->s.stopTime = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(fmi2EnterInitializationMode);
    return (fmi2Status)enterInitializationMode(COMP, COMP->s.startTime,
                                               COMP->s.stopTimeDefined, COMP->s.stopTime);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ENTER(fmi2ExitInitializationMode);
    return (fmi2Status)exitInitializationMode(COMP);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER(fmi2Terminate);
    COMP->s.state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    ENTER(fmi2Reset);
    resetInstance(COMP);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    ENTER(fmi2GetReal);
    return (fmi2Status)getFloat64(COMP, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)value;
    ENTER(fmi2GetInteger);
    return (fmi2Status)unknownReferences(COMP, "fmi2GetInteger", vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)value;
    ENTER(fmi2GetBoolean);
    return (fmi2Status)unknownReferences(COMP, "fmi2GetBoolean", vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    ENTER(fmi2GetString);
    return (fmi2Status)unknownReferences(COMP, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    ENTER(fmi2SetReal);
    return (fmi2Status)setFloat64(COMP, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)value;
    ENTER(fmi2SetInteger);
    return (fmi2Status)unknownReferences(COMP, "fmi2SetInteger", vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)value;
    ENTER(fmi2SetBoolean);
    return (fmi2Status)unknownReferences(COMP, "fmi2SetBoolean", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    ENTER(fmi2SetString);
    return (fmi2Status)unknownReferences(COMP, "fmi2SetString", vr, nvr);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ENTER(fmi2GetFMUstate);
    return (fmi2Status)getFMUState(COMP, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    ENTER(fmi2SetFMUstate);
    return (fmi2Status)setFMUState(COMP, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ENTER(fmi2FreeFMUstate);
    return (fmi2Status)freeFMUState(COMP, FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                      size_t *size) {
    ENTER(fmi2SerializedFMUstateSize);
    if (nullPointer(COMP, "fmi2SerializedFMUstateSize", "FMUstate", FMUstate) ||
        nullPointer(COMP, "fmi2SerializedFMUstateSize", "size", size))
        return fmi2Error;
    *size = serializedSize();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    ENTER(fmi2SerializeFMUstate);
    return (fmi2Status)serializeFMUState(COMP, FMUstate,
                                         (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    ENTER(fmi2DeSerializeFMUstate);
    return (fmi2Status)deserializeFMUState(COMP, (const unsigned char *)serializedState,
                                           size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                        const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown;
    (void)dvKnown; (void)dvUnknown;
    ENTER(fmi2GetDirectionalDerivative);
    logError(COMP, "fmi2GetDirectionalDerivative: not provided "
             "(providesDirectionalDerivative = false).");
    return fmi2Error;
}

/* ----------------------------------------------------------- Model Exchange */

#define CHECK_ME(name)                                                        \
    do {                                                                      \
        if (c && COMP->type != ModelExchange) {                               \
            logError(COMP, "%s: only for Model Exchange instances.", name);  \
            return fmi2Error;                                                 \
        }                                                                     \
    } while (0)

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ENTER(fmi2EnterEventMode);
    CHECK_ME("fmi2EnterEventMode");
    COMP->s.state = EventMode;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Status status;
    ENTER(fmi2NewDiscreteStates);
    CHECK_ME("fmi2NewDiscreteStates");
    if (nullPointer(COMP, "fmi2NewDiscreteStates", "fmi2eventInfo", info)) return fmi2Error;
    status = updateDiscreteStates(COMP);
    info->newDiscreteStatesNeeded = COMP->newDiscreteStatesNeeded;
    info->terminateSimulation = COMP->terminateSimulation;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = COMP->valuesOfContinuousStatesChanged;
    info->nextEventTimeDefined = COMP->nextEventTimeDefined;
    info->nextEventTime = COMP->nextEventTime;
    return (fmi2Status)status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ENTER(fmi2EnterContinuousTimeMode);
    CHECK_ME("fmi2EnterContinuousTimeMode");
    COMP->s.state = ContinuousTimeMode;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(fmi2CompletedIntegratorStep);
    CHECK_ME("fmi2CompletedIntegratorStep");
    if (nullPointer(COMP, "fmi2CompletedIntegratorStep", "enterEventMode", enterEventMode) ||
        nullPointer(COMP, "fmi2CompletedIntegratorStep", "terminateSimulation",
                    terminateSimulation))
        return fmi2Error;
    /* a step past the travel limit (a master without root finding) */
    *enterEventMode = travelLimitReached(COMP, 0.0) ? fmi2True : fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ENTER(fmi2SetTime);
    CHECK_ME("fmi2SetTime");
    if (!isfinite(time)) {
        logError(COMP, "fmi2SetTime: time = %g is not finite.", time);
        return fmi2Error;
    }
    COMP->s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    ENTER(fmi2SetContinuousStates);
    CHECK_ME("fmi2SetContinuousStates");
    return (fmi2Status)setContinuousStates(COMP, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    ENTER(fmi2GetDerivatives);
    CHECK_ME("fmi2GetDerivatives");
    return (fmi2Status)getDerivatives(COMP, derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    ENTER(fmi2GetEventIndicators);
    CHECK_ME("fmi2GetEventIndicators");
    return (fmi2Status)getEventIndicators(COMP, eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    ENTER(fmi2GetContinuousStates);
    CHECK_ME("fmi2GetContinuousStates");
    return (fmi2Status)getContinuousStates(COMP, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                             size_t nx) {
    ENTER(fmi2GetNominalsOfContinuousStates);
    CHECK_ME("fmi2GetNominalsOfContinuousStates");
    return (fmi2Status)getNominals(COMP, x_nominal, nx);
}

/* ------------------------------------------------------------ Co-Simulation */

#define CHECK_CS(name)                                                        \
    do {                                                                      \
        if (c && COMP->type != CoSimulation) {                                \
            logError(COMP, "%s: only for Co-Simulation instances.", name);   \
            return fmi2Error;                                                 \
        }                                                                     \
    } while (0)

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    ENTER(fmi2SetRealInputDerivatives);
    if (nvr == 0) return fmi2OK;
    logError(COMP, "fmi2SetRealInputDerivatives: the input is held constant over a step "
             "(canInterpolateInputs = false); nvr = %zu.", nvr);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    ENTER(fmi2GetRealOutputDerivatives);
    if (nvr == 0) return fmi2OK;
    logError(COMP, "fmi2GetRealOutputDerivatives: not provided "
             "(maxOutputDerivativeOrder = 0); nvr = %zu.", nvr);
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    double advanced;
    bool event;
    Status status;
    const double t = COMP ? COMP->s.time : 0.0;
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    ENTER(fmi2DoStep);
    CHECK_CS("fmi2DoStep");
    if (COMP->s.limitReached) {
        logError(COMP, "fmi2DoStep: the FMU asked to terminate at t = %.17g s (|x| reached the "
                 "travel limit x_limit = %g m; fmi2DoStep returned fmi2Discard and "
                 "fmi2Terminated is true): call fmi2Terminate, or fmi2SetFMUstate to an "
                 "earlier state.", COMP->s.time, travelLimit(&COMP->s.d));
        return fmi2Error;
    }
    if (!isfinite(communicationStepSize) || communicationStepSize < 0) {
        logError(COMP, "fmi2DoStep: communicationStepSize = %g must be finite and >= 0.",
                 communicationStepSize);
        return fmi2Error;
    }
    /* the master owns time: accept its communication point when it agrees
       with ours up to rounding of t0 + k h, refuse a jump */
    if (!(fabs(currentCommunicationPoint - t) <= 1e-9 * fmax(1.0, fabs(t)))) {
        logError(COMP, "fmi2DoStep: currentCommunicationPoint = %.17g, but the FMU is at "
                 "t = %.17g.", currentCommunicationPoint, t);
        return fmi2Error;
    }
    COMP->s.time = currentCommunicationPoint;
    status = advanceExact(COMP, communicationStepSize, false, &advanced, &event);
    if (status > Warning) {
        COMP->s.state = ErrorState;
        return (fmi2Status)status;
    }
    if (COMP->s.limitReached) {            /* stopped at |x| = x_limit */
        COMP->s.time = currentCommunicationPoint + advanced;
        logTravelLimit(COMP, Discard, "logStatusDiscard");
        return fmi2Discard;
    }
    COMP->s.time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER(fmi2CancelStep);
    logError(COMP, "fmi2CancelStep: doStep is synchronous, there is nothing to cancel.");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    ENTER(fmi2GetStatus);
    if (nullPointer(COMP, "fmi2GetStatus", "value", value)) return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = COMP->s.limitReached ? fmi2Discard : fmi2OK;
        return fmi2OK;
    }
    logError(COMP, "fmi2GetStatus: status kind %d is not available.", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER(fmi2GetRealStatus);
    if (nullPointer(COMP, "fmi2GetRealStatus", "value", value)) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = COMP->s.time; return fmi2OK; }
    logError(COMP, "fmi2GetRealStatus: status kind %d is not available.", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                fmi2Integer *value) {
    (void)value;
    ENTER(fmi2GetIntegerStatus);
    logError(COMP, "fmi2GetIntegerStatus: status kind %d is not available.", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                fmi2Boolean *value) {
    ENTER(fmi2GetBooleanStatus);
    if (nullPointer(COMP, "fmi2GetBooleanStatus", "value", value)) return fmi2Error;
    if (s == fmi2Terminated) {             /* the travel limit stopped a step */
        *value = COMP->s.limitReached ? fmi2True : fmi2False;
        return fmi2OK;
    }
    logError(COMP, "fmi2GetBooleanStatus: status kind %d is not available.", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                               fmi2String *value) {
    (void)value;
    ENTER(fmi2GetStringStatus);
    logError(COMP, "fmi2GetStringStatus: status kind %d is not available.", (int)s);
    return fmi2Discard;
}
