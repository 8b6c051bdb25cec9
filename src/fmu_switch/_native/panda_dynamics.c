/* The 7-joint arm's rigid-body dynamics: generic serial-chain algorithms over
 * the numbers of one kinematic tree.
 *
 * Compiled after the constants that fmu_switch.arm.panda.compiled.model_constants
 * generates from the URDF through pinocchio (PANDA_NJ joints, each with its
 * placement in the parent joint's frame panda_Rp / panda_pp, its unit axis
 * panda_axis, its body's mass panda_mass, centre of mass panda_com and
 * rotational inertia about it panda_Ic in the joint frame; the tool frame's
 * placement panda_tool_R / panda_tool_p in the last joint's frame). Used by
 * the PandaPlant FMU (panda_fmu.c) and the operational-space law (panda_law.c),
 * so that the plant and the law compute one model with one code.
 *
 * Everything is in base axes (world frame), O(n^2) for n = 7:
 *   forward kinematics   joint frames R_i, origins o_i, axes z_i, body COMs c_i (and inertias R_i Ic_i R_i^T)
 *   Jacobian             J_v col j = z_j x (p - o_j), J_w col j = z_j (base axes at the tool point)
 *   M(q)                 CRBA: composite bodies from the tip, M_ij = z_i . n_i(unit ddq_j)
 *   h(q, dq)             RNEA at ddq = 0 with the base accelerated by +g (gravity): C dq + G
 *   dJ/dt dq             the tool point's acceleration and the hand's angular acceleration at ddq = 0
 * Row-major matrices; no external library. */
#include <math.h>
#include <string.h>

typedef struct {
    double R[PANDA_NJ][9];    /* joint frame orientations (base axes) */
    double o[PANDA_NJ][3];    /* joint origins */
    double z[PANDA_NJ][3];    /* joint axes */
    double c[PANDA_NJ][3];    /* body centres of mass */
    double I[PANDA_NJ][9];    /* body rotational inertias about their COMs, base axes (R Ic R^T) */
    double Rt[9], p[3];       /* tool frame orientation and point */
} PandaKin;

static void pd_matvec3(const double *A, const double *x, double *y)
{
    y[0] = A[0] * x[0] + A[1] * x[1] + A[2] * x[2];
    y[1] = A[3] * x[0] + A[4] * x[1] + A[5] * x[2];
    y[2] = A[6] * x[0] + A[7] * x[1] + A[8] * x[2];
}

static void pd_matmul3(const double *A, const double *B, double *C)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

static void pd_cross(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static double pd_dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* rotation by angle q about the unit axis a (Rodrigues) */
static void pd_axis_rotation(const double *a, double q, double *R)
{
    const double s = sin(q), c = cos(q), t = 1.0 - c;
    R[0] = c + t * a[0] * a[0];        R[1] = t * a[0] * a[1] - s * a[2]; R[2] = t * a[0] * a[2] + s * a[1];
    R[3] = t * a[0] * a[1] + s * a[2]; R[4] = c + t * a[1] * a[1];        R[5] = t * a[1] * a[2] - s * a[0];
    R[6] = t * a[0] * a[2] - s * a[1]; R[7] = t * a[1] * a[2] + s * a[0]; R[8] = c + t * a[2] * a[2];
}

static void panda_kinematics(const double *q, PandaKin *K)
{
    static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double *Rpar = I3;
    const double zero[3] = {0.0, 0.0, 0.0};
    const double *opar = zero;
    double A[9], Rj[9], r[3];
    int i;
    for (i = 0; i < PANDA_NJ; i++) {
        pd_matmul3(Rpar, panda_Rp[i], A);                 /* the joint frame before its rotation */
        pd_matvec3(Rpar, panda_pp[i], r);
        K->o[i][0] = opar[0] + r[0]; K->o[i][1] = opar[1] + r[1]; K->o[i][2] = opar[2] + r[2];
        pd_axis_rotation(panda_axis[i], q[i], Rj);
        pd_matmul3(A, Rj, K->R[i]);
        pd_matvec3(A, panda_axis[i], K->z[i]);            /* the axis is fixed by its own rotation */
        pd_matvec3(K->R[i], panda_com[i], r);
        K->c[i][0] = K->o[i][0] + r[0]; K->c[i][1] = K->o[i][1] + r[1]; K->c[i][2] = K->o[i][2] + r[2];
        Rpar = K->R[i];
        opar = K->o[i];
    }
    pd_matmul3(Rpar, panda_tool_R, K->Rt);
    pd_matvec3(Rpar, panda_tool_p, r);
    K->p[0] = opar[0] + r[0]; K->p[1] = opar[1] + r[1]; K->p[2] = opar[2] + r[2];
}

/* the tool Jacobian (6 x PANDA_NJ): rows 0-2 dp/dq, rows 3-5 the angular velocity, base axes */
static void panda_jacobian(const PandaKin *K, double *J)
{
    int j;
    for (j = 0; j < PANDA_NJ; j++) {
        double d[3], v[3];
        d[0] = K->p[0] - K->o[j][0]; d[1] = K->p[1] - K->o[j][1]; d[2] = K->p[2] - K->o[j][2];
        pd_cross(K->z[j], d, v);
        J[0 * PANDA_NJ + j] = v[0]; J[1 * PANDA_NJ + j] = v[1]; J[2 * PANDA_NJ + j] = v[2];
        J[3 * PANDA_NJ + j] = K->z[j][0]; J[4 * PANDA_NJ + j] = K->z[j][1]; J[5 * PANDA_NJ + j] = K->z[j][2];
    }
}

/* body i's rotational inertia about its COM in base axes: R Ic R^T */
static void pd_world_inertia(const PandaKin *K, int i, double *Iw)
{
    double A[9];
    int r, c;
    pd_matmul3(K->R[i], panda_Ic[i], A);
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            Iw[3 * r + c] = A[3 * r] * K->R[i][3 * c] + A[3 * r + 1] * K->R[i][3 * c + 1] + A[3 * r + 2] * K->R[i][3 * c + 2];
}

/* the bodies' inertias in base axes, once per state for CRBA and RNEA (after panda_kinematics) */
static void panda_inertias(PandaKin *K)
{
    int i;
    for (i = 0; i < PANDA_NJ; i++) pd_world_inertia(K, i, K->I[i]);
}

/* I += m (|d|^2 E - d d^T): the parallel-axis term */
static void pd_add_parallel(double *I, double m, const double *d)
{
    const double dd = pd_dot3(d, d);
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            I[3 * r + c] += m * ((r == c ? dd : 0.0) - d[r] * d[c]);
}

/* M(q) (PANDA_NJ x PANDA_NJ, both triangles) by the composite-rigid-body algorithm (after panda_inertias) */
static void panda_mass_matrix(const PandaKin *K, double *M)
{
    double mc = 0.0, cc[3] = {0.0, 0.0, 0.0}, Ic[9] = {0};
    int i, j;
    for (j = PANDA_NJ - 1; j >= 0; j--) {
        /* composite body j..n: mass mc, COM cc, rotational inertia Ic about cc */
        double Iw[9], m = panda_mass[j], mn = mc + m, cn[3], d[3], f[3], w[3];
        int k;
        for (k = 0; k < 3; k++) cn[k] = (m * K->c[j][k] + mc * cc[k]) / mn;
        memcpy(Iw, K->I[j], sizeof Iw);
        for (k = 0; k < 3; k++) d[k] = K->c[j][k] - cn[k];
        pd_add_parallel(Iw, m, d);
        if (mc > 0.0) {
            for (k = 0; k < 3; k++) d[k] = cc[k] - cn[k];
            pd_add_parallel(Ic, mc, d);
            for (k = 0; k < 9; k++) Iw[k] += Ic[k];
        }
        memcpy(Ic, Iw, sizeof Ic);
        memcpy(cc, cn, sizeof cc);
        mc = mn;
        /* the wrench that turns the composite at unit rate about axis j: f at cc, moment about cc */
        for (k = 0; k < 3; k++) d[k] = cc[k] - K->o[j][k];
        pd_cross(K->z[j], d, f);
        for (k = 0; k < 3; k++) f[k] *= mc;
        pd_matvec3(Ic, K->z[j], w);
        for (i = 0; i <= j; i++) {
            double r[3], t[3];
            for (k = 0; k < 3; k++) r[k] = cc[k] - K->o[i][k];
            pd_cross(r, f, t);                       /* moment of f about o_i */
            M[i * PANDA_NJ + j] = M[j * PANDA_NJ + i] = pd_dot3(K->z[i], w) + pd_dot3(K->z[i], t);
        }
    }
}

/* h(q, dq) = C(q, dq) dq + G(q) by the recursive Newton-Euler algorithm at ddq = 0, gravity g
   along -z as the base accelerated upwards by g (after panda_inertias) */
static void panda_bias(const PandaKin *K, const double *dq, double g, double *h)
{
    double w[PANDA_NJ][3], dw[PANDA_NJ][3], ao[PANDA_NJ][3], F[PANDA_NJ][3], N[PANDA_NJ][3];
    double wp[3] = {0, 0, 0}, dwp[3] = {0, 0, 0}, aop[3] = {0.0, 0.0, g}, op[3] = {0, 0, 0};
    double fn[3] = {0, 0, 0}, nn[3] = {0, 0, 0};
    int i, k;
    for (i = 0; i < PANDA_NJ; i++) {
        const double *Iw = K->I[i];
        double r[3], t1[3], t2[3], Iwv[3], ac[3];
        for (k = 0; k < 3; k++) r[k] = K->o[i][k] - op[k];
        /* the origin's acceleration, carried by the parent body */
        pd_cross(dwp, r, t1);
        pd_cross(wp, r, t2);
        pd_cross(wp, t2, r);
        for (k = 0; k < 3; k++) ao[i][k] = aop[k] + t1[k] + r[k];
        pd_cross(wp, K->z[i], t1);
        for (k = 0; k < 3; k++) {
            w[i][k] = wp[k] + K->z[i][k] * dq[i];
            dw[i][k] = dwp[k] + t1[k] * dq[i];
        }
        for (k = 0; k < 3; k++) r[k] = K->c[i][k] - K->o[i][k];
        pd_cross(dw[i], r, t1);
        pd_cross(w[i], r, t2);
        pd_cross(w[i], t2, r);
        for (k = 0; k < 3; k++) ac[k] = ao[i][k] + t1[k] + r[k];
        for (k = 0; k < 3; k++) F[i][k] = panda_mass[i] * ac[k];
        pd_matvec3(Iw, dw[i], t1);
        pd_matvec3(Iw, w[i], Iwv);
        pd_cross(w[i], Iwv, t2);
        for (k = 0; k < 3; k++) N[i][k] = t1[k] + t2[k];
        memcpy(wp, w[i], sizeof wp);
        memcpy(dwp, dw[i], sizeof dwp);
        memcpy(aop, ao[i], sizeof aop);
        memcpy(op, K->o[i], sizeof op);
    }
    for (i = PANDA_NJ - 1; i >= 0; i--) {
        /* the wrench body i takes from its parent, its moment about o_i */
        double r[3], t1[3], t2[3], nf[3];
        for (k = 0; k < 3; k++) r[k] = K->c[i][k] - K->o[i][k];
        pd_cross(r, F[i], t1);
        if (i + 1 < PANDA_NJ) {
            for (k = 0; k < 3; k++) r[k] = K->o[i + 1][k] - K->o[i][k];
            pd_cross(r, fn, t2);
        } else {
            t2[0] = t2[1] = t2[2] = 0.0;
        }
        for (k = 0; k < 3; k++) {
            nf[k] = N[i][k] + nn[k] + t1[k] + t2[k];
            fn[k] = F[i][k] + fn[k];
        }
        memcpy(nn, nf, sizeof nn);
        h[i] = pd_dot3(K->z[i], nn);
    }
}

/* dJ/dt dq (6): the tool point's linear and the hand's angular acceleration at ddq = 0, base axes
   (pinocchio's classical acceleration in LOCAL_WORLD_ALIGNED) */
static void panda_jacobian_rate(const PandaKin *K, const double *dq, double *a)
{
    double w[3] = {0, 0, 0}, vo[PANDA_NJ][3], vp[3] = {0, 0, 0};
    int i, j, k;
    for (i = 0; i < PANDA_NJ; i++) {       /* velocities of the joint origins and of the tool point */
        vo[i][0] = vo[i][1] = vo[i][2] = 0.0;
        for (j = 0; j < i; j++) {
            double r[3], t[3];
            for (k = 0; k < 3; k++) r[k] = K->o[i][k] - K->o[j][k];
            pd_cross(K->z[j], r, t);
            for (k = 0; k < 3; k++) vo[i][k] += t[k] * dq[j];
        }
    }
    for (j = 0; j < PANDA_NJ; j++) {
        double r[3], t[3];
        for (k = 0; k < 3; k++) r[k] = K->p[k] - K->o[j][k];
        pd_cross(K->z[j], r, t);
        for (k = 0; k < 3; k++) vp[k] += t[k] * dq[j];
    }
    for (k = 0; k < 6; k++) a[k] = 0.0;
    for (j = 0; j < PANDA_NJ; j++) {
        double dz[3], r[3], t1[3], t2[3], dv[3];
        for (k = 0; k < 3; k++) w[k] += K->z[j][k] * dq[j];        /* body j's angular velocity */
        pd_cross(w, K->z[j], dz);                                   /* dz_j/dt */
        for (k = 0; k < 3; k++) { r[k] = K->p[k] - K->o[j][k]; dv[k] = vp[k] - vo[j][k]; }
        pd_cross(dz, r, t1);
        pd_cross(K->z[j], dv, t2);
        for (k = 0; k < 3; k++) {
            a[k] += (t1[k] + t2[k]) * dq[j];
            a[3 + k] += dz[k] * dq[j];
        }
    }
}

/* Cholesky factor L (lower, row-major) of the SPD n x n A; 0, or -1 when A is not positive definite */
static int pd_cholesky(int n, const double *A, double *L)
{
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) {
            double s = A[i * n + j];
            for (k = 0; k < j; k++) s -= L[i * n + k] * L[j * n + k];
            if (i == j) {
                if (!(s > 0.0)) return -1;
                L[i * n + i] = sqrt(s);
            } else {
                L[i * n + j] = s / L[j * n + j];
            }
        }
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++) L[i * n + j] = 0.0;
    return 0;
}

/* x = A^-1 b from the Cholesky factor of A (x may be b) */
static void pd_chol_solve(int n, const double *L, const double *b, double *x)
{
    int i, k;
    for (i = 0; i < n; i++) {
        double s = b[i];
        for (k = 0; k < i; k++) s -= L[i * n + k] * x[k];
        x[i] = s / L[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) {
        double s = x[i];
        for (k = i + 1; k < n; k++) s -= L[k * n + i] * x[k];
        x[i] = s / L[i * n + i];
    }
}

/* the normal Jacobian J_n = n^T J_v (PANDA_NJ) */
static void panda_normal_jacobian(const double *J, const double *n, double *Jn)
{
    int j;
    for (j = 0; j < PANDA_NJ; j++) Jn[j] = n[0] * J[j] + n[1] * J[PANDA_NJ + j] + n[2] * J[2 * PANDA_NJ + j];
}

/* Lambda_n = 1 / (J_n M^-1 J_n^T) from the Cholesky factor of M */
static double panda_normal_inertia(const double *L, const double *Jn)
{
    double x[PANDA_NJ];
    pd_chol_solve(PANDA_NJ, L, Jn, x);
    double s = 0.0;
    int j;
    for (j = 0; j < PANDA_NJ; j++) s += Jn[j] * x[j];
    return 1.0 / s;
}

/* the rotation vector of R (log3), |log| <= pi */
static void pd_log3(const double *R, double *w)
{
    const double tr = R[0] + R[4] + R[8];
    double c = 0.5 * (tr - 1.0), v[3], s, th;
    v[0] = R[7] - R[5]; v[1] = R[2] - R[6]; v[2] = R[3] - R[1];      /* 2 sin(th) axis */
    s = 0.5 * sqrt(pd_dot3(v, v));
    if (c > 1.0) c = 1.0;
    if (c < -1.0) c = -1.0;
    th = atan2(s, c);
    if (th < 1e-4) {                     /* th / (2 sin th) = (1 + th^2 / 6 + 7 th^4 / 360) / 2 */
        const double f = 0.5 * (1.0 + th * th / 6.0 + 7.0 * th * th * th * th / 360.0);
        w[0] = f * v[0]; w[1] = f * v[1]; w[2] = f * v[2];
    } else if (th < 3.14159265358979323846 - 1e-6) {
        const double f = th / (2.0 * s);
        w[0] = f * v[0]; w[1] = f * v[1]; w[2] = f * v[2];
    } else {                             /* near pi: the axis from the diagonal, signs from v */
        int k;
        for (k = 0; k < 3; k++) {
            double a = (R[4 * k] - c) / (1.0 - c);
            a = a > 0.0 ? sqrt(a) : 0.0;
            w[k] = th * (v[k] < 0.0 ? -a : a);
        }
    }
}
