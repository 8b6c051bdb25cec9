/* RigidContact: the 1-DOF manipulator (1) against a Kelvin-Voigt wall (2).
 *
 *   M dv/dt + b v = F_c - F_e                          (1)
 *   F_e = 0 for x <= 0,  k_e x + b_e v for x > 0       (2)
 *
 * States x, v; input F_c; contact gap (event indicator) x.  Travel limit:
 * when |x| reaches x_limit the FMU asks the master to stop (event
 * indicators x_limit - x, x_limit + x).
 */
#include <math.h>
#include "fmu_model.h"

#define PAR(field) VarParameter, offsetof(ModelData, field)
const VariableInfo modelVariables[] = {
  /* vr        name     kind, offset            min        max       min> max< */
    {vr_time,  "time",  VarIndependent, 0,       -INFINITY, INFINITY, false, false},
    {vr_x,     "x",     VarOutput, offsetof(ModelData, x),   -INFINITY, INFINITY, false, false},
    {vr_v,     "v",     VarOutput, offsetof(ModelData, v),   -INFINITY, INFINITY, false, false},
    {vr_F_e,   "F_e",   VarOutput, offsetof(ModelData, F_e), -INFINITY, INFINITY, false, false},
    {vr_F_c,   "F_c",   VarInput,  offsetof(ModelData, F_c), -INFINITY, INFINITY, false, false},
    {vr_M,     "M",     PAR(M),   0.0, INFINITY, true,  false},  /* M > 0 */
    {vr_b,     "b",     PAR(b),   0.0, INFINITY, false, false},  /* b >= 0 */
    {vr_k_e,   "k_e",   PAR(k_e), 0.0, INFINITY, true,  false},  /* k_e > 0 */
    {vr_b_e,   "b_e",   PAR(b_e), 0.0, INFINITY, true,  false},  /* b_e > 0 */
    {vr_x0,    "x0",    PAR(x0),  -INFINITY, INFINITY, false, false},
    {vr_v0,    "v0",    PAR(v0),  -INFINITY, INFINITY, false, false},
    {vr_der_x, "der(x)", VarLocal, offsetof(ModelData, der_x), -INFINITY, INFINITY, false, false},
    {vr_der_v, "der(v)", VarLocal, offsetof(ModelData, der_v), -INFINITY, INFINITY, false, false},
    {vr_x_limit, "x_limit", PAR(x_limit), 0.0, INFINITY, true, false},  /* x_limit > 0 */
    {vr_x_margin_up,   "x_margin_up",   VarLocal, offsetof(ModelData, x_margin_up),   -INFINITY, INFINITY, false, false},
    {vr_x_margin_down, "x_margin_down", VarLocal, offsetof(ModelData, x_margin_down), -INFINITY, INFINITY, false, false},
};
const size_t nModelVariables = sizeof(modelVariables) / sizeof(modelVariables[0]);

void setStartValues(ModelData *d) {
    d->M = 1.0;  d->b = 0.0;  d->k_e = 1e6;  d->b_e = 10.0;   /* paper, Sec. IV */
    d->x0 = -0.01;  d->v0 = 0.0;
    d->F_c = 0.0;
    d->x_limit = 1e4;      /* m: beyond the master's divergence bound |x| > 1e3 m, which acts first */
    d->x = d->x0;  d->v = d->v0;
}

void initialStates(const ModelData *d, double z[NX]) { z[0] = d->x0; z[1] = d->v0; }
void getStates(const ModelData *d, double z[NX])     { z[0] = d->x;  z[1] = d->v; }
void setStates(ModelData *d, const double z[NX])     { d->x = z[0];  d->v = z[1]; }
void getInputs(const ModelData *d, double u[NU])     { u[0] = d->F_c; }

double contactGap(const double z[NX]) { return z[0]; }   /* contact for x > 0 */
double travel(const double z[NX])     { return z[0]; }   /* |x| <= x_limit */
double travelLimit(const ModelData *d) { return d->x_limit; }

static double wallForce(const ModelData *d, int mode, double x, double v) {
    return mode == MODE_CONTACT ? d->k_e * x + d->b_e * v : 0.0;       /* (2) */
}

void derivatives(const ModelData *d, int mode, const double z[NX],
                 const double u[NU], double dz[NX]) {
    const double F_e = wallForce(d, mode, z[0], z[1]);
    dz[0] = z[1];
    dz[1] = (u[0] - d->b * z[1] - F_e) / d->M;                         /* (1) */
}

void calculateValues(ModelData *d, int mode) {
    const double z[NX] = {d->x, d->v}, u[NU] = {d->F_c};
    double dz[NX];
    derivatives(d, mode, z, u, dz);
    d->F_e = wallForce(d, mode, d->x, d->v);
    d->der_x = dz[0];
    d->der_v = dz[1];
    d->x_margin_up = d->x_limit - d->x;
    d->x_margin_down = d->x_limit + d->x;
}
