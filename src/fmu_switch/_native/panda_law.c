/* The 7-joint arm's operational-space law and the exchange, sample after
 * sample, for N runs in lockstep (fmu_switch.arm.panda.cosim.panda_law's C
 * stretch on the one arm loop, fmu_switch.arm.loop; a single run is a batch
 * of one). Compiled after advance.c (fmu_switch_ctx,
 * fmu_switch_advance with n_in = 7 torques), after the paper's law as
 * generated from Python (fmu_switch_motion (3a), fmu_switch_force (3b)) and
 * after the arm's generated constants and panda_dynamics.c: the law's model
 * is the plant FMU's code (M by CRBA, h by RNEA, J and dJ/dt dq at the tool).
 *
 * A translation of fmu_switch.arm.panda.controller.PandaController.command,
 * step for step; its numbers differ from that Python's (pinocchio's
 * algorithms and numpy's LAPACK round differently) by ~1e-12 relative
 * (tests/test_panda_compiled.py). The loop's Python rows call
 * fmu_switch_panda_command below, so a run is the same bit for bit whether
 * a row was computed in this stretch or in Python. Why C: from Python the
 * law (pinocchio's calls, 6 x 6 inverses) costs about 370 us a sample. */

typedef struct {
    double n[3];                          /* unit normal into the surface */
    double k_p, k_d, k_f, b_f;            /* (3a)/(3b) along the normal */
    double mass_scale, omega_t, zeta_t, k_null, d_null;
    double g;                             /* the law's gravity (its h(q, dq)) */
    double q_rest[PANDA_NJ];              /* null-space rest posture */
    double p_d[3], R_d[9], dp_d[3];       /* the held tool point, orientation, velocity */
} fmu_switch_panda_law;

/* outputs of a row, in fmu_switch.arm.panda.plant.OUTPUTS order */
enum { PY_Q = 0, PY_DQ = PANDA_NJ, PY_X_N = 2 * PANDA_NJ, PY_V_N, PY_F_E, PY_LAMBDA_N, PY_P };
/* what the law gives beside the torques, per sample */
enum { PL_F_N, PL_M_A, PL_CONTACT, PL_SIZE };

/* M, h (gravity g), J (6 x 7), the tool point and orientation, dJ/dt dq at (q, dq): the tests' window */
void fmu_switch_panda_terms(const double *q, const double *dq, double g, double *M, double *h, double *J,
                            double *p, double *R, double *dJdq)
{
    PandaKin K;
    panda_kinematics(q, &K);
    panda_inertias(&K);
    panda_mass_matrix(&K, M);
    panda_bias(&K, dq, g, h);
    panda_jacobian(&K, J);
    memcpy(p, K.p, sizeof K.p);
    memcpy(R, K.Rt, sizeof K.Rt);
    panda_jacobian_rate(&K, dq, dJdq);
}

void fmu_switch_panda_log3(const double *R, double *w) { pd_log3(R, w); }

/* one sample: y the plant's outputs, r = (x_d, dx_d, ddx_d, F_d); tau (7), out (PL_SIZE) */
void fmu_switch_panda_command(const fmu_switch_panda_law *p, const double *y, const double *r, double *tau,
                              double *out)
{
    enum { N = PANDA_NJ };
    PandaKin K;
    const double *q = y + PY_Q, *dq = y + PY_DQ;
    double J[6 * N], M[N * N], L[N * N], MiJT[N * 6], A[36], LA[36], Lam[36], Jn[N], x[N], h[N];
    double v[6], a[6], dJdq[6], F[6], Jbar[N * 6], tau0[N], e[3], Rerr[9], Jb[6];
    double s, M_a, F_n, w2, dz, lin[3], nl;
    int i, j, k, contact;
    panda_kinematics(q, &K);
    panda_jacobian(&K, J);
    panda_inertias(&K);
    panda_mass_matrix(&K, M);
    for (i = 0; i < N * N; i++) M[i] *= p->mass_scale;          /* M_hat = mass_scale M */
    pd_cholesky(N, M, L);
    for (i = 0; i < 6; i++) {                                    /* MiJT = M_hat^-1 J^T */
        double col[N];
        for (j = 0; j < N; j++) col[j] = J[i * N + j];
        pd_chol_solve(N, L, col, col);
        for (j = 0; j < N; j++) MiJT[j * 6 + i] = col[j];
    }
    for (i = 0; i < 6; i++)                                      /* A = J M_hat^-1 J^T */
        for (j = 0; j < 6; j++) {
            s = 0.0;
            for (k = 0; k < N; k++) s += J[i * N + k] * MiJT[k * 6 + j];
            A[i * 6 + j] = s;
        }
    for (i = 0; i < 6; i++)                                      /* symmetric to the last bit */
        for (j = 0; j < i; j++) A[i * 6 + j] = A[j * 6 + i];
    pd_cholesky(6, A, LA);
    for (i = 0; i < 6; i++) {                                    /* Lambda_hat = A^-1 */
        double col[6] = {0, 0, 0, 0, 0, 0};
        col[i] = 1.0;
        pd_chol_solve(6, LA, col, col);
        for (j = 0; j < 6; j++) Lam[j * 6 + i] = col[j];
    }
    panda_normal_jacobian(J, p->n, Jn);
    pd_chol_solve(N, L, Jn, x);
    s = 0.0;
    for (j = 0; j < N; j++) s += Jn[j] * x[j];
    M_a = 1.0 / s;                                               /* Lambda_hat_n */
    contact = y[PY_X_N] > 0.0;                                   /* the switch on x (3) */
    F_n = contact ? fmu_switch_force(y[PY_V_N], y[PY_F_E], r[3], p->k_f, p->b_f)                  /* (3b) */
                  : fmu_switch_motion(y[PY_X_N], y[PY_V_N], r[0], r[1], r[2], M_a, p->k_p, p->k_d); /* (3a) */
    for (i = 0; i < 6; i++) {
        s = 0.0;
        for (k = 0; k < N; k++) s += J[i * N + k] * dq[k];
        v[i] = s;
    }
    w2 = p->omega_t * p->omega_t;
    dz = 2.0 * p->zeta_t * p->omega_t;
    for (i = 0; i < 3; i++) lin[i] = w2 * (p->p_d[i] - K.p[i]) + dz * (p->dp_d[i] - v[i]);
    nl = pd_dot3(p->n, lin);                                     /* onto the tangent plane */
    for (i = 0; i < 3; i++)                                      /* R_d R^T */
        for (j = 0; j < 3; j++)
            Rerr[i * 3 + j] = p->R_d[i * 3] * K.Rt[j * 3] + p->R_d[i * 3 + 1] * K.Rt[j * 3 + 1]
                              + p->R_d[i * 3 + 2] * K.Rt[j * 3 + 2];
    pd_log3(Rerr, e);
    panda_jacobian_rate(&K, dq, dJdq);
    for (i = 0; i < 3; i++) {
        a[i] = p->n[i] * (F_n / M_a) + (lin[i] - p->n[i] * nl) - dJdq[i];
        a[3 + i] = w2 * e[i] - dz * v[3 + i] - dJdq[3 + i];
    }
    for (i = 0; i < 6; i++) {                                    /* F = Lambda_hat a */
        s = 0.0;
        for (k = 0; k < 6; k++) s += Lam[i * 6 + k] * a[k];
        F[i] = s;
    }
    for (i = 0; i < N; i++)                                      /* Jbar = M_hat^-1 J^T Lambda_hat */
        for (j = 0; j < 6; j++) {
            s = 0.0;
            for (k = 0; k < 6; k++) s += MiJT[i * 6 + k] * Lam[k * 6 + j];
            Jbar[i * 6 + j] = s;
        }
    for (i = 0; i < N; i++) tau0[i] = -p->k_null * (q[i] - p->q_rest[i]) - p->d_null * dq[i];
    for (j = 0; j < 6; j++) {                                    /* Jbar^T tau0 */
        s = 0.0;
        for (k = 0; k < N; k++) s += Jbar[k * 6 + j] * tau0[k];
        Jb[j] = s;
    }
    panda_bias(&K, dq, p->g, h);
    for (i = 0; i < N; i++) {                                    /* J^T F + N^T tau0 + h */
        double f = 0.0, b = 0.0;
        for (k = 0; k < 6; k++) {
            f += J[k * N + i] * F[k];
            b += J[k * N + i] * Jb[k];
        }
        tau[i] = f + tau0[i] - b + h[i];
    }
    out[PL_F_N] = F_n;
    out[PL_M_A] = M_a;
    out[PL_CONTACT] = contact ? 1.0 : 0.0;
}

static void fmu_switch_panda_law_of(const void *p, const double *y, const double *r, int k, double *tau,
                                    double *out)
{
    (void)k;
    fmu_switch_panda_command((const fmu_switch_panda_law *)p, y, r, tau, out);
}

/* N runs in lockstep, sample after sample (time-major), each stopping alone:
 * fmu_switch_arm_run_many (advance.c) with this law; a single run is a call of
 * one, bit for bit a run of a batch. refs: 4 pointers per run (x_d, dx_d,
 * ddx_d, F_d); law_out: a pointer per run, PL_SIZE values per sample. */
int fmu_switch_panda_run_many(fmu_switch_ctx *c, const fmu_switch_panda_law *p, int N, int k, int n,
                              const double *const *refs, double *const *law_out, double bound,
                              int *k_out, int *status)
{
    return fmu_switch_arm_run_many(c, p, sizeof *p, N, k, n, refs, law_out, PL_SIZE, fmu_switch_panda_law_of,
                                   PY_X_N, PY_V_N, bound, k_out, status);
}
