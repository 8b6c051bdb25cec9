/* One co-simulation exchange in one call: set F_c of sample k, step the FMU
 * over [t_k, t_k + h), get the outputs of sample k + 1 into the result row.
 *
 * Why C: from Python, each call through ctypes costs far more than the
 * reference FMU's own step (about 0.25 us against 0.04 us); doing the three
 * FMI calls of a sample in one call removes two thirds of that. The
 * controller stays in Python; fmu_switch.fastpath compiles this file on
 * first use and falls back to three ctypes calls when no C compiler exists.
 *
 * The FMI functions are called through pointers taken from the FMU's own
 * library (no FMI header needed: the signatures are spelled out below).
 */
#include <math.h>
#include <stddef.h>
#include <stdbool.h>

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
    size_t fc_stride;     /* doubles from F_c of sample k to k + 1 (1 for one run's own array) */
} fmu_switch_ctx;

int fmu_switch_advance(fmu_switch_ctx *c, int k)
{
    int s;
    double t = c->t0 + (double)k * c->h;   /* t_k = t0 + k h, as the master's time column */
    double *row = c->Y + (size_t)(k + 1) * c->row_stride;
    double *fc = c->F_c + (size_t)k * c->fc_stride;
    if (c->fmi_version == 2) {
        s = ((rw2_t)c->set)(c->component, c->vr_in, 1, fc);
        if (s > 1) { c->failed = 1; return s; }
        s = ((step2_t)c->step)(c->component, t, c->h, 1);
        if (s > 1) { c->failed = 2; return s; }
        s = ((rw2_t)c->get)(c->component, c->vr_out, c->n_out, row);
    } else {
        bool event = false, terminate = false, early = false;
        double last = t;
        s = ((rw3_t)c->set)(c->component, c->vr_in, 1, fc, 1);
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
