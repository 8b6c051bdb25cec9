/* The limit row of bench/bench_lockstep.py: the fixed-rate loop with the law
 * (3a)/(3b) in C, against the same FMU instance the Python master drives.
 * Benchmark only: the package's law is Python (fmu_switch.controller); this
 * copy exists to measure what a compiled master could reach. */
#include <stddef.h>
typedef int (*rw2_t)(void *, const unsigned int *, size_t, double *);
typedef int (*step2_t)(void *, double, double, int);

int native_run(void *comp, void *set, void *step, void *get, const unsigned int *vr_in,
               const unsigned int *vr_out, size_t n_out, long n, double t0, double h,
               const double *x_d, const double *dx_d, const double *ddx_d, const double *F_d,
               const double *gains, double *Y, double *F_c)
{
    const double M_a = gains[0], k_p = gains[1], k_d = gains[2], k_f = gains[3], b_f = gains[4];
    long k;
    int s = ((rw2_t)get)(comp, vr_out, n_out, Y);
    if (s > 1) return s;
    for (k = 0; k <= n; k++) {
        const double *y = Y + (size_t)k * n_out;
        double x = y[0], v = y[1], Fe = y[2], f;
        if (x > 0.0) f = F_d[k] + k_f * (F_d[k] - Fe) - b_f * v;                       /* (3b) */
        else f = M_a * ddx_d[k] + k_d * (dx_d[k] - v) + k_p * (x_d[k] - x);           /* (3a) */
        F_c[k] = f;
        if (k == n) break;
        if ((s = ((rw2_t)set)(comp, vr_in, 1, F_c + k)) > 1) return s;
        if ((s = ((step2_t)step)(comp, t0 + (double)k * h, h, 1)) > 1) return s;
        if ((s = ((rw2_t)get)(comp, vr_out, n_out, Y + (size_t)(k + 1) * n_out)) > 1) return s;
    }
    return 0;
}
