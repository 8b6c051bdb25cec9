/* CompliantContact: manipulator with a compliant wrist (15); the tip meets
 * the Kelvin-Voigt wall (2).
 *
 *   M dv/dt + b v = F_c - F_t                          (15a)
 *   M_t dv_t/dt   = F_t - F_e(x_t, v_t)                (15b)
 *   F_t = k_t (x - x_t) + b_t (v - v_t)                (15c)
 *   F_e = 0 for x_t <= 0,  k_e x_t + b_e v_t else      (2)
 *
 * States x, v, x_t, v_t; input F_c; contact gap (event indicator) x_t.
 * Travel limit: when the arm's |x| reaches x_limit the FMU asks the master
 * to stop (event indicators x_limit - x, x_limit + x).
 */
#include <math.h>
#include "fmu_model.h"

#define PAR(field) VarParameter, offsetof(ModelData, field)
#define OUT(field) VarOutput, offsetof(ModelData, field)
#define LOC(field) VarLocal, offsetof(ModelData, field)
#define NONE -INFINITY, INFINITY, false, false
const VariableInfo modelVariables[] = {
    {vr_time,  "time", VarIndependent, 0, NONE},
    {vr_x,     "x",    OUT(x),   NONE},
    {vr_v,     "v",    OUT(v),   NONE},
    {vr_F_e,   "F_e",  OUT(F_e), NONE},
    {vr_F_c,   "F_c",  VarInput, offsetof(ModelData, F_c), NONE},
    {vr_M,     "M",    PAR(M),   0.0, INFINITY, true,  false},  /* M > 0 */
    {vr_b,     "b",    PAR(b),   0.0, INFINITY, false, false},  /* b >= 0 */
    {vr_k_e,   "k_e",  PAR(k_e), 0.0, INFINITY, true,  false},  /* k_e > 0 */
    {vr_b_e,   "b_e",  PAR(b_e), 0.0, INFINITY, true,  false},  /* b_e > 0 */
    {vr_x0,    "x0",   PAR(x0),  NONE},
    {vr_v0,    "v0",   PAR(v0),  NONE},
    {vr_x_t,   "x_t",  OUT(x_t), NONE},
    {vr_v_t,   "v_t",  OUT(v_t), NONE},
    {vr_F_t,   "F_t",  OUT(F_t), NONE},
    {vr_M_t,   "M_t",  PAR(M_t), 0.0, INFINITY, true,  false},  /* M_t > 0 */
    {vr_k_t,   "k_t",  PAR(k_t), 0.0, INFINITY, true,  false},  /* k_t > 0 */
    {vr_b_t,   "b_t",  PAR(b_t), 0.0, INFINITY, false, false},  /* b_t >= 0 */
    {vr_x_t0,  "x_t0", PAR(x_t0), NONE},
    {vr_v_t0,  "v_t0", PAR(v_t0), NONE},
    {vr_der_x,   "der(x)",   LOC(der_x),   NONE},
    {vr_der_v,   "der(v)",   LOC(der_v),   NONE},
    {vr_der_x_t, "der(x_t)", LOC(der_x_t), NONE},
    {vr_der_v_t, "der(v_t)", LOC(der_v_t), NONE},
    {vr_x_limit, "x_limit", PAR(x_limit), 0.0, INFINITY, true, false},  /* x_limit > 0 */
    {vr_x_margin_up,   "x_margin_up",   VarLocal, offsetof(ModelData, x_margin_up),   -INFINITY, INFINITY, false, false},
    {vr_x_margin_down, "x_margin_down", VarLocal, offsetof(ModelData, x_margin_down), -INFINITY, INFINITY, false, false},
};
const size_t nModelVariables = sizeof(modelVariables) / sizeof(modelVariables[0]);

void setStartValues(ModelData *d) {
    d->M = 1.0;  d->b = 0.0;  d->k_e = 1e6;  d->b_e = 10.0;        /* Sec. IV */
    d->M_t = 0.05;  d->k_t = 5e4;  d->b_t = 171.0;                 /* Fig. 5 */
    d->x0 = -0.01;  d->v0 = 0.0;  d->x_t0 = -0.01;  d->v_t0 = 0.0;
    d->F_c = 0.0;
    d->x_limit = 1e4;      /* m: beyond the master's divergence bound |x| > 1e3 m, which acts first */
    d->x = d->x0;  d->v = d->v0;  d->x_t = d->x_t0;  d->v_t = d->v_t0;
}

void initialStates(const ModelData *d, double z[NX]) {
    z[0] = d->x0;  z[1] = d->v0;  z[2] = d->x_t0;  z[3] = d->v_t0;
}
void getStates(const ModelData *d, double z[NX]) {
    z[0] = d->x;  z[1] = d->v;  z[2] = d->x_t;  z[3] = d->v_t;
}
void setStates(ModelData *d, const double z[NX]) {
    d->x = z[0];  d->v = z[1];  d->x_t = z[2];  d->v_t = z[3];
}
void getInputs(const ModelData *d, double u[NU]) { u[0] = d->F_c; }

double contactGap(const double z[NX]) { return z[2]; }   /* contact for x_t > 0 */
double travel(const double z[NX])     { return z[0]; }   /* arm: |x| <= x_limit */
double travelLimit(const ModelData *d) { return d->x_limit; }

static double wallForce(const ModelData *d, int mode, double x_t, double v_t) {
    return mode == MODE_CONTACT ? d->k_e * x_t + d->b_e * v_t : 0.0;   /* (2) */
}

static double wristForce(const ModelData *d, const double z[NX]) {
    return d->k_t * (z[0] - z[2]) + d->b_t * (z[1] - z[3]);            /* (15c) */
}

void derivatives(const ModelData *d, int mode, const double z[NX],
                 const double u[NU], double dz[NX]) {
    const double F_t = wristForce(d, z);
    const double F_e = wallForce(d, mode, z[2], z[3]);
    dz[0] = z[1];
    dz[1] = (u[0] - d->b * z[1] - F_t) / d->M;                         /* (15a) */
    dz[2] = z[3];
    dz[3] = (F_t - F_e) / d->M_t;                                      /* (15b) */
}

void calculateValues(ModelData *d, int mode) {
    double z[NX], dz[NX];
    const double u[NU] = {d->F_c};
    getStates(d, z);
    derivatives(d, mode, z, u, dz);
    d->F_t = wristForce(d, z);
    d->F_e = wallForce(d, mode, d->x_t, d->v_t);
    d->der_x = dz[0];  d->der_v = dz[1];  d->der_x_t = dz[2];  d->der_v_t = dz[3];
    d->x_margin_up = d->x_limit - d->x;
    d->x_margin_down = d->x_limit + d->x;
}
