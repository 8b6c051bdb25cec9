/*
 * not_finite.h -- the error of an exported model whose value is not a number inside its
 * current branch (no event ends it): which value, the equation that computes it (file,
 * line, text, from the front end) and the values that equation reads.  model.c (generated)
 * implements it; the adaptive integrators (rk_flow.c, event_flow.c) call it when a step
 * has shrunk to nothing on derivatives that are not finite.
 */
#ifndef NOT_FINITE_H
#define NOT_FINITE_H

#include <stddef.h>
#include <stdio.h>
#include "fmu_model.h"

/* the first value of the model that is not a number at (z, u) in the given mode, in the
   order the model computes them, described into msg (at most size bytes): 1, or 0 if
   every value is finite there */
int describeNotFinite(const ModelData *d, int mode, const double z[NX], const double u[NU],
                      char *msg, size_t size);

#endif
