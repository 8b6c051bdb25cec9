/* dopri5.h -- the Dormand-Prince 5(4) tableau and its continuous extension.
 *
 * Shared by the exporter's adaptive integrators (rk_flow.c for contact
 * models, event_flow.c for the generic event path); include after config.h
 * (NX). a_ij: the stages (the last row is the 5th-order solution), e_i: the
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

static void dense(const Dense *D, double theta, double z[NX]) {
    const double t1 = 1.0 - theta;
    int i;
    for (i = 0; i < NX; i++)
        z[i] = D->r1[i] + theta * (D->r2[i] + t1 * (D->r3[i] + theta * (D->r4[i] + t1 * D->r5[i])));
}

#endif
