/* RigidContact: manipulator (1) against the Kelvin-Voigt wall (2). */
#ifndef CONFIG_H
#define CONFIG_H

#define MODEL_IDENTIFIER_STRING "RigidContact"
#define INSTANTIATION_TOKEN "{5120953b-7d44-4d14-bd7c-325b7507433c}"

#define NX 2  /* continuous states: x, v */
#define NZ 3  /* event indicators: the contact gap x, then the travel limit
                 margins x_limit - x and x_limit + x */
#define NU 1  /* inputs: F_c */

/* typical magnitudes (m, m/s): ME solvers scale absolute tolerances by them */
#define STATE_NOMINALS {1e-2, 1e-1}

typedef enum {
    vr_time = 0,
    vr_x    = 1,   /* manipulator position, m */
    vr_v    = 2,   /* manipulator velocity, m/s */
    vr_F_e  = 3,   /* contact force (2), N */
    vr_F_c  = 4,   /* control force, N (input) */
    vr_M    = 5,
    vr_b    = 6,
    vr_k_e  = 7,
    vr_b_e  = 8,
    vr_x0   = 9,
    vr_v0   = 10,
    vr_der_x = 11,
    vr_der_v = 12,
    vr_x_limit = 13,        /* travel limit, m: |x| reaching it stops the run */
    vr_x_margin_up   = 14,  /* x_limit - x, m (event indicator 1) */
    vr_x_margin_down = 15   /* x_limit + x, m (event indicator 2) */
} ValueReference;

typedef struct {
    double x, v, F_e, F_c;
    double M, b, k_e, b_e, x0, v0;
    double der_x, der_v;
    double x_limit, x_margin_up, x_margin_down;
} ModelData;

#endif
