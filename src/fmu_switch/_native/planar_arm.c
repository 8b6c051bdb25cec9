/* The planar arm's operational-space law and the exchange, sample after
 * sample, for N runs in lockstep (fmu_switch.arm.planar.cosim.planar_law's C stretch
 * on the one arm loop, fmu_switch.arm.loop; a single run is a batch of one).
 * Compiled after advance.c (its fmu_switch_ctx and fmu_switch_advance with n_in = 2 torques) and after the paper's law as
 * generated from Python (fmu_switch_motion (3a), fmu_switch_force (3b)).
 *
 * Written by hand from fmu_switch.arm.planar.model.PlanarArm.terms and
 * fmu_switch.arm.planar.controller.PlanarController.command, operation for operation
 * and in the same order (compiled with -ffp-contract=off: no fused
 * multiply-add; sin, cos and pow are the C library's, which Python's math
 * module calls), so every torque is the Python law's bit for bit
 * (tests/test_arm_loop.py compares whole runs). Why C: from Python the law's
 * 2 x 2 algebra and the three fmpy calls of a sample cost about 13 times the
 * FMU's own doStep. */

typedef struct {
    double m1, m2, l1, l2, lc1, lc2, I1, I2, g;   /* the law's model of the arm (mass_scale applied) */
    double nx, ny, tx, ty;                        /* wall normal and tangent */
    double k_p, k_d, k_f, b_f, k_p_t, k_d_t;      /* (3a)/(3b) along the normal; tangent gains */
    double x_tan0, v_tan_d, t0, h;                /* tangent reference x_tan0 + v_tan_d (t_k - t0) */
    int compensate, decouple;
} fmu_switch_planar_law;

/* outputs of a row, in fmu_switch.arm.planar.plant.OUTPUTS order */
enum { Q1, Q2, DQ1, DQ2, X_N, V_N, X_TAN, V_TAN, F_E, LAMBDA_N };
/* what the law gives beside the torques, per sample (the arm's result columns) */
enum { L_F_N, L_F_T, L_M_A, L_CONTACT, L_XT_D, L_SIZE };

static void fmu_switch_planar_command(const fmu_switch_planar_law *p, const double *y, const double *r, int k,
                                      double *tau, double *out)
{
    const double q1 = y[Q1], q2 = y[Q2], dq1 = y[DQ1], dq2 = y[DQ2];
    /* PlanarArm.terms */
    const double s1 = sin(q1), c1_ = cos(q1), s12 = sin(q1 + q2), c12 = cos(q1 + q2);
    const double cq2 = cos(q2);
    const double M22 = p->m2 * p->lc2 * p->lc2 + p->I2;
    const double M12 = M22 + p->m2 * p->l1 * p->lc2 * cq2;
    const double M11 = p->m1 * pow(p->lc1, 2.0) + p->I1 + M22 + p->m2 * p->l1 * p->l1
                       + 2.0 * p->m2 * p->l1 * p->lc2 * cq2;
    const double hh = -p->m2 * p->l1 * p->lc2 * sin(q2);
    const double gg = p->m2 * p->lc2 * p->g * c12;
    const double w12 = dq1 + dq2;
    const double J11 = -p->l1 * s1 - p->l2 * s12, J12 = -p->l2 * s12;
    const double J21 = p->l1 * c1_ + p->l2 * c12, J22 = p->l2 * c12;
    const double c1 = hh * (2.0 * dq1 * dq2 + dq2 * dq2), c2 = -hh * dq1 * dq1;
    const double g1 = (p->m1 * p->lc1 + p->m2 * p->l1) * p->g * c1_ + gg, g2 = gg;
    const double a1 = -p->l1 * c1_ * dq1 * dq1 - p->l2 * c12 * w12 * w12;
    const double a2 = -p->l1 * s1 * dq1 * dq1 - p->l2 * s12 * w12 * w12;
    /* PlanarController.command */
    const double nx = p->nx, ny = p->ny, tx = p->tx, ty = p->ty;
    const double dM = M11 * M22 - M12 * M12;
    const double i11 = M22 / dM, i12 = -M12 / dM, i22 = M11 / dM;
    const double n1 = nx * J11 + ny * J21, n2 = nx * J12 + ny * J22;
    const double t1 = tx * J11 + ty * J21, t2 = tx * J12 + ty * J22;
    const double Lnn = n1 * (i11 * n1 + i12 * n2) + n2 * (i12 * n1 + i22 * n2);
    const double Ltt = t1 * (i11 * t1 + i12 * t2) + t2 * (i12 * t1 + i22 * t2);
    const double Lnt = n1 * (i11 * t1 + i12 * t2) + n2 * (i12 * t1 + i22 * t2);
    const double M_a = 1.0 / Lnn;
    const int contact = y[X_N] > 0.0;                       /* the switch on x (3) */
    const double t_k = p->t0 + (double)k * p->h;              /* the loop's time column */
    const double xt_d = p->x_tan0 + p->v_tan_d * (t_k - p->t0);
    const double F_n = contact ? fmu_switch_force(y[V_N], y[F_E], r[3], p->k_f, p->b_f)              /* (3b) */
                               : fmu_switch_motion(y[X_N], y[V_N], r[0], r[1], r[2], M_a, p->k_p, p->k_d);  /* (3a) */
    const double F_t = (0.0 / Ltt + p->k_d_t * (p->v_tan_d - y[V_TAN]) + p->k_p_t * (xt_d - y[X_TAN]));
    const double dL = Lnn * Ltt - Lnt * Lnt;
    const double Ann = Ltt / dL, Ant = -Lnt / dL, Att = Lnn / dL;
    double Fn, Ft;
    if (p->decouple) {
        const double fn = F_n * Lnn, ft = F_t * Ltt;
        Fn = Ann * fn + Ant * ft;
        Ft = Ant * fn + Att * ft;
    } else {
        Fn = F_n;
        Ft = F_t;
    }
    if (p->compensate) {
        const double u1 = i11 * c1 + i12 * c2, u2 = i12 * c1 + i22 * c2;
        const double en = n1 * u1 + n2 * u2 - (nx * a1 + ny * a2);
        const double et = t1 * u1 + t2 * u2 - (tx * a1 + ty * a2);
        const double Fn2 = Fn + Ann * en + Ant * et, Ft2 = Ft + Ant * en + Att * et;
        Fn = Fn2;
        Ft = Ft2;
    }
    tau[0] = n1 * Fn + t1 * Ft;
    tau[1] = n2 * Fn + t2 * Ft;
    if (p->compensate) {
        tau[0] += g1;
        tau[1] += g2;
    }
    out[L_F_N] = F_n;
    out[L_F_T] = F_t;
    out[L_M_A] = M_a;
    out[L_CONTACT] = contact ? 1.0 : 0.0;
    out[L_XT_D] = xt_d;
}

static void fmu_switch_planar_law_of(const void *p, const double *y, const double *r, int k, double *tau,
                                     double *out)
{
    fmu_switch_planar_command((const fmu_switch_planar_law *)p, y, r, k, tau, out);
}

/* N runs in lockstep, sample after sample: fmu_switch_arm_run_many (advance.c) with this law. */
int fmu_switch_planar_run_many(fmu_switch_ctx *c, const fmu_switch_planar_law *p, int N, int k, int n,
                               const double *const *refs, double *const *law_out, double bound,
                               int *k_out, int *status)
{
    return fmu_switch_arm_run_many(c, p, sizeof *p, N, k, n, refs, law_out, L_SIZE, fmu_switch_planar_law_of,
                                   X_N, V_N, bound, k_out, status);
}
