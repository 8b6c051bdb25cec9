/* contact_locate.h -- a contact make or break located inside an accepted step.
 *
 * Shared by the arm FMUs' integrators (fmus/PlanarArm/integrator.c and the
 * Panda's src/fmu_switch/_native/panda_fmu.c), both on the Dormand-Prince 5(4)
 * pair of dopri5.h.  What differs between them comes in a ContactCrossing:
 * the step (the state tau into the step), the signed distance beyond the
 * boundary, the "crossed" test, the gap and its rate, the state size.
 *
 * An accepted step whose end lies on the other side of the boundary, or whose
 * cubic Hermite interpolant of the gap (its values and rates at both ends)
 * has an extremum beyond it, is a graze the end points miss: it is cut back.
 * The crossing time is found by Illinois regula falsi on tau -> beyond(one
 * step of length tau): on a convex or concave stretch plain regula falsi
 * keeps moving the same end and converges only linearly; halving the value
 * at the end kept twice (Illinois) restores superlinear convergence.  The
 * bracket's crossed end is returned, so the state always lies on the side of
 * its new mode.
 */
#ifndef FMU_SWITCH_CONTACT_LOCATE_H
#define FMU_SWITCH_CONTACT_LOCATE_H

#include <math.h>
#include <string.h>

#define CONTACT_MAX_ITER 200

typedef struct {
    const void *ctx;      /* the FMU's: model, mode, the step's start, inputs, k1 */
    int nx;               /* the state size */
    int rising;           /* 1: crossed as the gap rises through 0 (free), 0: as it falls */
    /* z: the state tau into the step (one step of length tau) */
    void (*step)(const void *ctx, double tau, double *z);
    /* signed distance, > 0 on the crossed side */
    double (*beyond)(const void *ctx, const double *z);
    /* the side of the boundary (its own test, so that 0 belongs to one side) */
    int (*crossed)(const void *ctx, const double *z);
    /* the gap and its rate at z (for the grazing check; NULL: none) */
    void (*gap)(const void *ctx, const double *z, double *g, double *rate);
} ContactCrossing;

/* The smallest tau in (a, b] (to tol) at which the step from z has crossed,
   given that it has not at a and has at b; zb: the state there; zt: scratch
   of nx doubles. */
static double contactLocate(const ContactCrossing *c, const double *z, double a, double b,
                            double tol, double *zb, double *zt)
{
    double fa = c->beyond(c->ctx, z), fb;
    int side = 0, it;
    if (a > 0.0) {
        c->step(c->ctx, a, zt);
        fa = c->beyond(c->ctx, zt);
    }
    c->step(c->ctx, b, zb);
    fb = c->beyond(c->ctx, zb);
    for (it = 0; it < CONTACT_MAX_ITER && b - a > tol; it++) {
        double tau = (fb - fa) > 0.0 ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b), ft;
        if (!(tau > a && tau < b)) tau = 0.5 * (a + b);
        c->step(c->ctx, tau, zt);
        ft = c->beyond(c->ctx, zt);
        if (c->crossed(c->ctx, zt)) {
            b = tau;
            fb = ft;
            memcpy(zb, zt, (size_t)c->nx * sizeof(double));
            if (side == 1) fa *= 0.5;     /* Illinois */
            side = 1;
        } else {
            a = tau;
            fa = ft;
            if (side == -1) fb *= 0.5;
            side = -1;
        }
    }
    return b;
}

/* An extremum of the gap inside a step of h (cubic Hermite through gap g and
   rate r at both ends) that lies beyond the boundary: its time, or -1. */
static double contactGraze(int rising, double g0, double r0, double g1, double r1, double h)
{
    const double s0 = r0 * h, s1 = r1 * h;
    double c1, c2, c3, disc, best = -1.0, ext = 0.0;
    int k;
    if (rising ? !(s0 > 0.0 && s1 < 0.0) : !(s0 < 0.0 && s1 > 0.0)) return -1.0;
    /* p(x) = g0 + c1 x + c2 x^2 + c3 x^3 on x in [0, 1] */
    c1 = s0;
    c2 = 3.0 * (g1 - g0) - 2.0 * s0 - s1;
    c3 = 2.0 * (g0 - g1) + s0 + s1;
    disc = c2 * c2 - 3.0 * c1 * c3;
    if (disc < 0.0) return -1.0;
    for (k = -1; k <= 1; k += 2) {
        const double x = fabs(c3) > 1e-300 ? (-c2 + k * sqrt(disc)) / (3.0 * c3) : -c1 / (2.0 * c2);
        if (x > 0.0 && x < 1.0) {
            const double p = g0 + x * (c1 + x * (c2 + x * c3));
            if (best < 0.0 || (rising ? p > ext : p < ext)) { best = x; ext = p; }
        }
    }
    if (best < 0.0) return -1.0;
    return (rising ? ext : -ext) > 0.0 ? best * h : -1.0;
}

/* After an accepted step of h from z to zn: the crossed end of a bracket
   (0, tau] of a contact change inside it -- h when zn has crossed, a graze's
   time when the state there has -- or -1 for none; zt: scratch of nx. */
static double contactInStep(const ContactCrossing *c, const double *z, const double *zn,
                            double h, double *zt)
{
    double g0, r0, g1, r1, tg;
    if (c->crossed(c->ctx, zn)) return h;
    if (c->gap == NULL) return -1.0;
    c->gap(c->ctx, z, &g0, &r0);
    c->gap(c->ctx, zn, &g1, &r1);
    tg = contactGraze(c->rising, g0, r0, g1, r1, h);
    if (!(tg > 0.0)) return -1.0;
    c->step(c->ctx, tg, zt);
    return c->crossed(c->ctx, zt) ? tg : -1.0;
}

#endif
