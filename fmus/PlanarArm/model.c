/* PlanarArm: a 2-link planar arm against a Kelvin-Voigt wall (2).
 *
 *   M(q) ddq + C(q, dq) dq + B dq + G(q) = tau - J_n(q)^T F_e
 *   F_e = 0 for x_n <= 0,  k_e x_n + b_e v_n for x_n > 0          (2)
 *
 * with x_n = n . p(q) - d_w the end effector along the wall normal
 * n = (cos theta_n, sin theta_n).  The continuous states are the end effector
 * in the wall frame (x_n, x_tan, v_n, v_tan): the contact gap is a state, so
 * the shared code's event indicator and mode logic (affine in the state)
 * hold; the joints follow by inverse kinematics on the elbow branch of q2_0
 * (sign of sin q2_0), valid away from the stretched and folded singularities.
 * Not affine in the state: the Co-Simulation step uses integrator.c (an
 * embedded Runge-Kutta with located contact events) instead of flow.c.
 */
#include <math.h>
#include "fmu_model.h"

#define PAR(field) VarParameter, offsetof(ModelData, field)
#define OUT(field) VarOutput, offsetof(ModelData, field)
#define LOC(field) VarLocal, offsetof(ModelData, field)
const VariableInfo modelVariables[] = {
    {vr_time,  "time",  VarIndependent, 0, -INFINITY, INFINITY, false, false},
    {vr_x_n,   "x_n",   OUT(x_n),   -INFINITY, INFINITY, false, false},
    {vr_v_n,   "v_n",   OUT(v_n),   -INFINITY, INFINITY, false, false},
    {vr_x_tan, "x_tan", OUT(x_tan), -INFINITY, INFINITY, false, false},
    {vr_v_tan, "v_tan", OUT(v_tan), -INFINITY, INFINITY, false, false},
    {vr_F_e,   "F_e",   OUT(F_e),   -INFINITY, INFINITY, false, false},
    {vr_q1,    "q1",    OUT(q1),    -INFINITY, INFINITY, false, false},
    {vr_q2,    "q2",    OUT(q2),    -INFINITY, INFINITY, false, false},
    {vr_dq1,   "dq1",   OUT(dq1),   -INFINITY, INFINITY, false, false},
    {vr_dq2,   "dq2",   OUT(dq2),   -INFINITY, INFINITY, false, false},
    {vr_tau1,  "tau1",  VarInput, offsetof(ModelData, tau1), -INFINITY, INFINITY, false, false},
    {vr_tau2,  "tau2",  VarInput, offsetof(ModelData, tau2), -INFINITY, INFINITY, false, false},
    {vr_m1,  "m1",  PAR(m1),  0.0, INFINITY, false, false},   /* m1 >= 0 */
    {vr_m2,  "m2",  PAR(m2),  0.0, INFINITY, true,  false},   /* m2 > 0 */
    {vr_l1,  "l1",  PAR(l1),  0.0, INFINITY, true,  false},
    {vr_l2,  "l2",  PAR(l2),  0.0, INFINITY, true,  false},
    {vr_lc1, "lc1", PAR(lc1), 0.0, INFINITY, false, false},
    {vr_lc2, "lc2", PAR(lc2), 0.0, INFINITY, false, false},
    {vr_I1,  "I1",  PAR(I1),  0.0, INFINITY, false, false},
    {vr_I2,  "I2",  PAR(I2),  0.0, INFINITY, false, false},
    {vr_b1,  "b1",  PAR(b1),  0.0, INFINITY, false, false},
    {vr_b2,  "b2",  PAR(b2),  0.0, INFINITY, false, false},
    {vr_g,   "g",   PAR(g),   -INFINITY, INFINITY, false, false},
    {vr_k_e, "k_e", PAR(k_e), 0.0, INFINITY, true,  false},
    {vr_b_e, "b_e", PAR(b_e), 0.0, INFINITY, true,  false},
    {vr_theta_n, "theta_n", PAR(theta_n), -INFINITY, INFINITY, false, false},
    {vr_d_w, "d_w", PAR(d_w), -INFINITY, INFINITY, false, false},
    {vr_q1_0,  "q1_0",  PAR(q1_0),  -INFINITY, INFINITY, false, false},
    {vr_q2_0,  "q2_0",  PAR(q2_0),  -INFINITY, INFINITY, false, false},
    {vr_dq1_0, "dq1_0", PAR(dq1_0), -INFINITY, INFINITY, false, false},
    {vr_dq2_0, "dq2_0", PAR(dq2_0), -INFINITY, INFINITY, false, false},
    {vr_x_limit, "x_limit", PAR(x_limit), 0.0, INFINITY, true, false},
    {vr_tol, "tol", PAR(tol), 1e-14, 1e-3, false, false},     /* 1e-14 <= tol <= 1e-3 */
    {vr_der_x_n,   "der(x_n)",   LOC(der_x_n),   -INFINITY, INFINITY, false, false},
    {vr_der_x_tan, "der(x_tan)", LOC(der_x_tan), -INFINITY, INFINITY, false, false},
    {vr_der_v_n,   "der(v_n)",   LOC(der_v_n),   -INFINITY, INFINITY, false, false},
    {vr_der_v_tan, "der(v_tan)", LOC(der_v_tan), -INFINITY, INFINITY, false, false},
    {vr_x_margin_up,   "x_margin_up",   LOC(x_margin_up),   -INFINITY, INFINITY, false, false},
    {vr_x_margin_down, "x_margin_down", LOC(x_margin_down), -INFINITY, INFINITY, false, false},
    {vr_Lambda_n, "Lambda_n", OUT(Lambda_n), -INFINITY, INFINITY, false, false},
};
const size_t nModelVariables = sizeof(modelVariables) / sizeof(modelVariables[0]);

void setStartValues(ModelData *d) {
    /* two 0.5 m links of 2 kg and 1 kg (uniform rods), horizontal plane */
    d->m1 = 2.0;  d->m2 = 1.0;  d->l1 = 0.5;  d->l2 = 0.5;
    d->lc1 = 0.25;  d->lc2 = 0.25;
    d->I1 = 2.0 * 0.25 / 12.0;  d->I2 = 1.0 * 0.25 / 12.0;
    d->b1 = 0.0;  d->b2 = 0.0;  d->g = 0.0;
    d->k_e = 1e6;  d->b_e = 10.0;               /* paper, Sec. IV */
    d->theta_n = 0.0;  d->d_w = 0.6;
    d->q1_0 = -0.9;  d->q2_0 = 1.8;  d->dq1_0 = 0.0;  d->dq2_0 = 0.0;
    d->x_limit = 1e4;
    d->tol = 1e-10;
    d->tau1 = 0.0;  d->tau2 = 0.0;
    d->h_int = 0.0;
    {
        double z[NX];
        initialStates(d, z);
        setStates(d, z);
    }
}

static void wallFrame(const ModelData *d, double n[2], double t[2]) {
    n[0] = cos(d->theta_n);  n[1] = sin(d->theta_n);
    t[0] = -n[1];            t[1] = n[0];
}

static void jacobian(const ModelData *d, const double q[2], double J[4]) {
    const double s1 = sin(q[0]), c1 = cos(q[0]), s12 = sin(q[0] + q[1]), c12 = cos(q[0] + q[1]);
    J[0] = -d->l1 * s1 - d->l2 * s12;  J[1] = -d->l2 * s12;
    J[2] =  d->l1 * c1 + d->l2 * c12;  J[3] =  d->l2 * c12;
}

void initialStates(const ModelData *d, double z[NX]) {
    double n[2], t[2], J[4], p[2], v[2];
    const double q[2] = {d->q1_0, d->q2_0};
    wallFrame(d, n, t);
    jacobian(d, q, J);
    p[0] = d->l1 * cos(q[0]) + d->l2 * cos(q[0] + q[1]);
    p[1] = d->l1 * sin(q[0]) + d->l2 * sin(q[0] + q[1]);
    v[0] = J[0] * d->dq1_0 + J[1] * d->dq2_0;
    v[1] = J[2] * d->dq1_0 + J[3] * d->dq2_0;
    z[0] = n[0] * p[0] + n[1] * p[1] - d->d_w;
    z[1] = t[0] * p[0] + t[1] * p[1];
    z[2] = n[0] * v[0] + n[1] * v[1];
    z[3] = t[0] * v[0] + t[1] * v[1];
}

void getStates(const ModelData *d, double z[NX]) {
    z[0] = d->x_n;  z[1] = d->x_tan;  z[2] = d->v_n;  z[3] = d->v_tan;
}
void setStates(ModelData *d, const double z[NX]) {
    d->x_n = z[0];  d->x_tan = z[1];  d->v_n = z[2];  d->v_tan = z[3];
}
void getInputs(const ModelData *d, double u[NU]) { u[0] = d->tau1;  u[1] = d->tau2; }

double contactGap(const double z[NX]) { return z[0]; }   /* contact for x_n > 0 */
double travel(const double z[NX])     { return z[0]; }   /* |x_n| <= x_limit */
double travelLimit(const ModelData *d) { return d->x_limit; }

/* Joints from the wall-frame state: inverse kinematics on the elbow branch
   of q2_0, then dq = J^-1 v.  False (and NaN) out of reach or singular. */
static bool joints(const ModelData *d, const double z[NX], double q[2], double dq[2],
                   double J[4]) {
    double n[2], t[2], p[2], v[2], c2, s2, det;
    wallFrame(d, n, t);
    p[0] = (z[0] + d->d_w) * n[0] + z[1] * t[0];
    p[1] = (z[0] + d->d_w) * n[1] + z[1] * t[1];
    v[0] = z[2] * n[0] + z[3] * t[0];
    v[1] = z[2] * n[1] + z[3] * t[1];
    c2 = (p[0] * p[0] + p[1] * p[1] - d->l1 * d->l1 - d->l2 * d->l2) / (2.0 * d->l1 * d->l2);
    if (!(fabs(c2) < 1.0)) {
        q[0] = q[1] = dq[0] = dq[1] = NAN;
        return false;
    }
    s2 = sqrt(1.0 - c2 * c2);
    if (sin(d->q2_0) < 0.0) s2 = -s2;
    q[1] = atan2(s2, c2);
    q[0] = atan2(p[1], p[0]) - atan2(d->l2 * s2, d->l1 + d->l2 * c2);
    jacobian(d, q, J);
    det = J[0] * J[3] - J[1] * J[2];            /* = l1 l2 sin q2 */
    dq[0] = ( J[3] * v[0] - J[1] * v[1]) / det;
    dq[1] = (-J[2] * v[0] + J[0] * v[1]) / det;
    return true;
}

static void massMatrix(const ModelData *d, const double q[2], double M[4]) {
    const double c2 = cos(q[1]);
    const double M22 = d->m2 * d->lc2 * d->lc2 + d->I2;
    const double M12 = M22 + d->m2 * d->l1 * d->lc2 * c2;
    M[0] = d->m1 * d->lc1 * d->lc1 + d->I1 + M22 + d->m2 * d->l1 * d->l1
           + 2.0 * d->m2 * d->l1 * d->lc2 * c2;
    M[1] = M[2] = M12;
    M[3] = M22;
}

static double wallForce(const ModelData *d, int mode, double x_n, double v_n) {
    return mode == MODE_CONTACT ? d->k_e * x_n + d->b_e * v_n : 0.0;   /* (2) */
}

/* Lambda_n = 1 / (J_n M^-1 J_n^T) */
static double normalInertia(const ModelData *d, const double q[2], const double J[4]) {
    double n[2], t[2], M[4], Jn[2], det, s;
    wallFrame(d, n, t);
    massMatrix(d, q, M);
    Jn[0] = n[0] * J[0] + n[1] * J[2];
    Jn[1] = n[0] * J[1] + n[1] * J[3];
    det = M[0] * M[3] - M[1] * M[2];
    s = (Jn[0] * (M[3] * Jn[0] - M[1] * Jn[1]) + Jn[1] * (-M[2] * Jn[0] + M[0] * Jn[1])) / det;
    return 1.0 / s;
}

void derivatives(const ModelData *d, int mode, const double z[NX],
                 const double u[NU], double dz[NX]) {
    double q[2], dq[2], J[4], M[4], n[2], t[2], r[2], ddq[2], a[2], det, h, w12, F_e;
    dz[0] = z[2];     /* kinematic, also out of reach: the shared mode logic reads */
    dz[1] = z[3];     /* d(gap)/dt from dz[0] alone */
    if (!joints(d, z, q, dq, J)) {
        dz[2] = dz[3] = NAN;   /* out of reach: the caller reports it */
        return;
    }
    wallFrame(d, n, t);
    massMatrix(d, q, M);
    F_e = wallForce(d, mode, z[0], z[2]);
    h = -d->m2 * d->l1 * d->lc2 * sin(q[1]);
    /* r = tau - C dq - B dq - G - J_n^T F_e */
    r[0] = u[0] - h * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]) - d->b1 * dq[0]
           - ((d->m1 * d->lc1 + d->m2 * d->l1) * cos(q[0]) + d->m2 * d->lc2 * cos(q[0] + q[1])) * d->g
           - (n[0] * J[0] + n[1] * J[2]) * F_e;
    r[1] = u[1] + h * dq[0] * dq[0] - d->b2 * dq[1]
           - d->m2 * d->lc2 * cos(q[0] + q[1]) * d->g
           - (n[0] * J[1] + n[1] * J[3]) * F_e;
    det = M[0] * M[3] - M[1] * M[2];
    ddq[0] = ( M[3] * r[0] - M[1] * r[1]) / det;
    ddq[1] = (-M[2] * r[0] + M[0] * r[1]) / det;
    /* ddp = J ddq + dJ/dt dq */
    w12 = dq[0] + dq[1];
    a[0] = J[0] * ddq[0] + J[1] * ddq[1] - d->l1 * cos(q[0]) * dq[0] * dq[0]
           - d->l2 * cos(q[0] + q[1]) * w12 * w12;
    a[1] = J[2] * ddq[0] + J[3] * ddq[1] - d->l1 * sin(q[0]) * dq[0] * dq[0]
           - d->l2 * sin(q[0] + q[1]) * w12 * w12;
    dz[2] = n[0] * a[0] + n[1] * a[1];
    dz[3] = t[0] * a[0] + t[1] * a[1];
}

void calculateValues(ModelData *d, int mode) {
    double z[NX], u[NU], dz[NX], q[2], dq[2], J[4];
    getStates(d, z);
    getInputs(d, u);
    derivatives(d, mode, z, u, dz);
    if (joints(d, z, q, dq, J)) {
        d->Lambda_n = normalInertia(d, q, J);
    } else {
        d->Lambda_n = NAN;
    }
    d->q1 = q[0];  d->q2 = q[1];  d->dq1 = dq[0];  d->dq2 = dq[1];
    d->F_e = wallForce(d, mode, d->x_n, d->v_n);
    d->der_x_n = dz[0];  d->der_x_tan = dz[1];  d->der_v_n = dz[2];  d->der_v_tan = dz[3];
    d->x_margin_up = d->x_limit - d->x_n;
    d->x_margin_down = d->x_limit + d->x_n;
}
