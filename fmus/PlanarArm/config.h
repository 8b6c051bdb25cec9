/* PlanarArm: a 2-link planar arm against the Kelvin-Voigt wall (2) along one
   Cartesian direction of its plane. */
#ifndef CONFIG_H
#define CONFIG_H

#define MODEL_IDENTIFIER_STRING "PlanarArm"
#define INSTANTIATION_TOKEN "{9d3c1f0e-5a47-4c8e-9e2b-6f1d2a7c8b41}"

/* continuous states: the end effector in the wall frame, x_n, x_tan, v_n,
   v_tan (the joint angles follow by inverse kinematics on the elbow branch
   of q2_0): the contact gap x_n is then a state, as the shared code wants */
#define NX 4
#define NZ 3  /* event indicators: the contact gap x_n, then the travel limit
                 margins x_limit - x_n and x_limit + x_n */
#define NU 2  /* inputs: tau1, tau2 */

/* typical magnitudes (m, m, m/s, m/s): ME solvers and the CS integrator's
   error norm scale absolute tolerances by them */
#define STATE_NOMINALS {1e-2, 1e-1, 1e-1, 1e-1}

typedef enum {
    vr_time = 0,
    vr_x_n = 1,      /* end effector along the wall normal, m (gap; contact for > 0) */
    vr_v_n = 2,
    vr_x_tan = 3,    /* along the wall tangent, m */
    vr_v_tan = 4,
    vr_F_e = 5,      /* contact force (2), N */
    vr_q1 = 6, vr_q2 = 7, vr_dq1 = 8, vr_dq2 = 9,
    vr_tau1 = 10, vr_tau2 = 11,   /* joint torques, N m (inputs) */
    vr_m1 = 12, vr_m2 = 13, vr_l1 = 14, vr_l2 = 15, vr_lc1 = 16, vr_lc2 = 17,
    vr_I1 = 18, vr_I2 = 19, vr_b1 = 20, vr_b2 = 21, vr_g = 22,
    vr_k_e = 23, vr_b_e = 24, vr_theta_n = 25, vr_d_w = 26,
    vr_q1_0 = 27, vr_q2_0 = 28, vr_dq1_0 = 29, vr_dq2_0 = 30,
    vr_x_limit = 31,   /* travel limit on |x_n|, m */
    vr_tol = 32,       /* relative tolerance of the CS integrator */
    vr_der_x_n = 33, vr_der_x_tan = 34, vr_der_v_n = 35, vr_der_v_tan = 36,
    vr_x_margin_up = 37, vr_x_margin_down = 38,
    vr_Lambda_n = 39   /* operational-space inertia along the normal, kg */
} ValueReference;

typedef struct {
    double x_n, v_n, x_tan, v_tan, F_e, q1, q2, dq1, dq2, tau1, tau2;
    double m1, m2, l1, l2, lc1, lc2, I1, I2, b1, b2, g;
    double k_e, b_e, theta_n, d_w;
    double q1_0, q2_0, dq1_0, dq2_0;
    double x_limit, tol;
    double der_x_n, der_x_tan, der_v_n, der_v_tan;
    double x_margin_up, x_margin_down, Lambda_n;
    double h_int;   /* not a variable: the CS integrator's next step size, s
                       (part of the FMU state, so a restored state repeats) */
} ModelData;

#endif
