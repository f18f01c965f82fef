/* The Co-Simulation step of the bagwec FMU (see bagwec_step.h and README.md). */
#include "bagwec_step.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "bagwec_solver.h"

/* the output error test of full_step: tolerance relative to each controlled output's
 * amplitude (envelopes of time constant BW_ENV_TAU s, sampled from the outputs on the full
 * sub-step that reaches each time k BW_ENV_DT + BW_ENV_PHASE; floor: the output's change for
 * a change of BW_ENV_FLOOR in the scaled states) */
#ifndef BW_ETD_RTOL
#define BW_ETD_RTOL 0.015
#endif
#define BW_ENV_TAU 10.0
#define BW_ENV_DT 0.1
/* the sampling times k BW_ENV_DT + BW_ENV_PHASE: the phase 0.1 (sqrt 2 - 1) s keeps them
 * away from the communication points of any usual grid, so that an importer's rounding of
 * the communication points (t_k summed or k dt) cannot move a sample to another sub-step */
#define BW_ENV_PHASE 0.041421356237309505
#define BW_ENV_FLOOR 1e-6

/* the parameters changed since the matrices were made: forget L and the step matrices */
static void follow_epoch(bw_model *m) {
    bw_step_work *w = &m->step;
    int k;
    if (w->epoch == m->epoch) return;
    w->jac_g = -1.0;
    for (k = 0; k < BW_N_ETD_SLOTS; k++) { w->slot[k].h = -1.0; w->slot[k].used = 0; }
    w->epoch = m->epoch;
}

/* L for the conductance g in w->jac; 0 ok */
static int linearise(bw_model *m, double g) {
    bw_step_work *w = &m->step;
    int rc = bw_model_jacobian(m, g, w->jac), k, j;
    if (rc == 0) rc = bw_model_output_jacobian(m, g, w->cy, w->y_eq);
    for (k = 0; rc == 0 && k < BW_N_ERR_OUT; k++) {
        /* the amplitude scale of output k has a floor: its change for a change of
         * BW_ENV_FLOOR in every (order-one, scaled) state */
        double row = 0.0;
        for (j = 0; j < BW_NX; j++) row = fmax(row, fabs(w->cy[j * BW_NEP + k]));
        w->env_floor[k] = BW_ENV_FLOOR * row;
    }
    w->jac_g = rc == 0 ? g : -1.0;
    return rc;
}

/* Relinearise when the effective PTO conductance g moved relatively by more than
 * BW_RELIN_TOL from the conductance g_lin of the linearisation in use, in either direction
 * (|g - g_lin| > tol max(g, g_lin)), unless the change is below BW_RELIN_FLOOR times the
 * nominal conductance (negligible in absolute terms; g = 0 <-> tiny g). */
#ifndef BW_ETD_TOL
#define BW_ETD_TOL 4e-3
#endif
#define BW_ETD_LEVELS 7
/* the stage test of full_step: on a full sub-step that the embedded estimate rejects, the
 * controlled outputs at the two stages (ETD2RK x+ and exponential Euler a, both through the
 * model's output function) must differ by at most BW_STAGE_RTOL of each output's target
 * times its amplitude scale */
#ifndef BW_STAGE_RTOL
#define BW_STAGE_RTOL 0.005
#endif
/* ... and only where the embedded estimate exceeds BW_STAGE_GATE times its tolerance: far
 * from the equilibrium (the stage test on every rejected sub-step doubled the cost of the
 * JONSWAP benchmark, Hs 4 cm, whose larger waves the embedded test rejects with estimates
 * up to ~23 BW_ETD_TOL; at 90 % of A_max the median is ~50 to ~130 BW_ETD_TOL) */
#ifndef BW_STAGE_GATE
#define BW_STAGE_GATE 16.0
#endif
#define BW_RELIN_TOL 0.05
#define BW_RELIN_FLOOR 1e-3
int bw_step_needs_relinearisation(double g, double g_lin, double g_nominal) {
    double d = fabs(g - g_lin);
    if (g_lin < 0.0) return 1;
    return d > BW_RELIN_TOL * fmax(g, g_lin) && d > BW_RELIN_FLOOR * g_nominal;
}

/* the step matrices A1, A2, B0 for step h on L at conductance g (cached, the least
 * recently used slot replaced); NULL if L or the matrix functions are not finite */
static const bw_etd_slot *etd_matrices(bw_model *m, double h, double g) {
    bw_step_work *w = &m->step;
    bw_etd_slot *sl = &w->slot[0];
    int k, q, i, j, n;
    for (k = 0; k < BW_N_ETD_SLOTS; k++) {
        if (w->slot[k].h == h && w->slot[k].g == g) {
            w->slot[k].used = ++w->slot_clock;
            return &w->slot[k];
        }
        if (w->slot[k].used < sl->used) sl = &w->slot[k];
    }
    if (w->jac_g != g && linearise(m, g) != 0) return NULL;
    for (q = 0; q < BW_NX * BW_NX; q++) w->hl[q] = h * w->jac[q];
    if (bagwec_phi_functions(w->hl, BW_NX, w->phi_e, w->phi_1, w->phi_2, w->phi_3,
                             w->phi_work) != 0)
        return NULL;
    memset(sl->a1, 0, sizeof(sl->a1));
    memset(sl->a2, 0, sizeof(sl->a2));
    memset(sl->b0, 0, sizeof(sl->b0));
    for (i = 0; i < BW_NX; i++)
        for (j = 0; j < BW_NX; j++) {
            double b0 = h * w->phi_1[i * BW_NX + j];
            for (n = 0; n < BW_NX; n++)  /* B0 = h phi_1 - h phi_2 e^{hL} */
                b0 -= h * w->phi_2[i * BW_NX + n] * w->phi_e[n * BW_NX + j];
            sl->a1[j * BW_NXP + i] = h * w->phi_1[i * BW_NX + j];
            sl->a2[j * BW_NXP + i] = h * w->phi_2[i * BW_NX + j];
            sl->b0[j * BW_NXP + i] = b0;
        }
    /* error rows: GE = C h (phi_3 - phi_2 / 2)(hL), GL = GE L */
    memset(sl->ge, 0, sizeof(sl->ge));
    memset(sl->gl, 0, sizeof(sl->gl));
    for (q = 0; q < BW_N_ERR_OUT; q++) {
        for (n = 0; n < BW_NX; n++)
            for (j = 0; j < BW_NX; j++)
                sl->ge[j * BW_NEP + q] += w->cy[n * BW_NEP + q] * h
                    * (w->phi_3[n * BW_NX + j] - 0.5 * w->phi_2[n * BW_NX + j]);
        for (n = 0; n < BW_NX; n++)
            for (j = 0; j < BW_NX; j++)
                sl->gl[j * BW_NEP + q] += sl->ge[n * BW_NEP + q] * w->jac[n * BW_NX + j];
    }
    sl->decay = exp(-h / BW_ENV_TAU);
    sl->h = h;
    sl->g = g;
    sl->used = ++w->slot_clock;
    return sl;
}

/* y += M x for a column-stored padded matrix (bw_etd_slot) */
static void col_matvec_add(const double *restrict mat, const double *restrict x,
                           double *restrict y) {
    int i, j;
    for (j = 0; j < BW_NX; j++) {
        const double *restrict col = mat + j * BW_NXP;
        double xj = x[j];
        for (i = 0; i < BW_NXP; i++) y[i] += col[i] * xj;
    }
}

/* y1 += M1 x and y2 += M2 x in one pass over x (two column-stored padded matrices) */
static void col_matvec_add2(const double *restrict m1, const double *restrict m2,
                            const double *restrict x, double *restrict y1,
                            double *restrict y2) {
    int i, j;
    for (j = 0; j < BW_NX; j++) {
        const double *restrict c1 = m1 + j * BW_NXP, *restrict c2 = m2 + j * BW_NXP;
        double xj = x[j];
        for (i = 0; i < BW_NXP; i++) {
            y1[i] += c1[i] * xj;
            y2[i] += c2[i] * xj;
        }
    }
}

/* One ETD2RK step of size h from (t, x) into xn; returns max_i |xn_i - a_i|, a the
 * exponential Euler (ETD1) stage: the embedded estimate of the local error (of ETD1, so an
 * upper bound of ETD2RK's), free (no further products). Infinite if xn is not finite. */
static double etd2_trial(bw_model *m, const bw_etd_slot *mat, double t, const double *x,
                         double h, double *xn) {
    bw_step_work *w = &m->step;
    double err = 0.0;
    int i;
    bw_model_rhs(m, t, x, w->f0);
    memset(w->xa, 0, sizeof(w->xa));
    memcpy(w->xa, x, sizeof(double) * BW_NX);
    memset(w->dx, 0, sizeof(w->dx));
    col_matvec_add2(mat->a1, mat->b0, w->f0, w->xa, w->dx);
    bw_model_rhs(m, t + h, w->xa, w->f1);
    col_matvec_add(mat->a2, w->f1, w->dx);
    for (i = 0; i < BW_NX; i++) {
        double e;
        xn[i] = x[i] + w->dx[i];
        e = fabs(xn[i] - w->xa[i]);
        if (!(fabs(xn[i]) <= DBL_MAX)) return HUGE_VAL;
        if (e > err) err = e;
    }
    return err;
}

/* A step of size h from (t, x) in place, halved (recursively, down to h / 2^BW_ETD_LEVELS)
 * while the embedded estimate exceeds BW_ETD_TOL (states are scaled to order one); 0, -2
 * if the state is not finite at the finest level, -3 if the matrices are not finite. */
static int adaptive_step(bw_model *m, double t, double *x, double h, double g, int level) {
    double xn[BW_NX], err;
    const bw_etd_slot *mat = etd_matrices(m, h, g);
    int rc;
    if (!mat) return -3;
    err = etd2_trial(m, mat, t, x, h, xn);
    if (err > BW_ETD_TOL && level < BW_ETD_LEVELS) {
        if ((rc = adaptive_step(m, t, x, 0.5 * h, g, level + 1)) != 0) return rc;
        return adaptive_step(m, t + 0.5 * h, x, 0.5 * h, g, level + 1);
    }
    if (!(err <= DBL_MAX)) return -2;
    memcpy(x, xn, sizeof(xn));
    return 0;
}

/* ---------------------------------------------------------------- the stiff fallback
 * Far from the equilibrium the local Jacobian J(x) is far stiffer than L (|eigenvalues| up to
 * 2392 rad/s against 829 at the equilibrium, real parts up to +163 1/s; case M 7.87 cm,
 * T 1.4 s, stepping up to 3: fmu/c/README.md "Accuracy at amplitude"), and ETD2RK, exact
 * only for L, integrates the remainder N = f - L x explicitly: its error stays large until
 * h |J(x) - L| is small (fixed sub-steps of 0.1 ms left the tension 9.4 % off there), and
 * the stage test of full_step, splitting the sub-step into up to 128 ETD2RK steps, left it
 * 82.4 % off. Where the embedded estimate of full_step says the motion is far from the
 * equilibrium (on above BW_STIFF_ON times its tolerance, off at or below BW_STIFF_OFF), the
 * sub-step is instead integrated by a linearly implicit method with the Jacobian at the
 * CURRENT state: RODAS3, the Rosenbrock method of Sandu, Verwer, Blom, Spee, Carmichael &
 * Potra (1997, "Benchmarking stiff ODE solvers for atmospheric chemistry problems II:
 * Rosenbrock solvers", Atmos. Environ. 31, 3459-3472), 4 stages, order 3 with an embedded
 * order-2 solution, L-stable and stiffly accurate. In the form without matrix-vector
 * products of Hairer & Wanner (Solving ODEs II, IV.7, (7.25)), W = I / (gamma h) - J(t, x):
 *   W K_i = f(t + alpha_i h, x + sum_{j<i} a_ij K_j) + sum_{j<i} (c_ij / h) K_j
 *           + gamma_i h f_t(t, x),                               i = 1..4
 *   x+ = x + sum_i m_i K_i,   error estimate E = sum_i e_i K_i (x+ minus the order-2 result)
 * gamma = 1/2; a_21 = 0, a_31 = 2, a_32 = 0, a_41 = 2, a_42 = 0, a_43 = 1;
 * c_21 = 4, c_31 = 1, c_32 = -1, c_41 = 1, c_42 = -1, c_43 = -8/3;
 * alpha = (0, 0, 1, 1), gamma_i = (1/2, 3/2, 0, 0), m = (2, 0, 1, 1), e = (0, 0, 0, 1)
 * (the coefficients of that paper's RODAS3, as in the Rosenbrock integrators of the KPP
 * kinetic preprocessor). So x+ = x + 2 K_1 + K_3 + K_4 and E = K_4; stage 2 reuses f(t, x)
 * (a_21 = 0, alpha_2 = 0). Checked before use with a NumPy transcription on a stiff nonlinear
 * non-autonomous test problem against DOP853 at rtol 1e-13: the global error falls by 7.8-8.0
 * per halving of h (order 3); R(z) of y' = lambda y tends to 0 as z -> -inf (L-stable) and
 * R(1) = 1 + 1 + 1/2 + 1/6 (order 3).
 * J(t, x): the forward directional derivatives of the generated C, one per column
 * (bw_model_state_jacobian, exact to rounding). -DBW_ROS_JAC_FD takes one-sided differences
 * of the right-hand side instead (fd_jacobian, 2.6 times cheaper, the same accuracy table),
 * but their rounding noise (~1e-9 of J, varying with the last bits of x) makes runs whose
 * communication points round apart by 1e-12 s differ by 6e-9 relatively at a validity limit
 * (tests/fmu/test_fmi3_limits.py wants 1e-9; the exact Jacobian passes). f_t = (f(t + d, x) - f(t, x)) / d,
 * d = 1e-6 (1 + |t|) s (f_t only enters through gamma_i h f_t). W is factorised here (LU
 * with partial pivoting, below); all buffers are in bw_step_work (no allocation while
 * stepping). Step-size control inside the sub-step: err = max_i |E_i| / BW_ROS_TOL (scaled,
 * order-one states) <= 1; the first try is the whole sub-step (no step-size history: a
 * restored FMU state continues bit for bit); a rejected step shrinks by
 * max(0.2, 0.9 err^-1/3) (the Jacobian is kept, only W is refactorised), an accepted one
 * grows by min(BW_ROS_FAC_MAX, 0.9 err^-1/3). At most BW_ROS_MAX_STEPS tries per sub-step,
 * then an error. Cost of one step: BW_NX forward derivatives (3.4 us each, case M), 3
 * right-hand sides (1.3 us each), one LU (BW_NX^3 / 3 multiply-adds) and 4 triangular
 * solves; a rejected try 2 right-hand sides, the LU and the solves. */
#ifndef BW_ROS_TOL
#define BW_ROS_TOL 1e-4
#endif
#define BW_ROS_FAC_MAX 4.0
#ifndef BW_STIFF_ON
#define BW_STIFF_ON 32.0
#endif
#ifndef BW_STIFF_OFF
#define BW_STIFF_OFF 4.0
#endif
#ifndef BW_ROS_MAX_STEPS
#define BW_ROS_MAX_STEPS 4096
#endif

/* LU factorisation with partial (row) pivoting of the row-major n x n matrix a, in place:
 * P a = L U, L unit lower (below the diagonal), U upper, piv[k] the row swapped into row k
 * at column k. 0, or -1 if a pivot is zero or not finite (W singular: the step is rejected). */
static int lu_factor(double *a, int *piv, int n) {
    int i, j, k, p;
    for (k = 0; k < n; k++) {
        double big = 0.0, inv;
        p = k;
        for (i = k; i < n; i++)
            if (fabs(a[i * n + k]) > big) { big = fabs(a[i * n + k]); p = i; }
        if (!(big > 0.0 && big <= DBL_MAX)) return -1;
        piv[k] = p;
        if (p != k)
            for (j = 0; j < n; j++) {
                double tmp = a[k * n + j];
                a[k * n + j] = a[p * n + j];
                a[p * n + j] = tmp;
            }
        inv = 1.0 / a[k * n + k];
        for (i = k + 1; i < n; i++) {
            double l = a[i * n + k] * inv;
            const double *restrict rk = a + k * n;
            double *restrict ri = a + i * n;
            ri[k] = l;
            if (l != 0.0)
                for (j = k + 1; j < n; j++) ri[j] -= l * rk[j];
        }
    }
    return 0;
}

/* Solve (P^-1 L U) z = b in place (b becomes z), the factors of lu_factor. */
static void lu_solve(const double *lu, const int *piv, int n, double *b) {
    int i, j;
    for (i = 0; i < n; i++)
        if (piv[i] != i) { double tmp = b[i]; b[i] = b[piv[i]]; b[piv[i]] = tmp; }
    for (i = 1; i < n; i++) {
        double s = b[i];
        for (j = 0; j < i; j++) s -= lu[i * n + j] * b[j];
        b[i] = s;
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= lu[i * n + j] * b[j];
        b[i] = s / lu[i * n + i];
    }
}

#ifdef BW_ROS_JAC_FD
/* J = d f / d x at (t, x) by one-sided differences of the right-hand side, f0 = f(t, x):
 * column j = (f(t, x + d e_j) - f0) / d, d = BW_FD_STEP (the states are scaled to order
 * one). BW_NX right-hand sides: 2.6 times cheaper than the BW_NX forward directional
 * derivatives of the generated C (1.3 against 3.4 us each, case M); it differs from them
 * by at most 2.3e-5 of the largest entry along the stiff run of case M at 7.87 cm stepping
 * up to 3 (fmu/c/README.md). 0, or -1 if not finite. */
#ifndef BW_FD_STEP
#define BW_FD_STEP 1e-7
#endif
static int fd_jacobian(bw_model *m, double t, const double *x, const double *f0,
                       double *jac) {
    bw_step_work *w = &m->step;
    int i, j;
    memcpy(w->ros_y, x, sizeof(double) * BW_NX);
    for (j = 0; j < BW_NX; j++) {
        volatile double xj = x[j] + BW_FD_STEP;
        double d = xj - x[j];  /* the step as represented */
        w->ros_y[j] = xj;
        bw_model_rhs(m, t, w->ros_y, w->ros_f);
        w->ros_y[j] = x[j];
        for (i = 0; i < BW_NX; i++) jac[i * BW_NX + j] = (w->ros_f[i] - f0[i]) / d;
    }
    return bw_all_finite(jac, (size_t)BW_NX * BW_NX) ? 0 : -1;
}
#endif

/* One RODAS3 step of size h from (t, x) into xn, J = w->ros_jac at (t, x), f(t, x) in
 * w->ros_f0 and f_t in w->ros_ft; returns max_i |E_i| / BW_ROS_TOL (infinite if W is
 * singular or a stage not finite). */
static double ros_trial(bw_model *m, double t, const double *x, double h, double *xn) {
    bw_step_work *w = &m->step;
    double (*k)[BW_NX] = w->ros_k, d = 1.0 / (0.5 * h), err = 0.0;
    int i, q;
    for (q = 0; q < BW_NX * BW_NX; q++) w->ros_lu[q] = -w->ros_jac[q];
    for (i = 0; i < BW_NX; i++) w->ros_lu[i * BW_NX + i] += d;
    if (lu_factor(w->ros_lu, w->ros_piv, BW_NX) != 0) return HUGE_VAL;
    /* stage 1: W K1 = f(t, x) + h/2 f_t */
    for (i = 0; i < BW_NX; i++) k[0][i] = w->ros_f0[i] + 0.5 * h * w->ros_ft[i];
    lu_solve(w->ros_lu, w->ros_piv, BW_NX, k[0]);
    /* stage 2: W K2 = f(t, x) + 4 K1 / h + 3h/2 f_t */
    for (i = 0; i < BW_NX; i++)
        k[1][i] = w->ros_f0[i] + 4.0 * k[0][i] / h + 1.5 * h * w->ros_ft[i];
    lu_solve(w->ros_lu, w->ros_piv, BW_NX, k[1]);
    /* stage 3: W K3 = f(t + h, x + 2 K1) + (K1 - K2) / h */
    for (i = 0; i < BW_NX; i++) w->ros_y[i] = x[i] + 2.0 * k[0][i];
    bw_model_rhs(m, t + h, w->ros_y, w->ros_f);
    for (i = 0; i < BW_NX; i++) k[2][i] = w->ros_f[i] + (k[0][i] - k[1][i]) / h;
    lu_solve(w->ros_lu, w->ros_piv, BW_NX, k[2]);
    /* stage 4: W K4 = f(t + h, x + 2 K1 + K3) + (K1 - K2 - 8/3 K3) / h */
    for (i = 0; i < BW_NX; i++) w->ros_y[i] = x[i] + 2.0 * k[0][i] + k[2][i];
    bw_model_rhs(m, t + h, w->ros_y, w->ros_f);
    for (i = 0; i < BW_NX; i++)
        k[3][i] = w->ros_f[i] + (k[0][i] - k[1][i] - (8.0 / 3.0) * k[2][i]) / h;
    lu_solve(w->ros_lu, w->ros_piv, BW_NX, k[3]);
    /* x+ = x + 2 K1 + K3 + K4, E = K4 */
    for (i = 0; i < BW_NX; i++) {
        xn[i] = w->ros_y[i] + k[3][i];
        if (!(fabs(xn[i]) <= DBL_MAX)) return HUGE_VAL;
        err = fmax(err, fabs(k[3][i]));
    }
    return err / BW_ROS_TOL;
}

/* The interval [t, t + H] from x in place by RODAS3 steps under the error control above; 0,
 * -4 after BW_ROS_MAX_STEPS steps, -2 if the state is not finite where the step cannot
 * shrink further. */
static int ros_interval(bw_model *m, double t, double *x, double H) {
    bw_step_work *w = &m->step;
    double tau = 0.0, hr = H, xn[BW_NX];
    int count = 0, i;
    while (tau < H) {
        double tn = t + tau, dt = 1e-6 * (1.0 + fabs(tn)), err;
        int last;
        bw_model_rhs(m, tn + dt, x, w->ros_ft);
        bw_model_rhs(m, tn, x, w->ros_f0);
#ifndef BW_ROS_JAC_FD
        if (bw_model_state_jacobian(m, tn, x, w->ros_jac) != 0) return -2;
#else
        if (fd_jacobian(m, tn, x, w->ros_f0, w->ros_jac) != 0) return -2;
#endif
        for (i = 0; i < BW_NX; i++) w->ros_ft[i] = (w->ros_ft[i] - w->ros_f0[i]) / dt;
        for (;;) {
            last = tau + hr >= H * (1.0 - 1e-12);
            if (last) hr = H - tau;
            if (++count > BW_ROS_MAX_STEPS) return -4;
            err = ros_trial(m, tn, x, hr, xn);
            if (err <= 1.0) break;
            if (hr < 1e-12 * H) return -2;
            hr *= err <= DBL_MAX ? fmax(0.2, 0.9 * pow(err, -1.0 / 3.0)) : 0.2;
        }
        memcpy(x, xn, sizeof(xn));
        tau = last ? H : tau + hr;
        hr *= fmin(BW_ROS_FAC_MAX, err > 0.0 ? 0.9 * pow(err, -1.0 / 3.0) : BW_ROS_FAC_MAX);
    }
    return 0;
}

/* One full sub-step of size h from (t, x) in place. Two error tests on the ETD2RK trial:
 * (1) the embedded ETD1 estimate max |x+ - a| > BW_ETD_TOL (absolute, scaled states): the
 * nonlinearity is strong, the step is halved (adaptive_step); (2) ETD2RK's own local error
 * in the controlled outputs y = C x (z_float, z_bottom, p1, p2, tension), relative to each
 * output's amplitude: the quadratic through N at t - h (the history of the previous full
 * sub-step), t and t + h instead of ETD2RK's straight line adds
 *   e = h (phi_3 - phi_2 / 2)(hL) D2,  D2 = N(t+h, a) - 2 N(t, x) + N(t-h, x-),
 * so e_y = C e = GE (f1 - 2 f0 + f-) - GL (a - 2 x + x-) (N = f - L x). With
 * r = max_k |e_y,k| / (BW_ETD_RTOL max(env_k, floor_k)) > 1 the step is done as 2^k
 * sub-steps, 4^k >= r (the global error of ETD2RK falls as h^2), each again under test (1).
 * env_k: the amplitude, half the sum of the envelopes of the excursions of y_k(t, x) above
 * and below y_k at the equilibrium (each decaying with BW_ENV_TAU; half the range for a
 * lopsided output such as the tension, where the larger excursion overstated it), sampled
 * at the start of the full sub-step that reaches each time k BW_ENV_DT + BW_ENV_PHASE. Cost:
 * 2 BW_NX x BW_NEP products (vectorised over the outputs), ~1/8 of the step's three
 * matrix-vector products, and one output evaluation per BW_ENV_DT. (3) the stage test
 * (below). (4) Far from the equilibrium (the switch s->stiff_on, set where (1) exceeds
 * BW_STIFF_ON times its tolerance and cleared where it is at or below BW_STIFF_OFF times it)
 * the sub-step goes to the stiff fallback ros_interval instead of (1)-(3). */
static int full_step(bw_model *m, double t, double *x, double h, double g) {
    bw_step_work *w = &m->step;
    bw_snapshot *s = &m->s;
    double xn[BW_NX], err, ratio = 0.0, e[BW_NEP], y[BW_NEP];
    const bw_etd_slot *mat = etd_matrices(m, h, g);
    int k, i, levels = 0, rc, hist;
    if (!mat) return -3;
    err = etd2_trial(m, mat, t, x, h, xn);
    hist = s->hist_ok && fabs(s->hist_h - h) <= 1e-9 * h && s->hist_g == g
           && fabs(s->hist_t + h - t) <= 1e-9 * (1.0 + fabs(t)) && err <= DBL_MAX;
    memset(e, 0, sizeof(e));
    for (i = 0; i < BW_NX; i++) {
        const double *restrict ge = mat->ge + i * BW_NEP, *restrict gl = mat->gl + i * BW_NEP;
        double d2f = w->f1[i] - 2.0 * w->f0[i] + s->hist_f[i];
        double d2x = w->xa[i] - 2.0 * x[i] + s->hist_x[i];
        for (k = 0; k < BW_NEP; k++) e[k] += ge[k] * d2f - gl[k] * d2x;
    }
    /* the envelopes' sample: the outputs themselves (not C (x - x0): the equilibrium
     * Jacobian put p1's amplitude at 91 Pa against the actual 12 Pa in case U, T 1.0 s,
     * 1 cm), once per BW_ENV_DT (an output evaluation costs about half a sub-step) */
    memset(y, 0, sizeof(y));
    if (floor((t + h - BW_ENV_PHASE) / BW_ENV_DT) > floor((t - BW_ENV_PHASE) / BW_ENV_DT)) {
        bw_model_err_outputs(m, t, x, y);
        for (k = 0; k < BW_N_ERR_OUT; k++) y[k] -= w->y_eq[k];
    }
    for (k = 0; k < BW_N_ERR_OUT; k++) {
        s->env_hi[k] = fmax(y[k], s->env_hi[k] * mat->decay);
        s->env_lo[k] = fmax(-y[k], s->env_lo[k] * mat->decay);
        if (hist)
            ratio = fmax(ratio, fabs(e[k]) / (BW_ETD_RTOL * bw_err_out_target[k]
                                              * fmax(0.5 * (s->env_hi[k] + s->env_lo[k]),
                                                     w->env_floor[k])));
    }
    while (levels < BW_ETD_LEVELS && ldexp(1.0, 2 * levels) < ratio) levels++;
    /* (4) the stiff fallback (ros_interval): switched on by a sub-step whose embedded
     * estimate exceeds BW_STIFF_ON times its tolerance, off again at the first one at or
     * below BW_STIFF_OFF times it (the switch is part of the FMU state). On above 4 times
     * the tolerance without the hysteresis, the JONSWAP benchmark's sea (Hs 4 cm) reached it
     * on 675 sub-steps of its first 1200 s (+37 % CPU time); on above 16, on 66 sub-steps
     * of the 3 hours (the sum unchanged, but the worst fmi2DoStep 3.7 ms of CPU time against
     * 0.63 ms); on above 32, on none, while case M at 7.87 cm (nominal, stepping up to 3,
     * latching) exceeds it in every period (fmu/c/README.md). */
    if (err > BW_STIFF_ON * BW_ETD_TOL) s->stiff_on = 1;
    else if (err <= BW_STIFF_OFF * BW_ETD_TOL) s->stiff_on = 0;
    if (!s->stiff_on && hist && err > BW_STAGE_GATE * BW_ETD_TOL && err <= DBL_MAX) {
        /* (3) the stage test: far from the equilibrium the motion stiffens (|eigenvalues|
         * of J(x) up to 2.9 times those of L, real parts up to +300 1/s: case M 7.87 cm,
         * T 1.4 s, fmu/c/README.md "Not met") and the outputs, the tension first, become
         * far more sensitive to the state than C says; (1) and (2) then accept steps whose
         * tension is several % off. The outputs themselves at the two stages,
         * y(t+h, x+) - y(t+h, a), see it; r2 = max_k |that| / (BW_STAGE_RTOL target_k
         * max(env_k, floor_k)), 4^k >= r2 sub-steps. Only on sub-steps (1) rejects
         * by more than BW_STAGE_GATE times its tolerance (the large waves near A_max), two
         * output evaluations each. */
        double y1[BW_NEP], y0[BW_NEP], r2 = 0.0;
        memset(y1, 0, sizeof(y1));
        memset(y0, 0, sizeof(y0));
        bw_model_err_outputs(m, t + h, xn, y1);
        bw_model_err_outputs(m, t + h, w->xa, y0);
        for (k = 0; k < BW_N_ERR_OUT; k++)
            r2 = fmax(r2, fabs(y1[k] - y0[k]) / (BW_STAGE_RTOL * bw_err_out_target[k]
                                                 * fmax(0.5 * (s->env_hi[k] + s->env_lo[k]),
                                                        w->env_floor[k])));
        while (levels < BW_ETD_LEVELS && ldexp(1.0, 2 * levels) < r2) levels++;
    }
    memcpy(s->hist_x, x, sizeof(s->hist_x));
    memcpy(s->hist_f, w->f0, sizeof(s->hist_f));
    s->hist_t = t;
    s->hist_h = h;
    s->hist_g = g;
    s->hist_ok = 1;
    if (s->stiff_on) return ros_interval(m, t, x, h);
    if (levels == 0 && err > BW_ETD_TOL) levels = 1;
    if (levels == 0) {
        if (!(err <= DBL_MAX)) return -2;
        memcpy(x, xn, sizeof(xn));
        return 0;
    }
    {
        double hs = ldexp(h, -levels);
        long n = 1L << levels, j;
        for (j = 0; j < n; j++)
            if ((rc = adaptive_step(m, t + (double)j * hs, x, hs, g, levels)) != 0) return rc;
    }
    return 0;
}

bw_status bw_step_prepare(bw_model *m) {
    int k;
    follow_epoch(m);
    m->s.g_lin = bw_model_pto_conductance(m);
    for (k = BW_ETD_LEVELS; k >= 0; k--)  /* step_size first in the LRU order: kept longest */
        if (!etd_matrices(m, ldexp(bw_model_max_step(m), -k), m->s.g_lin))
            return bw_model_error(m, "fmi*ExitInitializationMode: Jacobian at the equilibrium "
                                  "or matrix exponential of h L not finite");
    return BW_OK;
}

bw_status bw_do_step(bw_model *m, double t, double H, const char *fn) {
    bw_snapshot saved;
    double h_max = bw_model_max_step(m), h, g, g_nominal = bw_model_nominal_pto_conductance(m);
    long n, i;
    int lim;
    double n_real;
    if (m->s.terminated) return bw_model_error(m, "%s: simulation was terminated", fn);
    if (!(fabs(t) <= DBL_MAX))
        return bw_model_error(m, "%s: currentCommunicationPoint %g is not finite", fn, t);
    if (!(H > 0.0 && H <= DBL_MAX))
        return bw_model_error(m, "%s: communicationStepSize %g must be finite and > 0", fn, H);
    if (fabs(t - m->s.time) > 1e-9 * (1.0 + fabs(t)))
        return bw_model_error(m, "%s: currentCommunicationPoint %.12g differs from the FMU "
                              "time %.12g", fn, t, m->s.time);
    if (m->stop_defined && t + H > m->stop_time + 1e-9 * (1.0 + fabs(m->stop_time)))
        return bw_model_error(m, "%s: step to %.12g s goes beyond the stop time %.12g s of the "
                              "experiment", fn, t + H, m->stop_time);
    n_real = ceil(H / h_max - 1e-9);
    if (!(n_real <= BW_MAX_SUBSTEPS))
        return bw_model_error(m, "%s: communicationStepSize %g s needs %.3g sub-steps of at "
                              "most step_size = %g s: more than the %.0f allowed in one call",
                              fn, H, n_real, h_max, BW_MAX_SUBSTEPS);
    follow_epoch(m);
    saved = m->s;  /* a failed step is undone whole: state, history, envelopes, L's g */
    /* linearisation: kept while the effective conductance stays within a relative
     * BW_RELIN_TOL of the one of L (the difference is treated explicitly in N) */
    g = bw_model_pto_conductance(m);
    if (bw_step_needs_relinearisation(g, m->s.g_lin, g_nominal)) m->s.g_lin = g;
    n = (long)n_real;
    if (n < 1) n = 1;
    /* the sub-step is rounded to a multiple of 2^-32 step_size: communication steps computed
     * by an importer as differences of times (t_{k+1} - t_k) vary in their last bits, and
     * every distinct h would otherwise make new step matrices (~15 ms in the step) once the
     * cache of BW_N_ETD_SLOTS is full. The sub-steps then sum to H within n 2^-33 step_size
     * (the time after the step is t + H). */
    h = ldexp(nearbyint(ldexp(H / (double)n / h_max, 32)), -32) * h_max;
    /* the validity limits are checked after every internal step, not only at the end of
     * the communication step: a limit left and re-entered inside a long communication step
     * must still stop the run. A failed communication step is undone whole (the snapshot:
     * the state, the step's history and output envelopes and the time go back to t, the
     * last successful time of FMI 2; the FMI 3 front-end then locates the last valid
     * internal step itself from there, see bagwec_fmi3.c locate_limit: restoring the state
     * alone left the history and envelopes as the failed attempt had moved them, and the
     * error tests that read them took other sub-steps than a run stepping by one internal
     * step, 1.4e-6 apart at the limit with the gated stage test). */
    for (i = 0; i < n; i++) {
        double t_i = t + (double)i * h, t_next = (i + 1 == n) ? t + H : t_i + h;
        int rc = full_step(m, t_i, m->s.x, h, m->s.g_lin);
        if (rc == -3) {
            m->s = saved;
            return bw_model_error(m, "%s: Jacobian at the equilibrium or matrix exponential "
                                  "of h L not finite", fn);
        }
        if (rc == -4) {
            m->s = saved;
            return bw_model_error(m, "%s: the stiff fallback needed more than %d tries in "
                                  "[%.9g, %.9g] s", fn, BW_ROS_MAX_STEPS, t_i, t_next);
        }
        if (rc != 0) {
            m->s = saved;
            m->s.terminated = 1;
            m->s.last_time = t;
            bw_model_log(m, BW_WARNING, "logLimits", "integration failed (non-finite state) "
                         "in [%.9g, %.9g] s: the state left the model's domain", t_i, t_next);
            return BW_DISCARD;
        }
        lim = bw_model_violated_limit(m, t_next, m->s.x);
        if (lim >= 0) {
            m->s = saved;
            m->s.terminated = 1;
            m->s.last_time = t;
            bw_model_log(m, BW_WARNING, "logLimits", "validity limit %s left in [%.9g, %.9g] "
                         "s: simulation terminated at %.9g s", bw_model_limit_name(lim), t_i,
                         t_next, t);
            return BW_DISCARD;
        }
    }
    m->s.time = t + H;
    m->s.last_time = m->s.time;
    return BW_OK;
}
