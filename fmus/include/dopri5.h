/* dopri5.h -- the Dormand-Prince 5(4) tableau and its continuous extension.
 *
 * Shared by PlanarArm's integrator (fmus/PlanarArm/integrator.c) and the
 * exporter's adaptive integrators (rk_flow.c for contact models, event_flow.c for
 * the generic event path); include after config.h (NX). a_ij: the stages (the last row is the 5th-order solution), e_i: the
 * error estimate, d_i: the dense-output coefficients (Hairer, Norsett, Wanner).
 */
#ifndef FMU_SWITCH_DOPRI5_H
#define FMU_SWITCH_DOPRI5_H

static const double
    a21 = 1.0 / 5,
    a31 = 3.0 / 40, a32 = 9.0 / 40,
    a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9,
    a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729,
    a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
    a65 = -5103.0 / 18656,
    a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
    a76 = 11.0 / 84,
    e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
    e6 = 22.0 / 525, e7 = -1.0 / 40,
    d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
    d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
    d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;

/* the continuous extension of one step: z(t0 + theta dt) */
typedef struct { double r1[NX], r2[NX], r3[NX], r4[NX], r5[NX]; } Dense;

static inline void dense(const Dense *D, double theta, double z[NX]) {
    const double t1 = 1.0 - theta;
    int i;
    for (i = 0; i < NX; i++)
        z[i] = D->r1[i] + theta * (D->r2[i] + t1 * (D->r3[i] + theta * (D->r4[i] + t1 * D->r5[i])));
}

#ifdef NOT_FINITE_H
/* the error of a step that shrank to nothing on values that are not finite: the stages
   of a step of dt from z (k1 = f(z)), in order, until one has a value that is not a number
   (describeNotFinite, not_finite.h); else a plain note */
static inline void notFiniteAlong(const ModelData *d, int mode, const double z[NX], const double k1[NX],
                           const double u[NU], double dt, char *msg, size_t size) {
    static const double a[6][6] = {
        {a21}, {a31, a32}, {a41, a42, a43}, {a51, a52, a53, a54},
        {a61, a62, a63, a64, a65}, {a71, 0.0, a73, a74, a75, a76}};
    double k[7][NX], zt[NX];
    int s, j, i;
    for (i = 0; i < NX; i++) k[0][i] = k1[i];
    if (describeNotFinite(d, mode, z, u, msg, size)) return;
    for (s = 0; s < 6; s++) {
        for (i = 0; i < NX; i++) {
            zt[i] = z[i];
            for (j = 0; j <= s; j++) zt[i] += dt * a[s][j] * k[j][i];
        }
        if (describeNotFinite(d, mode, zt, u, msg, size)) return;
        derivatives(d, mode, zt, u, k[s + 1]);
    }
    snprintf(msg, size, "no single value found (the stages of the last step are not finite)");
}
#endif

#endif
