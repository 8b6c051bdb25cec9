/*
 * fmi3Functions.c -- the FMI 3.0 API (Model Exchange and Co-Simulation) on
 * top of fmu_core.c and flow.c, for the same model sources as FMI 2.0.
 *
 * Co-Simulation and contact: with earlyReturnAllowed, fmi3DoStep returns
 * right after every contact make or break inside the step (earlyReturn =
 * true, lastSuccessfulTime = the located crossing time), so the importer
 * sees the contact instant that FMI 2.0 Co-Simulation hides; with
 * eventModeUsed it also sets eventHandlingNeeded, and Event Mode
 * (fmi3EnterEventMode / fmi3UpdateDiscreteStates / fmi3EnterStepMode)
 * confirms the new mode.  An intermediateUpdate callback, if given, is
 * called at each crossing (outputs may be read in it).  Without early return
 * the step is integrated through all crossings, as in FMI 2.0.
 *
 * Travel limit (parameter x_limit): fmi3DoStep stops at the first instant
 * in the step where |x| = x_limit and returns fmi3OK with
 * terminateSimulation = true and lastSuccessfulTime = that instant (the
 * FMU's time and state are there); earlyReturn is true when the importer
 * allowed early return (the step ended before its end point), false
 * otherwise (earlyReturn must stay false without earlyReturnAllowed).  The
 * importer must then call fmi3Terminate; a later fmi3DoStep returns
 * fmi3Error with a message naming the reason (and terminateSimulation =
 * true) and changes nothing.  Model Exchange: event indicators 1 and 2 are
 * x_limit - x and x_limit + x; fmi3UpdateDiscreteStates sets
 * terminateSimulation when |x| reaches x_limit.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "fmu_model.h"

/* ------------------------------------------------------------------------
 * The FMI 3.0 state machine, as one table: for every function, the set of
 * states (ModelState bits, fmu_model.h) it may be called in.  ENTER(f)
 * refuses a call of f with a NULL instance, or in a state outside MASK_f,
 * with fmi3Error and the message "f: must not be called in state S.".
 * Whether a function is for Model Exchange or Co-Simulation only is checked
 * after the state (CHECK_TYPE).  The functions this FMU does not provide
 * (configuration mode, clocks, dependencies, directional / adjoint
 * derivatives, output derivatives, Scheduled Execution) are not in the
 * table: they return fmi3Error with "not provided" in every state.
 */

/* life cycle */
#define MASK_fmi3SetDebugLogging               ANY_ACTIVE
#define MASK_fmi3EnterInitializationMode       Instantiated
#define MASK_fmi3ExitInitializationMode        InitializationMode
#define MASK_fmi3EnterEventMode                (ContinuousTimeMode | StepMode | EventMode)
#define MASK_fmi3Terminate                     (EventMode | ContinuousTimeMode | StepMode | \
                                                ErrorState)
#define MASK_fmi3Reset                         ANY_ACTIVE
/* get and set (types other than Float64: no such variables) */
#define MASK_fmi3GetFloat64                    ANY_ACTIVE
#define MASK_fmi3GetFloat32                    ANY_ACTIVE
#define MASK_fmi3GetInt8                       ANY_ACTIVE
#define MASK_fmi3GetUInt8                      ANY_ACTIVE
#define MASK_fmi3GetInt16                      ANY_ACTIVE
#define MASK_fmi3GetUInt16                     ANY_ACTIVE
#define MASK_fmi3GetInt32                      ANY_ACTIVE
#define MASK_fmi3GetUInt32                     ANY_ACTIVE
#define MASK_fmi3GetInt64                      ANY_ACTIVE
#define MASK_fmi3GetUInt64                     ANY_ACTIVE
#define MASK_fmi3GetBoolean                    ANY_ACTIVE
#define MASK_fmi3GetString                     ANY_ACTIVE
#define MASK_fmi3GetBinary                     ANY_ACTIVE
#define MASK_fmi3GetClock                      ANY_ACTIVE
#define MASK_fmi3SetFloat64                    SETTABLE
#define MASK_fmi3SetFloat32                    SETTABLE
#define MASK_fmi3SetInt8                       SETTABLE
#define MASK_fmi3SetUInt8                      SETTABLE
#define MASK_fmi3SetInt16                      SETTABLE
#define MASK_fmi3SetUInt16                     SETTABLE
#define MASK_fmi3SetInt32                      SETTABLE
#define MASK_fmi3SetUInt32                     SETTABLE
#define MASK_fmi3SetInt64                      SETTABLE
#define MASK_fmi3SetUInt64                     SETTABLE
#define MASK_fmi3SetBoolean                    SETTABLE
#define MASK_fmi3SetString                     SETTABLE
#define MASK_fmi3SetBinary                     SETTABLE
#define MASK_fmi3SetClock                      SETTABLE
/* FMU state */
#define MASK_fmi3GetFMUState                   ANY_ACTIVE
#define MASK_fmi3SetFMUState                   ANY_ACTIVE
#define MASK_fmi3FreeFMUState                  ANY_ACTIVE
#define MASK_fmi3SerializedFMUStateSize        ANY_ACTIVE
#define MASK_fmi3SerializeFMUState             ANY_ACTIVE
#define MASK_fmi3DeserializeFMUState           ANY_ACTIVE
/* event mode (Model Exchange and Co-Simulation) */
#define MASK_fmi3EvaluateDiscreteStates        (EventMode | InitializationMode)
#define MASK_fmi3UpdateDiscreteStates          EventMode
/* Model Exchange */
#define MASK_fmi3EnterContinuousTimeMode       EventMode
#define MASK_fmi3CompletedIntegratorStep       ContinuousTimeMode
#define MASK_fmi3SetTime                       (EventMode | ContinuousTimeMode)
#define MASK_fmi3SetContinuousStates           (ContinuousTimeMode | EventMode)
#define MASK_fmi3GetContinuousStateDerivatives (AFTER_INIT | InitializationMode)
#define MASK_fmi3GetEventIndicators            (AFTER_INIT | InitializationMode)
#define MASK_fmi3GetContinuousStates           (AFTER_INIT | InitializationMode)
#define MASK_fmi3GetNominalsOfContinuousStates ANY_ACTIVE
#define MASK_fmi3GetNumberOfEventIndicators    ANY_ACTIVE
#define MASK_fmi3GetNumberOfContinuousStates   ANY_ACTIVE
/* Co-Simulation */
#define MASK_fmi3EnterStepMode                 (EventMode | InitializationMode)
#define MASK_fmi3DoStep                        StepMode

#define COMP ((ModelInstance *)instance)
/* f is the plain function name: # and ## keep it from being expanded to the
   (possibly prefixed) name of fmi3Functions.h */
#define ENTER(f) ENTER_AS(#f, MASK_##f)
#define ENTER_AS(name, mask)                                             \
    do {                                                                 \
        if (!instance) return fmi3Error;                                 \
        if (invalidState(COMP, name, mask)) return fmi3Error;            \
    } while (0)

typedef struct {
    fmi3InstanceEnvironment        env;
    fmi3LogMessageCallback         logMessage;
    fmi3IntermediateUpdateCallback intermediateUpdate;
} Env3;

static void logFmi3(ModelInstance *comp, Status status, const char *category,
                    const char *message) {
    const Env3 *e = (const Env3 *)comp->fmiEnv;
    if (e && e->logMessage) e->logMessage(e->env, (fmi3Status)status, category, message);
}

static void *alloc3(ModelInstance *comp, size_t n) { (void)comp; return calloc(1, n); }
static void dealloc3(ModelInstance *comp, void *p) { (void)comp; free(p); }

static fmi3Instance instantiate(fmi3String instanceName, fmi3String token,
                                InterfaceType type, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                fmi3IntermediateUpdateCallback update) {
    ModelInstance *comp;
    Env3 *e = (Env3 *)calloc(1, sizeof(Env3));
    if (!e) return NULL;
    e->env = env;
    e->logMessage = log;
    e->intermediateUpdate = update;
    comp = createInstance(instanceName, type, 3, token, loggingOn, logFmi3, e,
                          alloc3, dealloc3);
    if (!comp) free(e);
    return comp;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    ENTER(fmi3SetDebugLogging);
    return (fmi3Status)setDebugLogging(COMP, loggingOn, nCategories, categories);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    return instantiate(instanceName, instantiationToken, ModelExchange, loggingOn,
                       instanceEnvironment, logMessage, NULL);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName,
                                         fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    ModelInstance *comp;
    (void)resourcePath; (void)visible;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    comp = (ModelInstance *)instantiate(instanceName, instantiationToken, CoSimulation,
                                        loggingOn, instanceEnvironment, logMessage,
                                        intermediateUpdate);
    if (comp) {
        comp->eventModeUsed = eventModeUsed;
        comp->earlyReturnAllowed = earlyReturnAllowed;
    }
    return comp;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: not supported by this FMU.");
    (void)instanceName;
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    void *e;
    if (!instance) return;
    e = COMP->fmiEnv;
    freeInstance(COMP);
    free(e);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance;   /* exact flow: nothing to tune */
    ENTER(fmi3EnterInitializationMode);
    return (fmi3Status)enterInitializationMode(COMP, startTime, stopTimeDefined, stopTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Status status;
    ENTER(fmi3ExitInitializationMode);
    status = exitInitializationMode(COMP);
    if (status <= Warning && COMP->type == CoSimulation && COMP->eventModeUsed)
        COMP->s.state = EventMode;
    return (fmi3Status)status;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    ENTER(fmi3EnterEventMode);
    if (COMP->type == CoSimulation && !COMP->eventModeUsed) {
        logError(COMP, "fmi3EnterEventMode: instance was created with eventModeUsed = false.");
        return fmi3Error;
    }
    COMP->s.state = EventMode;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ENTER(fmi3Terminate);
    COMP->s.state = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ENTER(fmi3Reset);
    resetInstance(COMP);
    return fmi3OK;
}

static Status checkValues(ModelInstance *comp, const char *function, size_t nvr,
                          size_t nValues) {
    if (nvr == nValues) return OK;
    logError(comp, "%s: nValues = %zu, but nValueReferences = %zu (all variables are "
             "scalars).", function, nValues, nvr);
    return Error;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    ENTER(fmi3GetFloat64);
    if (checkValues(COMP, "fmi3GetFloat64", nvr, nValues) != OK) return fmi3Error;
    return (fmi3Status)getFloat64(COMP, vr, nvr, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    ENTER(fmi3SetFloat64);
    if (checkValues(COMP, "fmi3SetFloat64", nvr, nValues) != OK) return fmi3Error;
    return (fmi3Status)setFloat64(COMP, vr, nvr, values);
}

/* the models have Float64 variables only */
#define NO_VARIABLES(fn, T)                                                        \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, \
                  T values[], size_t nValues) {                                     \
        (void)values; (void)nValues;                                                \
        ENTER_AS(#fn, MASK_##fn);                                                   \
        return (fmi3Status)unknownReferences(COMP, #fn, vr, nvr);                   \
    }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES(fmi3GetInt32, fmi3Int32)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean)
NO_VARIABLES(fmi3GetString, fmi3String)
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
NO_VARIABLES(fmi3SetInt32, const fmi3Int32)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, const fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean)
NO_VARIABLES(fmi3SetString, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    ENTER(fmi3GetBinary);
    return (fmi3Status)unknownReferences(COMP, "fmi3GetBinary", vr, nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[],
                         size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    ENTER(fmi3SetBinary);
    return (fmi3Status)unknownReferences(COMP, "fmi3SetBinary", vr, nvr);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    (void)values;
    ENTER(fmi3GetClock);
    return (fmi3Status)unknownReferences(COMP, "fmi3GetClock", vr, nvr);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    (void)values;
    ENTER(fmi3SetClock);
    return (fmi3Status)unknownReferences(COMP, "fmi3SetClock", vr, nvr);
}

static fmi3Status notProvided(fmi3Instance instance, const char *function, const char *why) {
    if (!instance) return fmi3Error;
    logError(COMP, "%s: not provided (%s).", function, why);
    return fmi3Error;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return notProvided(instance, "fmi3GetNumberOfVariableDependencies",
                       "dependencies are not declared");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return notProvided(instance, "fmi3GetVariableDependencies",
                       "dependencies are not declared");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER(fmi3GetFMUState);
    return (fmi3Status)getFMUState(COMP, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ENTER(fmi3SetFMUState);
    return (fmi3Status)setFMUState(COMP, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER(fmi3FreeFMUState);
    return (fmi3Status)freeFMUState(COMP, FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    ENTER(fmi3SerializedFMUStateSize);
    if (nullPointer(COMP, "fmi3SerializedFMUStateSize", "FMUState", FMUState) ||
        nullPointer(COMP, "fmi3SerializedFMUStateSize", "size", size))
        return fmi3Error;
    *size = serializedSize();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ENTER(fmi3SerializeFMUState);
    return (fmi3Status)serializeFMUState(COMP, FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    ENTER(fmi3DeserializeFMUState);
    return (fmi3Status)deserializeFMUState(COMP, serializedState, size, FMUState);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed;
    (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return notProvided(instance, "fmi3GetDirectionalDerivative",
                       "providesDirectionalDerivatives = false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance,
                                    const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns,
                                    const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed;
    (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return notProvided(instance, "fmi3GetAdjointDerivative",
                       "providesAdjointDerivatives = false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return notProvided(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return notProvided(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return notProvided(instance, "fmi3GetIntervalDecimal", "no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return notProvided(instance, "fmi3GetIntervalFraction", "no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return notProvided(instance, "fmi3GetShiftDecimal", "no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return notProvided(instance, "fmi3GetShiftFraction", "no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    return notProvided(instance, "fmi3SetIntervalDecimal", "no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return notProvided(instance, "fmi3SetIntervalFraction", "no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return notProvided(instance, "fmi3SetShiftDecimal", "no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return notProvided(instance, "fmi3SetShiftFraction", "no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    ENTER(fmi3EvaluateDiscreteStates);
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
                                    fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    Status status;
    ENTER(fmi3UpdateDiscreteStates);
    status = updateDiscreteStates(COMP);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = COMP->newDiscreteStatesNeeded;
    if (terminateSimulation) *terminateSimulation = COMP->terminateSimulation;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged)
        *valuesOfContinuousStatesChanged = COMP->valuesOfContinuousStatesChanged;
    if (nextEventTimeDefined) *nextEventTimeDefined = COMP->nextEventTimeDefined;
    if (nextEventTime) *nextEventTime = COMP->nextEventTime;
    return (fmi3Status)status;
}

/* ----------------------------------------------------------- Model Exchange */

#define CHECK_TYPE(name, t)                                                       \
    do {                                                                          \
        if (COMP->type != (t)) {                                                  \
            logError(COMP, "%s: only for %s instances.", name,                   \
                     (t) == ModelExchange ? "Model Exchange" : "Co-Simulation"); \
            return fmi3Error;                                                     \
        }                                                                         \
    } while (0)

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    ENTER(fmi3EnterContinuousTimeMode);
    CHECK_TYPE("fmi3EnterContinuousTimeMode", ModelExchange);
    COMP->s.state = ContinuousTimeMode;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(fmi3CompletedIntegratorStep);
    if (nullPointer(COMP, "fmi3CompletedIntegratorStep", "enterEventMode", enterEventMode) ||
        nullPointer(COMP, "fmi3CompletedIntegratorStep", "terminateSimulation",
                    terminateSimulation))
        return fmi3Error;
    /* a step past the travel limit (an importer without root finding) */
    *enterEventMode = travelLimitReached(COMP, 0.0) ? fmi3True : fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ENTER(fmi3SetTime);
    CHECK_TYPE("fmi3SetTime", ModelExchange);
    if (!isfinite(time)) {
        logError(COMP, "fmi3SetTime: time = %g is not finite.", time);
        return fmi3Error;
    }
    COMP->s.time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx) {
    ENTER(fmi3SetContinuousStates);
    CHECK_TYPE("fmi3SetContinuousStates", ModelExchange);
    return (fmi3Status)setContinuousStates(COMP, x, nx);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[],
                                             size_t nx) {
    ENTER(fmi3GetContinuousStateDerivatives);
    CHECK_TYPE("fmi3GetContinuousStateDerivatives", ModelExchange);
    return (fmi3Status)getDerivatives(COMP, dx, nx);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 ind[], size_t ni) {
    ENTER(fmi3GetEventIndicators);
    CHECK_TYPE("fmi3GetEventIndicators", ModelExchange);
    return (fmi3Status)getEventIndicators(COMP, ind, ni);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx) {
    ENTER(fmi3GetContinuousStates);
    CHECK_TYPE("fmi3GetContinuousStates", ModelExchange);
    return (fmi3Status)getContinuousStates(COMP, x, nx);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nx) {
    ENTER(fmi3GetNominalsOfContinuousStates);
    CHECK_TYPE("fmi3GetNominalsOfContinuousStates", ModelExchange);
    return (fmi3Status)getNominals(COMP, nominals, nx);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    ENTER(fmi3GetNumberOfEventIndicators);
    if (nullPointer(COMP, "fmi3GetNumberOfEventIndicators", "nEventIndicators", n))
        return fmi3Error;
    *n = NZ;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    ENTER(fmi3GetNumberOfContinuousStates);
    if (nullPointer(COMP, "fmi3GetNumberOfContinuousStates", "nContinuousStates", n))
        return fmi3Error;
    *n = NX;
    return fmi3OK;
}

/* ------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    ENTER(fmi3EnterStepMode);
    CHECK_TYPE("fmi3EnterStepMode", CoSimulation);
    COMP->s.state = StepMode;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)orders; (void)values; (void)nValues;
    if (nvr == 0 && instance) return fmi3OK;
    return notProvided(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    const Env3 *e;
    double t, covered = 0.0;
    bool stopAtEvent;
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(fmi3DoStep);
    CHECK_TYPE("fmi3DoStep", CoSimulation);
    if (nullPointer(COMP, "fmi3DoStep", "eventHandlingNeeded", eventHandlingNeeded) ||
        nullPointer(COMP, "fmi3DoStep", "terminateSimulation", terminateSimulation) ||
        nullPointer(COMP, "fmi3DoStep", "earlyReturn", earlyReturn) ||
        nullPointer(COMP, "fmi3DoStep", "lastSuccessfulTime", lastSuccessfulTime))
        return fmi3Error;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = COMP->s.time;
    if (COMP->s.limitReached) {
        logError(COMP, "fmi3DoStep: the FMU asked to terminate at t = %.17g s (|x| reached the "
                 "travel limit x_limit = %g m; fmi3DoStep returned terminateSimulation = "
                 "true): call fmi3Terminate, or fmi3SetFMUState to an earlier state.",
                 COMP->s.time, travelLimit(&COMP->s.d));
        *terminateSimulation = fmi3True;
        return fmi3Error;
    }
    if (!isfinite(communicationStepSize) || communicationStepSize < 0) {
        logError(COMP, "fmi3DoStep: communicationStepSize = %g must be finite and >= 0.",
                 communicationStepSize);
        return fmi3Error;
    }
    t = COMP->s.time;
    if (!(fabs(currentCommunicationPoint - t) <= 1e-9 * fmax(1.0, fabs(t)))) {
        logError(COMP, "fmi3DoStep: currentCommunicationPoint = %.17g, but the FMU is at "
                 "t = %.17g.", currentCommunicationPoint, t);
        return fmi3Error;
    }
    e = (const Env3 *)COMP->fmiEnv;
    stopAtEvent = COMP->earlyReturnAllowed || e->intermediateUpdate != NULL;
    COMP->s.time = currentCommunicationPoint;
    for (;;) {
        double advanced;
        bool event;
        Status status = advanceExact(COMP, communicationStepSize - covered, stopAtEvent,
                                     &advanced, &event);
        if (status > Warning) {
            COMP->s.state = ErrorState;
            *lastSuccessfulTime = COMP->s.time;
            return (fmi3Status)status;
        }
        if (COMP->s.limitReached) {        /* stopped at |x| = x_limit */
            covered += advanced;
            COMP->s.time = covered >= communicationStepSize
                           ? currentCommunicationPoint + communicationStepSize
                           : currentCommunicationPoint + covered;
            *terminateSimulation = fmi3True;
            *earlyReturn = COMP->earlyReturnAllowed && covered < communicationStepSize;
            logTravelLimit(COMP, OK, "logEvents");
            break;
        }
        if (!event || advanced >= communicationStepSize - covered) {
            COMP->s.time = currentCommunicationPoint + communicationStepSize;
            break;
        }
        covered += advanced;
        COMP->s.time = currentCommunicationPoint + covered;
        if (e->intermediateUpdate) {
            fmi3Boolean requested = fmi3False;
            fmi3Float64 requestedTime = COMP->s.time;
            e->intermediateUpdate(e->env, COMP->s.time, fmi3False, fmi3True, fmi3False,
                                  COMP->earlyReturnAllowed, &requested, &requestedTime);
        }
        if (COMP->earlyReturnAllowed) {   /* return at the contact instant */
            *earlyReturn = fmi3True;
            *eventHandlingNeeded = COMP->eventModeUsed;
            break;
        }
    }
    *lastSuccessfulTime = COMP->s.time;
    return fmi3OK;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return notProvided(instance, "fmi3ActivateModelPartition", "no Scheduled Execution");
}
