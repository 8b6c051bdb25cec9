/* dopri5_step.h -- one step of the Dormand-Prince 5(4) pair of dopri5.h, the
 * right-hand side a callback.  Shared by the arm FMUs' integrators
 * (fmus/PlanarArm/integrator.c, src/fmu_switch/_native/panda_fmu.c); include
 * after dopri5.h (NX).
 */
#ifndef FMU_SWITCH_DOPRI5_STEP_H
#define FMU_SWITCH_DOPRI5_STEP_H

/* dz = f(z) */
typedef void (*Dopri5Rhs)(const void *ctx, const double *z, double *dz);

/* one step of length h from z (k1 = f(z)): zn, k7 = f(zn) (FSAL), the error estimate err */
static void dopri5Step(Dopri5Rhs f, const void *ctx, const double *z, const double *k1, double h,
                       double *zn, double *k7, double *err)
{
    double k2[NX], k3[NX], k4[NX], k5[NX], k6[NX], y[NX];
    int i;
    for (i = 0; i < NX; i++) y[i] = z[i] + h * a21 * k1[i];
    f(ctx, y, k2);
    for (i = 0; i < NX; i++) y[i] = z[i] + h * (a31 * k1[i] + a32 * k2[i]);
    f(ctx, y, k3);
    for (i = 0; i < NX; i++) y[i] = z[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
    f(ctx, y, k4);
    for (i = 0; i < NX; i++) y[i] = z[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
    f(ctx, y, k5);
    for (i = 0; i < NX; i++)
        y[i] = z[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
    f(ctx, y, k6);
    for (i = 0; i < NX; i++)
        zn[i] = z[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
    f(ctx, zn, k7);
    for (i = 0; i < NX; i++)
        err[i] = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
}

#endif
