/*
 * flow.c -- exact Co-Simulation integrator for piecewise-linear plants.
 *
 * Why not a general ODE solver: with the contact mode fixed, the plants (1)+(2)
 * and (15)+(2) are linear time-invariant, and doStep holds the input F_c
 * constant over the step.  With the augmented state w = [z; u; 1] each mode
 * is dw/dt = Aug_m w, whose flow is exactly w(t + h) = exp(Aug_m h) w(t).  So
 * the only errors are rounding errors: no step-size control, no order, no
 * tolerance, and the stiff contact mode (eigenvalues ~1e3..1e5 1/s) costs
 * nothing extra.  A fixed-rate master repeats the same h, so exp(Aug_m h) is
 * cached per mode and a step without contact change is one small
 * matrix-vector product.
 *
 * Contact make and break: the gap g = gRow . w is a linear functional of the
 * flow.  A step is cut into sub-intervals short against the fastest time
 * scale (rate * delta <= THETA, rate >= spectral radius of Aug_m), so that
 * within one the gap has at most one extremum.  On each sub-interval the
 * gap and its rate are known at both ends; a sign change of the gap, or an
 * extremum towards the boundary (rate changes sign; its location is found
 * and the gap evaluated there), reveals a crossing even when the gap touches
 * zero inside the step and returns -- a grazing contact is not skipped.
 * The crossing time is then found by safeguarded Newton-bisection on the
 * exact flow to 4 ulp of the absolute time, and the integration restarts
 * in the new mode from the point just past the crossing (so the state is
 * always on the side of the boundary that matches its mode, as in (2):
 * contact for gap > 0, free for gap <= 0).
 *
 * Travel limit: x - x_limit and -x - x_limit are linear functionals of the
 * flow as well, watched on the same sub-intervals and located the same way
 * (sign change at the ends, or a maximum inside that reaches zero).  The
 * step stops just past the first instant where |x| = x_limit, before any
 * later contact change; comp->s.limitReached tells the FMI layer.  A cheap
 * bound decides whether a maximum inside can reach the limit at all, so the
 * far-off default limit (1000 m) costs two dot products per sub-interval
 * and changes no result.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "fmu_model.h"
#include "dense.h"

#define THETA          0.25      /* max rate * sub-interval length */
#define MAX_CROSSINGS  100000    /* per doStep: guards against chattering */
#define MAX_SUBSTEPS   1e7       /* bounds one doStep to ~0.3 s of CPU */
#define MAX_ITER       200
#define MAX_EXPM       100000    /* per doStep: ~0.1 s; bounds crossing and
                                    extremum searches of a fast oscillation */

/* ---------------------------------------------------------- mode matrices */

/* An upper bound of the spectral radius that is close to it:
   rho(A) <= ||A^16||^(1/16), computed on A / ||A|| against overflow.  The
   plain norm would overestimate stiff mechanical modes by ~omega (it sees
   k/M, not sqrt(k/M)) and cut steps needlessly fine. */
static double rateBound(const double *A) {
    double B[NA * NA], T[NA * NA], s = norm1(NA, A), r;
    int i;
    if (s == 0.0) return 0.0;
    for (i = 0; i < NA * NA; i++) B[i] = A[i] / s;
    for (i = 0; i < 4; i++) {
        matmul(NA, B, B, T);
        memcpy(B, T, sizeof(B));
    }
    r = norm1(NA, B);
    return r > 0.0 ? s * pow(r, 1.0 / 16.0) : 0.0;
}

Status buildFlow(ModelInstance *comp) {
    Flow *F = &comp->flow;
    const ModelData *d = &comp->s.d;
    double z0[NX], u0[NU], c[NX], e[NX], f[NX], u[NU];
    int m, i, j;

    for (i = 0; i < NX; i++) z0[i] = 0.0;
    for (i = 0; i < NU; i++) u0[i] = 0.0;
    for (m = 0; m < 2; m++) {
        double *A = F->Aug[m];
        memset(A, 0, sizeof(F->Aug[m]));
        /* probe the affine right-hand side column by column */
        derivatives(d, m, z0, u0, c);
        for (j = 0; j < NX; j++) {
            memcpy(e, z0, sizeof(e));
            e[j] = 1.0;
            derivatives(d, m, e, u0, f);
            for (i = 0; i < NX; i++) A[i * NA + j] = f[i] - c[i];
        }
        for (j = 0; j < NU; j++) {
            memcpy(u, u0, sizeof(u));
            u[j] = 1.0;
            derivatives(d, m, z0, u, f);
            for (i = 0; i < NX; i++) A[i * NA + NX + j] = f[i] - c[i];
        }
        for (i = 0; i < NX; i++) A[i * NA + NA - 1] = c[i];
        for (i = 0; i < NA * NA; i++)
            if (!isfinite(A[i])) {
                logError(comp, "Mode %d matrix entry (%d, %d) = %g is not finite; "
                         "check the parameters.", m, i / NA, i % NA, A[i]);
                return Error;
            }
        F->rate[m] = rateBound(A);
        F->cache[m].h = 0.0;
    }
    /* gap row: g = gRow . w */
    {
        const double g0 = contactGap(z0);
        for (j = 0; j < NA; j++) F->gRow[j] = 0.0;
        for (j = 0; j < NX; j++) {
            memcpy(e, z0, sizeof(e));
            e[j] = 1.0;
            F->gRow[j] = contactGap(e) - g0;
        }
        F->gRow[NA - 1] = g0;
    }
    for (m = 0; m < 2; m++)
        for (j = 0; j < NA; j++) {
            double s1 = 0.0, s2 = 0.0;
            for (i = 0; i < NA; i++) s1 += F->gRow[i] * F->Aug[m][i * NA + j];
            F->dgRow[m][j] = s1;
            (void)s2;
        }
    for (m = 0; m < 2; m++)
        for (j = 0; j < NA; j++) {
            double s = 0.0;
            for (i = 0; i < NA; i++) s += F->dgRow[m][i] * F->Aug[m][i * NA + j];
            F->ddgRow[m][j] = s;
        }
    /* travel limit rows: l = 0: x - x_limit, l = 1: -x - x_limit */
    {
        const double x0 = travel(z0), L = travelLimit(d);
        int l;
        for (j = 0; j < NA; j++) F->limRow[0][j] = F->limRow[1][j] = 0.0;
        for (j = 0; j < NX; j++) {
            memcpy(e, z0, sizeof(e));
            e[j] = 1.0;
            F->limRow[0][j] = travel(e) - x0;
            F->limRow[1][j] = -(travel(e) - x0);
        }
        F->limRow[0][NA - 1] = x0 - L;
        F->limRow[1][NA - 1] = -x0 - L;
        for (m = 0; m < 2; m++)
            for (l = 0; l < 2; l++)
                for (j = 0; j < NA; j++) {
                    double s1 = 0.0;
                    for (i = 0; i < NA; i++) s1 += F->limRow[l][i] * F->Aug[m][i * NA + j];
                    F->dlimRow[m][l][j] = s1;
                }
        for (m = 0; m < 2; m++)
            for (l = 0; l < 2; l++)
                for (j = 0; j < NA; j++) {
                    double s2 = 0.0;
                    for (i = 0; i < NA; i++) s2 += F->dlimRow[m][l][i] * F->Aug[m][i * NA + j];
                    F->ddlimRow[m][l][j] = s2;
                }
    }
    F->built = *d;
    F->ready = true;
    return OK;
}

/* ------------------------------------------------------- crossing location */

/* Find the switch of the class (value > 0) of f(tau) = row . exp(Aug tau) w
   inside the bracket (lo, hi], class(f(lo)) != class(f(hi)).  Returns the
   right end hi of the final bracket (hi - lo <= tol) and the flow there in
   wHi (which holds the flow at the initial hi on entry). */
static double refine(Flow *F, const double *Aug, const double *row,
                     const double *drow, const double *w, double lo, double flo,
                     double hi, double fhi, double tol, double *wHi) {
    double E[NA * NA], wt[NA];
    const int clo = flo > 0;
    double tau, width = hi - lo;
    int it;

    tau = (fhi != flo) ? hi - fhi * (hi - lo) / (fhi - flo) : 0.5 * (lo + hi);
    for (it = 0; it < MAX_ITER && hi - lo > tol; it++) {
        double f, fp, tn;
        if (!(tau > lo && tau < hi)) tau = 0.5 * (lo + hi);
        if (!(tau > lo && tau < hi)) break;  /* bracket at resolution limit */
        expmTimes(NA, Aug, tau, E);
        F->nExpm++;
        matvec(NA, E, w, wt);
        f = dot(NA, row, wt);
        fp = dot(NA, drow, wt);
        if ((f > 0) == clo) { lo = tau; flo = f; }
        else { hi = tau; fhi = f; memcpy(wHi, wt, sizeof(wt)); }
        /* Newton from the new point; bisect when it leaves the bracket or
           the bracket does not at least halve every second iteration */
        tn = (fp != 0.0 && isfinite(fp)) ? tau - f / fp : 0.5 * (lo + hi);
        if (fabs(tn - tau) < 0.5 * tol)      /* converged from one side: */
            tn = tau + copysign(tol, tn - tau); /* step across to close it */
        if (!(tn > lo && tn < hi)) tn = 0.5 * (lo + hi);
        if ((it & 1) && hi - lo > 0.5 * width) tn = 0.5 * (lo + hi);
        if (it & 1) width = hi - lo;
        tau = tn;
    }
    (void)flo; (void)fhi;
    return hi;
}

/* Does the plant leave mode m within (0, delta] of the sub-interval that
   starts at wa?  ga, dga, gb, dgb: gap and its rate at both ends, wb: flow
   at the end.  On a crossing returns true, the local time tau of the point
   just past it and the flow there in wOut. */
static bool leaves(Flow *F, int m, const double *wa, double ga, double dga,
                   const double *wb, double gb, double dgb, double delta,
                   double tol, double *tau, double *wOut) {
    const double *Aug = F->Aug[m];
    /* class(g) = g > 0 is the mode that (2) assigns; wrong side = other mode */
    const bool wrongB = (gb > 0) != (m == MODE_CONTACT);
    /* an extremum towards the boundary inside: a maximum in free motion, a
       minimum in contact */
    const bool ext = m == MODE_FREE ? (dga > 0 && dgb < 0) : (dga < 0 && dgb > 0);
    (void)ga;
    if (ext) {
        double we[NA], ge, te;
        memcpy(we, wb, sizeof(we));
        te = refine(F, Aug, F->dgRow[m], F->ddgRow[m], wa, 0.0, dga, delta, dgb,
                    fmax(tol, 1e-9 * delta), we);
        ge = dot(NA, F->gRow, we);
        if ((ge > 0) != (m == MODE_CONTACT)) {         /* dips across: (0, te] */
            memcpy(wOut, we, sizeof(we));
            *tau = refine(F, Aug, F->gRow, F->dgRow[m], wa, 0.0, ga, te, ge, tol, wOut);
            return true;
        }
        if (wrongB) {                                  /* crosses after: (te, delta] */
            memcpy(wOut, wb, sizeof(we));
            *tau = refine(F, Aug, F->gRow, F->dgRow[m], wa, te, ge, delta, gb, tol, wOut);
            return true;
        }
        return false;
    }
    if (wrongB) {
        memcpy(wOut, wb, sizeof(double) * NA);
        *tau = refine(F, Aug, F->gRow, F->dgRow[m], wa, 0.0, ga, delta, gb, tol, wOut);
        return true;
    }
    return false;
}

/* Does f = limRow[l] . w (< 0 at wa: inside the travel limit) reach 0
   within (0, delta] of the sub-interval in mode m?  fa, dfa, fb, dfb: f and
   its rate at both ends, wb: flow at the end.  On a crossing returns true,
   the local time tau of the point just past it (f > 0, or f == 0 exactly)
   and the flow there in wOut. */
static bool reachesLimit(Flow *F, int m, int l, const double *wa, double fa, double dfa,
                         const double *wb, double fb, double dfb, double delta,
                         double tol, double *tau, double *wOut) {
    const double *Aug = F->Aug[m], *row = F->limRow[l], *drow = F->dlimRow[m][l];
    if (fb >= 0) {
        memcpy(wOut, wb, sizeof(double) * NA);
        *tau = fb > 0 ? refine(F, Aug, row, drow, wa, 0.0, fa, delta, fb, tol, wOut) : delta;
        return true;
    }
    /* both ends inside: only a maximum of f inside the sub-interval can
       reach the limit.  The sub-interval is short against the fastest rate,
       so f is close to concave there and max f <= min(fa + dfa delta,
       fb - dfb delta); the factor 2 is margin.  Only then is the maximum
       located (the far-off default limit never gets here). */
    if (dfa > 0 && dfb < 0 && fa + 2.0 * dfa * delta >= 0 && fb - 2.0 * dfb * delta >= 0) {
        double we[NA], fe, te;
        memcpy(we, wb, sizeof(we));
        te = refine(F, Aug, drow, F->ddlimRow[m][l], wa, 0.0, dfa, delta, dfb,
                    fmax(tol, 1e-9 * delta), we);
        fe = dot(NA, row, we);
        if (fe >= 0) {
            memcpy(wOut, we, sizeof(we));
            *tau = fe > 0 ? refine(F, Aug, row, drow, wa, 0.0, fa, te, fe, tol, wOut) : te;
            return true;
        }
    }
    return false;
}

static bool atLimit(const Flow *F, const double *w) {
    return dot(NA, F->limRow[0], w) >= 0 || dot(NA, F->limRow[1], w) >= 0;
}

/* --------------------------------------------------------------- doStep */

static bool finiteFlow(const double *P) {
    int i;
    for (i = 0; i < NA * NA; i++)
        if (!isfinite(P[i])) return false;
    return true;
}

Status advanceExact(ModelInstance *comp, double h, bool stopAtEvent,
                    double *advanced, bool *event) {
    Flow *F = &comp->flow;
    double w[NA], wb[NA], wn[NA], wl[NA], wt[NA], Phi[NA * NA];
    double tloc = 0.0, tol;
    int m, nCross = 0;
    bool limitHit;
    unsigned long expm0 = F->nExpm;
    const double L = travelLimit(&comp->s.d);

    *event = false;
    *advanced = 0.0;
    if (!F->ready && buildFlow(comp) != OK) return Error;
    getStates(&comp->s.d, w);
    getInputs(&comp->s.d, w + NX);
    w[NA - 1] = 1.0;
    m = modeFromState(comp);
    /* crossing times to 4 ulp of the absolute time */
    tol = 4.0 * DBL_EPSILON * (fabs(comp->s.time) + h);
    limitHit = atLimit(F, w);            /* already there: stop at once */

    while (!limitHit && h - tloc > tol) {
        const double rem = h - tloc;
        double nsub = ceil(F->rate[m] * rem / THETA), delta, ga, dga, fa[2], dfa;
        const double *P;
        long k, n;
        bool crossed = false;

        if (nsub < 1.0) nsub = 1.0;
        if (nsub > MAX_SUBSTEPS) {
            logError(comp, "DoStep: step %g s needs %g sub-intervals at rate %g 1/s; "
                     "use a shorter communication step.", rem, nsub, F->rate[m]);
            return Error;
        }
        n = (long)nsub;
        delta = rem / nsub;
        if (tloc == 0.0) {              /* a fixed-rate master repeats delta */
            FlowCacheEntry *c = &F->cache[m];
            if (c->h != delta) {
                expmTimes(NA, F->Aug[m], delta, c->Phi);
                F->nExpm++;
                c->h = finiteFlow(c->Phi) ? delta : 0.0;   /* cache only a good one */
            }
            P = c->Phi;
        } else {                        /* remainder after a crossing */
            expmTimes(NA, F->Aug[m], delta, Phi);
            F->nExpm++;
            P = Phi;
        }
        if (P == Phi || F->cache[m].h == 0.0) {
            if (!finiteFlow(P)) {
                logError(comp, "DoStep: the flow of mode %d over %g s is not finite (the "
                         "mode matrix times the step overflows); check the parameters or "
                         "use a shorter communication step.", m, delta);
                return Error;
            }
        }
        ga = dot(NA, F->gRow, w);
        dga = dot(NA, F->dgRow[m], w);
        fa[0] = dot(NA, F->limRow[0], w);     /* x - x_limit */
        fa[1] = -fa[0] - 2.0 * L;              /* -x - x_limit */
        dfa = dot(NA, F->dlimRow[m][0], w);   /* rate of limit 1 is -dfa */
        for (k = 0; k < n; k++) {
            double gb, dgb, tau, fb[2], dfb, tauL = 0.0, tl;
            bool hitL = false;
            int l;
            matvec(NA, P, w, wb);
            gb = dot(NA, F->gRow, wb);
            dgb = dot(NA, F->dgRow[m], wb);
            fb[0] = dot(NA, F->limRow[0], wb);
            fb[1] = -fb[0] - 2.0 * L;
            dfb = dot(NA, F->dlimRow[m][0], wb);
            if (F->nExpm - expm0 > MAX_EXPM) {
                logError(comp, "DoStep: more than %d matrix exponentials for one step of "
                         "%g s at t = %.17g s (the contact gap oscillates at up to %g 1/s); "
                         "use a shorter communication step.", MAX_EXPM, h, comp->s.time,
                         F->rate[m]);
                return Error;
            }
            for (l = 0; l < 2; l++)
                if (reachesLimit(F, m, l, w, fa[l], l ? -dfa : dfa, wb, fb[l],
                                 l ? -dfb : dfb, delta, tol, &tl, wt) &&
                    (!hitL || tl < tauL)) {
                    hitL = true;
                    tauL = tl;
                    memcpy(wl, wt, sizeof(wl));
                }
            if (leaves(F, m, w, ga, dga, wb, gb, dgb, delta, tol, &tau, wn) &&
                !(hitL && tauL <= tau)) {      /* a contact change comes first */
                tloc += (double)k * delta + tau;
                memcpy(w, wn, sizeof(w));
                m = 1 - m;
                crossed = true;
                F->nCrossings++;
                logEvent(comp, "t = %.17g s: contact %s inside DoStep (gap %.3g m, "
                         "gap rate %.6g m/s).", comp->s.time + tloc,
                         m == MODE_CONTACT ? "made" : "broken",
                         dot(NA, F->gRow, w), dot(NA, F->dgRow[m], w));
                limitHit = atLimit(F, w);      /* both at once, to the tolerance */
                break;
            }
            if (hitL) {                        /* |x| = x_limit: stop here */
                tloc += (double)k * delta + tauL;
                memcpy(w, wl, sizeof(w));
                limitHit = true;
                break;
            }
            memcpy(w, wb, sizeof(w));
            ga = gb;
            dga = dgb;
            fa[0] = fb[0];
            fa[1] = fb[1];
            dfa = dfb;
        }
        if (limitHit) break;
        if (!crossed) { tloc = h; break; }
        if (++nCross > MAX_CROSSINGS) {
            logError(comp, "DoStep: more than %d contact changes within one step of "
                     "%g s at t = %.17g s (chattering).", MAX_CROSSINGS, h, comp->s.time);
            return Error;
        }
        if (stopAtEvent) { *event = true; break; }
    }
    if (tloc > h) tloc = h;
    setStates(&comp->s.d, w);
    comp->s.mode = m;
    comp->s.modeValid = true;
    *advanced = (h - tloc <= tol) ? h : tloc;
    if (limitHit) {
        F->nLimits++;
        comp->s.limitReached = true;
    }
    for (m = 0; m < NX; m++)
        if (!isfinite(w[m])) {
            logError(comp, "DoStep: state %d = %g is not finite at t = %.17g s.", m,
                     w[m], comp->s.time + *advanced);
            return Error;
        }
    return OK;
}
