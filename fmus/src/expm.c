/*
 * expm.c -- the small dense algebra of the exact flows: products, the 1-norm and
 * exp(A tau) by Pade 13 with scaling and squaring (Higham 2005).  Used by flow.c (the
 * reference FMUs' exact Co-Simulation of each contact mode) and by the exporter's
 * event_exact.c (the exact flow of each discrete configuration).
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "dense.h"

/* ------------------------------------------------------ small dense algebra */

void matmul(int n, const double *A, const double *B, double *C) {
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double s = 0.0;
            for (k = 0; k < n; k++) s += A[i * n + k] * B[k * n + j];
            C[i * n + j] = s;
        }
}

double norm1(int n, const double *A) {
    double m = 0.0;
    int i, j;
    for (j = 0; j < n; j++) {
        double s = 0.0;
        for (i = 0; i < n; i++) s += fabs(A[i * n + j]);
        if (s > m) m = s;
    }
    return m;
}

/* Solve P X = Q (n x n, row major, in place in Q) by LU with partial pivoting. */
static void solve(int n, double *P, double *Q) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int p = k;
        double amax = fabs(P[k * n + k]);
        for (i = k + 1; i < n; i++)
            if (fabs(P[i * n + k]) > amax) { amax = fabs(P[i * n + k]); p = i; }
        if (p != k)
            for (j = 0; j < n; j++) {
                double t = P[k * n + j]; P[k * n + j] = P[p * n + j]; P[p * n + j] = t;
                t = Q[k * n + j]; Q[k * n + j] = Q[p * n + j]; Q[p * n + j] = t;
            }
        for (i = k + 1; i < n; i++) {
            double f = P[i * n + k] / P[k * n + k];
            if (f == 0.0) continue;
            for (j = k; j < n; j++) P[i * n + j] -= f * P[k * n + j];
            for (j = 0; j < n; j++) Q[i * n + j] -= f * Q[k * n + j];
        }
    }
    for (k = n - 1; k >= 0; k--)
        for (j = 0; j < n; j++) {
            double s = Q[k * n + j];
            for (i = k + 1; i < n; i++) s -= P[k * n + i] * Q[i * n + j];
            Q[k * n + j] = s / P[k * n + k];
        }
}

/* exp(A tau): diagonal Pade approximant of degree 13 with scaling and
   squaring (Higham, SIAM J. Matrix Anal. Appl. 26 (2005) 1179), the method
   behind scipy.linalg.expm.  The matrices here are at most 6 x 6. */
void expmTimes(int dim, const double *A, double tau, double *E) {
    static const double b[14] = {
        64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
        1187353796428800.0, 129060195264000.0, 10559470521600.0,
        670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
        960960.0, 16380.0, 182.0, 1.0};
    const double theta13 = 5.371920351148152;
    double X[NA * NA], X2[NA * NA], X4[NA * NA], X6[NA * NA];
    double T[NA * NA], U[NA * NA], V[NA * NA], P[NA * NA];
    double nrm, scale;
    const int n = NA, nn = NA * NA;  /* sized for the augmented system only */
    int i, s = 0;

    if (dim != NA) return;
    for (i = 0; i < nn; i++) X[i] = A[i] * tau;
    nrm = norm1(n, X);
    if (!(nrm <= DBL_MAX)) {
        /* A tau overflows (stiff extreme parameters times a long step): no
           finite exponential; the caller finds the non-finite state and
           reports it.  (Also keeps the scaling exponent s below finite.) */
        for (i = 0; i < nn; i++) E[i] = NAN;
        return;
    }
    if (nrm > theta13) {
        s = (int)ceil(log2(nrm / theta13));
        if (s < 0) s = 0;
    }
    scale = ldexp(1.0, -s);
    for (i = 0; i < nn; i++) X[i] *= scale;
    matmul(n, X, X, X2);
    matmul(n, X2, X2, X4);
    matmul(n, X4, X2, X6);
    /* U = X [X6 (b13 X6 + b11 X4 + b9 X2) + b7 X6 + b5 X4 + b3 X2 + b1 I] */
    for (i = 0; i < nn; i++) T[i] = b[13] * X6[i] + b[11] * X4[i] + b[9] * X2[i];
    matmul(n, X6, T, U);
    for (i = 0; i < nn; i++) U[i] += b[7] * X6[i] + b[5] * X4[i] + b[3] * X2[i];
    for (i = 0; i < n; i++) U[i * n + i] += b[1];
    matmul(n, X, U, T);
    memcpy(U, T, sizeof(double) * (size_t)nn);
    /* V = X6 (b12 X6 + b10 X4 + b8 X2) + b6 X6 + b4 X4 + b2 X2 + b0 I */
    for (i = 0; i < nn; i++) T[i] = b[12] * X6[i] + b[10] * X4[i] + b[8] * X2[i];
    matmul(n, X6, T, V);
    for (i = 0; i < nn; i++) V[i] += b[6] * X6[i] + b[4] * X4[i] + b[2] * X2[i];
    for (i = 0; i < n; i++) V[i * n + i] += b[0];
    /* (V - U) E = (V + U) */
    for (i = 0; i < nn; i++) { P[i] = V[i] - U[i]; E[i] = V[i] + U[i]; }
    solve(n, P, E);
    for (; s > 0; s--) {
        matmul(n, E, E, T);
        memcpy(E, T, sizeof(double) * (size_t)nn);
    }
}
