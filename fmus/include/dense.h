/*
 * dense.h -- the two small dense kernels of the exact flows' inner loops (flow.c,
 * expm.c, the exporter's event_exact.c), inline: a step without a contact change is one
 * matrix-vector product and a few dot products, too short for a call.
 */
#ifndef FMU_DENSE_H
#define FMU_DENSE_H

static inline void matvec(int n, const double *A, const double *x, double *y) {
    int i, k;
    for (i = 0; i < n; i++) {
        double s = 0.0;
        for (k = 0; k < n; k++) s += A[i * n + k] * x[k];
        y[i] = s;
    }
}

static inline double dot(int n, const double *a, const double *b) {
    double s = 0.0;
    int i;
    for (i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}

#endif
