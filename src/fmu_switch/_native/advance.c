/* One co-simulation exchange in one call: set the inputs of sample k (F_c,
 * or an arm's joint torques), step the FMU over [t_k, t_k + h), get the
 * outputs of sample k + 1 into the result row.
 *
 * Why C: from Python, each call through ctypes costs far more than the
 * reference FMU's own step (about 0.25 us against 0.04 us); doing the three
 * FMI calls of a sample in one call removes two thirds of that. The law
 * is Python (fmu_switch.controller); fmu_switch_run_law below runs it in C
 * from code generated from that Python. fmu_switch.fastpath compiles this
 * file on first use and falls back to three ctypes calls when no C compiler
 * exists.
 *
 * The FMI functions are called through pointers taken from the FMU's own
 * library (no FMI header needed: the signatures are spelled out below).
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

/* The FMI 2 logger every plant of the process is given (fmu_switch.plant.fmi2_callbacks):
 * it formats the variadic message, which ctypes cannot pass to Python, and hands it to the
 * process's one Python logger, set once by fmu_switch_set_logger. fmpy's own proxy keeps
 * its target in one static that any later fmpy instantiation in the process overwrites with
 * a callback of its own, freed with that FMU object: a plant's next message then jumped
 * into freed memory (an illegal instruction). This target is ours alone. */
typedef void (*fmu_switch_logger_t)(void *env, const char *instance, int status, const char *category,
                                    const char *message);
static fmu_switch_logger_t fmu_switch_logger_target = NULL;

void fmu_switch_set_logger(fmu_switch_logger_t target)
{
    fmu_switch_logger_target = target;
}

void fmu_switch_log_proxy(void *env, const char *instance, int status, const char *category,
                          const char *message, ...)
{
    char buffer[2048];
    va_list args;
    if (!fmu_switch_logger_target || !message)
        return;
    va_start(args, message);
    vsnprintf(buffer, sizeof buffer, message, args);
    va_end(args);
    fmu_switch_logger_target(env, instance, status, category, buffer);
}

typedef int (*rw2_t)(void *, const unsigned int *, size_t, double *);
typedef int (*step2_t)(void *, double, double, int);
typedef int (*rw3_t)(void *, const unsigned int *, size_t, double *, size_t);
typedef int (*step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);

typedef struct {
    void *component;
    void *set;            /* fmi2SetReal / fmi3SetFloat64 */
    void *step;           /* fmi2DoStep / fmi3DoStep */
    void *get;            /* fmi2GetReal / fmi3GetFloat64 */
    const unsigned int *vr_in;
    const unsigned int *vr_out;
    size_t n_out;
    double *F_c;          /* F_c[k], the held input of sample k */
    double *Y;            /* result rows, n_out values each */
    double t0, h;
    int fmi_version;      /* 2 or 3 */
    int failed;           /* which call failed: 0 get, 1 set, 2 step, 3 step asked to terminate */
    size_t row_stride;    /* doubles from row k to row k + 1 of Y (n_out for one run's own array) */
    size_t fc_stride;     /* doubles from F_c of sample k to k + 1 (n_in for one run's own array) */
    size_t n_in;          /* inputs set each sample from F_c[k * fc_stride ...]: 1 for the 1-DOF plant,
                             the joint torques for an arm */
    int64_t k0;           /* the run's sample at row 0 of Y and F_c: 0, or the first sample of a window
                             of a long run (rows are the window's, the time the run's: t0 + (k0 + k) h) */
} fmu_switch_ctx;

int fmu_switch_advance(fmu_switch_ctx *c, int k)
{
    int s;
    double t = c->t0 + (double)(c->k0 + k) * c->h;   /* t_k = t0 + k h, as the master's time column */
    double *row = c->Y + (size_t)(k + 1) * c->row_stride;
    double *fc = c->F_c + (size_t)k * c->fc_stride;
    if (c->fmi_version == 2) {
        s = ((rw2_t)c->set)(c->component, c->vr_in, c->n_in, fc);
        if (s > 1) { c->failed = 1; return s; }
        s = ((step2_t)c->step)(c->component, t, c->h, 1);
        if (s > 1) { c->failed = 2; return s; }
        s = ((rw2_t)c->get)(c->component, c->vr_out, c->n_out, row);
    } else {
        bool event = false, terminate = false, early = false;
        double last = t;
        s = ((rw3_t)c->set)(c->component, c->vr_in, c->n_in, fc, c->n_in);
        if (s > 1) { c->failed = 1; return s; }
        s = ((step3_t)c->step)(c->component, t, c->h, true, &event, &terminate, &early, &last);
        if (s > 1) { c->failed = 2; return s; }
        if (terminate) { c->failed = 3; return 2; }   /* the FMU asks the master to stop (cosim: "terminated") */
        s = ((rw3_t)c->get)(c->component, c->vr_out, c->n_out, row, c->n_out);
    }
    if (s > 1) c->failed = 0;
    return s;
}

/* The lockstep batch master (fmu_switch.lockstep): sample k of n runs in one
 * call, each run its own FMU instance and context; runs whose active[i] is 0
 * (stopped earlier) are skipped. status[i] receives the run's FMI status.
 *
 * The master's checks of a sample cost more in numpy than the exchange
 * itself, and almost never find anything; so they are screened here.
 * flag[i] = 2: F_c[k] is not finite, the run is not stepped (the master
 * then ends it with the single-run master's record); flag[i] = 1: the new
 * row has |x| >= bound or a non-finite v or F_e (outputs 0, 1, 2), and the
 * master runs its full checks at sample k + 1. *flagged counts both. */
int fmu_switch_advance_many(fmu_switch_ctx *c, int n, int k, const unsigned char *active, int *status,
                            unsigned char *flag, double bound, int *flagged)
{
    int i, worst = 0;
    for (i = 0; i < n; i++) {
        const double *row;
        if (!active[i]) continue;
        if (!isfinite(c[i].F_c[(size_t)k * c[i].fc_stride])) { flag[i] = 2; (*flagged)++; continue; }
        status[i] = fmu_switch_advance(c + i, k);
        if (status[i] > worst) worst = status[i];
        if (status[i] > 1) continue;
        row = c[i].Y + (size_t)(k + 1) * c[i].row_stride;
        if (!(fabs(row[0]) < bound) || !isfinite(row[1]) || !isfinite(row[2])) { flag[i] = 1; (*flagged)++; }
    }
    return worst;
}

/* The law and the exchange, sample after sample, for the lockstep batch
 * master when every run has an ideal measurement and the law has a C
 * translation: from sample k to n - 1, for each run still going, F_c[k] from
 * its row k and references; then the exchange and screen of
 * fmu_switch_advance_many. It stops after the first sample whose exchange
 * failed or flagged a run (*k_out = that sample: the master handles it as
 * after its own call), or at the last row (*k_out = n: the master computes
 * and checks it itself).
 *
 * The law is not written here: fastpath.py generates it from Python,
 * operation for operation (no FMA: compiled with -ffp-contract=off), so F_c
 * is the Python law's bit for bit. The paper's: fmu_switch_motion and
 * fmu_switch_force from fmu_switch.controller.motion_control and
 * force_control, the one definition of (3a)/(3b), switched below; gains
 * holds M_a, k_p, k_d, k_f, b_f, n_runs each. A user's law
 * (FMU_SWITCH_USER_LAW): fmu_switch_user from its function, gains holding
 * the constants it reads. refs[j][k * ref_row[j] + i * ref_col[j]] is
 * reference j (x_d, dx_d, ddx_d, F_d) of run i at sample k. */
/* An arm's law: from a row of the plant's outputs y and the normal's references r
 * (x_d, dx_d, ddx_d, F_d) at sample k, the joint torques (tau) and the law's own
 * outputs of the sample (out); p is the arm's parameter structure of the run. */
typedef void (*fmu_switch_arm_command)(const void *p, const double *y, const double *r, int k, double *tau,
                                       double *out);

/* N arm runs in lockstep, sample after sample (time-major), from row k of each:
 * get its outputs, then law and exchange. Run i ends alone with status[i]:
 * 0 at the last row (k_out[i] = n: the loop computes it), -1 when a row's
 * outputs leave the bound (|y[x_n]| > bound, or y[x_n], y[v_n] not finite:
 * k_out[i] = that row, not computed: the loop checks and ends it), or the FMI
 * status of a failed call (c[i].failed says which; k_out[i] = the last row
 * that is complete, or k - 1 when the first get failed). The others go on;
 * every run's numbers are its own run's alone (the runs share nothing), so a
 * run of a batch is its single run (N = 1) bit for bit. params: N structures
 * of param_size bytes; refs: 4 pointers per run (a value per sample);
 * law_out: a pointer per run, law_size values per sample. Returns the worst
 * status (the largest). Each arm's C (planar_arm.c, panda_law.c) calls it
 * with its law and the columns of x_n and v_n in its outputs. */
int fmu_switch_arm_run_many(fmu_switch_ctx *c, const void *params, size_t param_size, int N, int k, int n,
                            const double *const *refs, double *const *law_out, size_t law_size,
                            fmu_switch_arm_command command, int x_n, int v_n, double bound,
                            int *k_out, int *status)
{
    enum { GOING = 1 };                     /* never a final status: Warning does not stop a run */
    int going = 0, worst = 0, i;
    for (i = 0; i < N; i++) {
        int s;
        double *y = c[i].Y + (size_t)k * c[i].row_stride;
        if (c[i].fmi_version == 2)
            s = ((rw2_t)c[i].get)(c[i].component, c[i].vr_out, c[i].n_out, y);
        else
            s = ((rw3_t)c[i].get)(c[i].component, c[i].vr_out, c[i].n_out, y, c[i].n_out);
        if (s > 1) { c[i].failed = 0; k_out[i] = k - 1; status[i] = s; continue; }
        status[i] = GOING;
        going++;
    }
    for (; going > 0; k++) {
        for (i = 0; i < N; i++) {
            const double *y, *const *ri;
            double r[4];
            int s;
            if (status[i] != GOING)
                continue;
            y = c[i].Y + (size_t)k * c[i].row_stride;
            if (!(isfinite(y[x_n]) && isfinite(y[v_n])) || fabs(y[x_n]) > bound) s = -1;
            else if (k >= n) s = 0;
            else {
                ri = refs + 4 * (size_t)i;
                r[0] = ri[0][k]; r[1] = ri[1][k]; r[2] = ri[2][k]; r[3] = ri[3][k];
                command((const char *)params + (size_t)i * param_size, y, r, k,
                        c[i].F_c + (size_t)k * c[i].fc_stride, law_out[i] + (size_t)k * law_size);
                s = fmu_switch_advance(c + i, k);
                if (s <= 1)
                    continue;                   /* stepped: row k + 1 next sample */
            }
            k_out[i] = k;
            status[i] = s;
            going--;
        }
    }
    for (i = 0; i < N; i++)
        if (status[i] > worst)
            worst = status[i];
    return worst;
}

#ifndef FMU_SWITCH_NO_LAW
#ifdef FMU_SWITCH_USER_LAW
static double fmu_switch_law(const double *gains, int n_runs, int i, int on_x, double x, double v, double F_e,
                             const double *r)
{
    (void)n_runs; (void)i; (void)on_x;
    return fmu_switch_user(gains, x, v, F_e, r[0], r[1], r[2], r[3]);
}
#else
static double fmu_switch_law(const double *gains, int n_runs, int i, int on_x, double x, double v, double F_e,
                             const double *r)
{
    const double *M_a = gains, *k_p = gains + n_runs, *k_d = gains + 2 * n_runs;
    const double *k_f = gains + 3 * n_runs, *b_f = gains + 4 * n_runs;
    return (on_x ? x > 0.0 : F_e > 0.0)
        ? fmu_switch_force(v, F_e, r[3], k_f[i], b_f[i])                        /* (3b) */
        : fmu_switch_motion(x, v, r[0], r[1], r[2], M_a[i], k_p[i], k_d[i]);    /* (3a) */
}
#endif

int fmu_switch_run_law(fmu_switch_ctx *c, int n_runs, int k, int n, const unsigned char *active, int *status,
                       unsigned char *flag, double bound, int *flagged, const double *gains,
                       const double *const *refs, const int64_t *ref_row, const int64_t *ref_col, int on_x,
                       int *k_out)
{
    int i, worst;
    for (; k < n; k++) {
        for (i = 0; i < n_runs; i++) {
            const double *row;
            double r[4];
            int j;
            if (!active[i]) continue;
            row = c[i].Y + (size_t)k * c[i].row_stride;
            for (j = 0; j < 4; j++) r[j] = refs[j][(int64_t)k * ref_row[j] + (int64_t)i * ref_col[j]];
            c[i].F_c[(size_t)k * c[i].fc_stride] = fmu_switch_law(gains, n_runs, i, on_x, row[0], row[1], row[2], r);
        }
        worst = fmu_switch_advance_many(c, n_runs, k, active, status, flag, bound, flagged);
        if (worst > 1 || *flagged) { *k_out = k; return worst; }
    }
    *k_out = n;
    return 0;
}
#endif
