/* CompliantContact: manipulator with a compliant wrist (15), tip against the
   Kelvin-Voigt wall (2). */
#ifndef CONFIG_H
#define CONFIG_H

#define MODEL_IDENTIFIER_STRING "CompliantContact"
#define INSTANTIATION_TOKEN "{304af42a-6b60-4ac8-b317-a3906e8fbab5}"

#define NX 4  /* continuous states: x, v, x_t, v_t */
#define NZ 3  /* event indicators: the contact gap x_t, then the travel limit
                 margins x_limit - x and x_limit + x (arm position x) */
#define NU 1  /* inputs: F_c */

/* typical magnitudes (m, m/s): ME solvers scale absolute tolerances by them */
#define STATE_NOMINALS {1e-2, 1e-1, 1e-2, 1e-1}

/* vr 1..10 coincide with RigidContact, so a master can address both alike */
typedef enum {
    vr_time  = 0,
    vr_x     = 1,   /* manipulator position, m */
    vr_v     = 2,   /* manipulator velocity, m/s */
    vr_F_e   = 3,   /* contact force on the tip (2), N */
    vr_F_c   = 4,   /* control force, N (input) */
    vr_M     = 5,
    vr_b     = 6,
    vr_k_e   = 7,
    vr_b_e   = 8,
    vr_x0    = 9,
    vr_v0    = 10,
    vr_x_t   = 11,  /* tip position, m */
    vr_v_t   = 12,  /* tip velocity, m/s */
    vr_F_t   = 13,  /* wrist force (15c), N */
    vr_M_t   = 14,
    vr_k_t   = 15,
    vr_b_t   = 16,
    vr_x_t0  = 17,
    vr_v_t0  = 18,
    vr_der_x   = 19,
    vr_der_v   = 20,
    vr_der_x_t = 21,
    vr_der_v_t = 22,
    vr_x_limit = 23,        /* travel limit, m: |x| reaching it stops the run */
    vr_x_margin_up   = 24,  /* x_limit - x, m (event indicator 1) */
    vr_x_margin_down = 25   /* x_limit + x, m (event indicator 2) */
} ValueReference;

typedef struct {
    double x, v, F_e, F_c;
    double M, b, k_e, b_e, x0, v0;
    double x_t, v_t, F_t;
    double M_t, k_t, b_t, x_t0, v_t0;
    double der_x, der_v, der_x_t, der_v_t;
    double x_limit, x_margin_up, x_margin_down;
} ModelData;

#endif
