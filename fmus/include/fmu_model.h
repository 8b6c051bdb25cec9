/*
 * fmu_model.h -- the interface between the shared FMI code (fmus/src) and one
 * model (fmus/<Model>/config.h + model.c).
 *
 * The shared code is compiled once per FMU together with that model's
 * config.h, which defines
 *   MODEL_IDENTIFIER_STRING, INSTANTIATION_TOKEN,
 *   NX (continuous states), NZ (event indicators: 3 = the contact gap, then
 *   the travel limit margins x_limit - x and x_limit + x),
 *   NU (inputs), the ValueReference enum and the ModelData struct
 *   (every Real variable of the model as a double field).
 *
 * Contract for model.c: the dynamics must be affine in (state, input) for a
 * fixed contact mode, and the gap must be affine in the state.  The shared
 * Co-Simulation integrator (flow.c) relies on that to integrate each mode with
 * its exact flow.  The paper's plants, (1)+(2) and (15)+(2), are of this form.
 *
 * Travel limit: the position travel(z) (affine in the state, the arm's x)
 * must stay below travelLimit(d) (parameter x_limit) in magnitude.  Where
 * |x| reaches x_limit the FMU asks the master to stop: Co-Simulation stops
 * the step at that instant (FMI 2: fmi2Discard and fmi2Terminated = true;
 * FMI 3: terminateSimulation = true), Model Exchange reports
 * terminateSimulation from the event update (event indicators 1 and 2).
 */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stddef.h>
#include <stdbool.h>
#include "config.h"

/* Status values coincide numerically in FMI 2.0 and FMI 3.0. */
typedef enum { OK = 0, Warning = 1, Discard = 2, Error = 3, Fatal = 4 } Status;

/* Where an instance is in the FMI state machine: one bit each, so that a
   set of states is a mask.  The allowed states of every API function are
   one table of masks per FMI version (MASK_fmi2... at the top of
   fmi2Functions.c, MASK_fmi3... in fmi3Functions.c), checked by one
   function, invalidState (fmu_core.c). */
typedef enum {
    StartAndEnd        = 1 << 0,
    Instantiated       = 1 << 1,
    InitializationMode = 1 << 2,
    EventMode          = 1 << 3,
    ContinuousTimeMode = 1 << 4,
    StepMode           = 1 << 5,  /* FMI 2 stepComplete / FMI 3 step mode */
    Terminated         = 1 << 6,
    ErrorState         = 1 << 7,
} ModelState;

/* State sets the tables share.  StartAndEnd (no instance) is in none. */
#define ANY_ACTIVE   (Instantiated | InitializationMode | EventMode | \
                      ContinuousTimeMode | StepMode | Terminated | ErrorState)
#define AFTER_INIT   (EventMode | ContinuousTimeMode | StepMode | Terminated | ErrorState)
/* where a variable may be set at all (which one: VarKind, setFloat64) */
#define SETTABLE     (Instantiated | InitializationMode | EventMode | \
                      ContinuousTimeMode | StepMode)
/* before the end of initialization: fixed parameters may be set, and the
   state follows its start parameters (x0, v0, ...) */
#define INITIALIZING (Instantiated | InitializationMode)

typedef enum { ModelExchange = 0, CoSimulation = 1 } InterfaceType;

/* Causality/variability classes that decide when a variable may be set. */
typedef enum {
    VarIndependent, /* time */
    VarParameter,   /* fixed parameter: set before exit of initialization */
    VarInput,       /* continuous input: set in any active state */
    VarOutput,      /* computed, never set */
    VarLocal        /* computed (derivatives), never set */
} VarKind;

typedef struct {
    unsigned int vr;
    const char  *name;
    VarKind      kind;
    size_t       offset;        /* offsetof(ModelData, field); time: unused */
    double       min, max;      /* physical range of a parameter */
    bool         minExclusive;  /* min < value rather than min <= value */
    bool         maxExclusive;
} VariableInfo;

/* Mode of the piecewise-linear plant: free motion or contact, as in (2). */
enum { MODE_FREE = 0, MODE_CONTACT = 1 };

/* augmented flow dimension: w = [z; u; 1] */
#define NA (NX + NU + 1)

typedef struct {
    double h;               /* sub-step length of Phi, 0 if empty */
    double Phi[NA * NA];    /* exp(Aug * h), row major */
} FlowCacheEntry;

typedef struct {
    bool   ready;                 /* matrices built for current parameters */
    double Aug[2][NA * NA];       /* augmented system matrix per mode */
    double gRow[NA];              /* gap = gRow . w */
    double dgRow[2][NA];          /* d gap / dt in mode m */
    double ddgRow[2][NA];         /* d2 gap / dt2 in mode m */
    /* travel limit, l = 0: x - x_limit, l = 1: -x - x_limit (>= 0: reached) */
    double limRow[2][NA];
    double dlimRow[2][2][NA];     /* [mode][l]: d/dt */
    double ddlimRow[2][2][NA];    /* [mode][l]: d2/dt2 */
    double rate[2];               /* bound on the fastest rate, 1/s */
    FlowCacheEntry cache[2];      /* per mode: last step-start sub-step */
    ModelData built;              /* parameters the matrices were built for */
    unsigned long nExpm;          /* statistics: matrix exponentials */
    unsigned long nCrossings;     /* statistics: located mode changes */
    unsigned long nLimits;        /* statistics: located travel-limit stops */
} Flow;

/* Everything that makes up the FMU state (get/set/serialize copies this). */
typedef struct {
    ModelState state;
    double     time;
    double     startTime;
    double     stopTime;
    bool       stopTimeDefined;
    int        mode;            /* MODE_FREE or MODE_CONTACT */
    bool       modeValid;       /* false after the continuous state was set */
    bool       limitReached;    /* CS: a step stopped at |x| = x_limit (the
                                   FMU asked to terminate at time) */
    ModelData  d;
} Snapshot;

typedef struct ModelInstance ModelInstance;

typedef void (*LogFunction)(ModelInstance *comp, Status status,
                            const char *category, const char *message);

struct ModelInstance {
    char         *instanceName;
    InterfaceType type;
    int           fmiVersion;   /* 2 or 3 */
    bool          logEvents;    /* category logEvents enabled */
    bool          logAll;       /* loggingOn */
    LogFunction   log;          /* set by the FMI 2 / FMI 3 layer */
    void         *fmiEnv;       /* layer specific callbacks */
    void       *(*alloc)(ModelInstance *comp, size_t n);
    void        (*dealloc)(ModelInstance *comp, void *p);

    Snapshot      s;
    Flow          flow;
    /* FMU states handed out and not yet freed (fmu_core.c): a pointer the
       master passes back is used only when it is on this list, and
       freeInstance frees what is left */
    struct StateNode *states;

    /* FMI 3 Co-Simulation */
    bool          eventModeUsed;
    bool          earlyReturnAllowed;
    /* ME event-update results */
    bool          newDiscreteStatesNeeded;
    bool          terminateSimulation;
    bool          valuesOfContinuousStatesChanged;
    bool          nextEventTimeDefined;   /* a time event ahead (exported event models) */
    double        nextEventTime;
};

/* ---------- implemented by model.c ---------- */
extern const VariableInfo modelVariables[];
extern const size_t       nModelVariables;

/* start values of all variables (parameters, inputs, initial state) */
void   setStartValues(ModelData *d);
/* the initial state from the start parameters (x0, v0, ...) */
void   initialStates(const ModelData *d, double z[NX]);
void   getStates(const ModelData *d, double z[NX]);
void   setStates(ModelData *d, const double z[NX]);
/* dz = f(z, u) in the given mode; affine in (z, u) */
void   derivatives(const ModelData *d, int mode, const double z[NX],
                   const double u[NU], double dz[NX]);
void   getInputs(const ModelData *d, double u[NU]);
/* the contact gap (event indicator): contact for gap > 0, as in (2) */
double contactGap(const double z[NX]);
/* the position under the travel limit (affine in z) and the limit, > 0 */
double travel(const double z[NX]);
double travelLimit(const ModelData *d);
/* outputs and derivative variables from the state in the given mode */
void   calculateValues(ModelData *d, int mode);

/* ---------- shared helpers (fmu_core.c) ---------- */
void   fmuLog(ModelInstance *comp, Status status, const char *category,
                  const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
#define logError(comp, ...) fmuLog(comp, Error, "logStatusError", __VA_ARGS__)
#define logWarning(comp, ...) fmuLog(comp, Warning, "logStatusWarning", __VA_ARGS__)
void   logEvent(ModelInstance *comp, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

const char *stateName(ModelState state);
/* the state-machine check: false if comp is in one of the allowed states,
   else logs "<function>: must not be called in state <state>." */
bool   invalidState(ModelInstance *comp, const char *function, int allowed);
bool   nullPointer(ModelInstance *comp, const char *function,
                   const char *argument, const void *p);

ModelInstance *createInstance(const char *instanceName, InterfaceType type,
                              int fmiVersion, const char *token,
                              bool loggingOn, LogFunction log, void *env,
                              void *(*alloc)(ModelInstance *, size_t),
                              void (*dealloc)(ModelInstance *, void *));
void   freeInstance(ModelInstance *comp);
void   resetInstance(ModelInstance *comp);
Status setDebugLogging(ModelInstance *comp, bool loggingOn, size_t nCategories,
                       const char *const categories[]);

Status enterInitializationMode(ModelInstance *comp, double startTime,
                               bool stopTimeDefined, double stopTime);
/* while initializing, the state follows its start parameters (x0, v0, ...) */
void   applyInitialStates(ModelInstance *comp);
/* n == expected, else logs "<function>: <what> = n, but the model has expected." */
Status checkCount(ModelInstance *comp, const char *function, const char *what, size_t n,
                  size_t expected);

Status getFloat64(ModelInstance *comp, const unsigned int vr[], size_t nvr,
                  double value[]);
Status setFloat64(ModelInstance *comp, const unsigned int vr[], size_t nvr,
                  const double value[]);
Status unknownReferences(ModelInstance *comp, const char *function,
                         const unsigned int vr[], size_t nvr);

/* travel limit: |x| >= x_limit (1 - slack) at the current state */
bool   travelLimitReached(ModelInstance *comp, double slack);
/* "t = ... s: |x| = ... m reached the travel limit x_limit = ... m:
   terminating" with the given status and category */
void   logTravelLimit(ModelInstance *comp, Status status, const char *category);

/* the mode the plant is in (or enters) at its current state */
int    modeFromState(ModelInstance *comp);
void   ensureMode(ModelInstance *comp);

/* Model Exchange */
Status getContinuousStates(ModelInstance *comp, double x[], size_t nx);
Status setContinuousStates(ModelInstance *comp, const double x[], size_t nx);
Status getNominals(ModelInstance *comp, double x[], size_t nx);

/* ---------- event hooks: what a model's events are and how they act ----------
   Provided by exactly one unit per FMU: fmus/src/contact_events.c (one contact
   relation: the reference FMUs, exported models with one switching relation) or the
   exporter's event_core.c (any number of relations, when-clauses, time events). */
Status exitInitializationMode(ModelInstance *comp);
Status getDerivatives(ModelInstance *comp, double dx[], size_t nx);
Status getEventIndicators(ModelInstance *comp, double z[], size_t nz);
Status updateDiscreteStates(ModelInstance *comp);

/* FMU state */
Status getFMUState(ModelInstance *comp, void **state);
Status setFMUState(ModelInstance *comp, const void *state);
Status freeFMUState(ModelInstance *comp, void **state);
size_t serializedSize(void);
Status serializeFMUState(ModelInstance *comp, const void *state,
                         unsigned char bytes[], size_t size);
Status deserializeFMUState(ModelInstance *comp, const unsigned char bytes[],
                           size_t size, void **state);

/* ---------- Co-Simulation integrator (flow.c) ---------- */
/* Advance the plant by h with the inputs held.  With stopAtEvent the
   integration stops right after the first contact make/break; *advanced is
   the time actually covered and *event tells whether a mode change stopped
   it.  It always stops where |x| first reaches x_limit (at once if it is
   there at the start): then comp->s.limitReached is set and *advanced is
   the time to that instant.  Returns OK or Error (logged). */
Status advanceExact(ModelInstance *comp, double h, bool stopAtEvent,
                    double *advanced, bool *event);
Status buildFlow(ModelInstance *comp);
/* ---------- small dense algebra (expm.c), row-major n x n ---------- */
/* matvec and dot: inline, in dense.h */
void   matmul(int n, const double *A, const double *B, double *C);
double norm1(int n, const double *A);
/* exp(A*tau) for the NA x NA row-major augmented matrix (dim must be NA;
   Pade 13 with scaling and squaring) */
void   expmTimes(int dim, const double *A, double tau, double *E);

#endif
