/*
 * fmu_core_events.c -- fmus/src/fmu_core.c for models on the generic event path
 * (fmu_events.h): compiled as it is, with the four functions that assume one contact
 * relation (three event indicators, the contact mode from the gap) renamed, so that
 * event_core.c provides getEventIndicators, updateDiscreteStates,
 * exitInitializationMode and getDerivatives for any number of relations and when-clauses.  The renamed
 * originals are not called.
 */
#define getEventIndicators     fmuCoreContact_getEventIndicators
#define updateDiscreteStates   fmuCoreContact_updateDiscreteStates
#define exitInitializationMode fmuCoreContact_exitInitializationMode
#define getDerivatives         fmuCoreContact_getDerivatives
#include "fmu_core.c"
