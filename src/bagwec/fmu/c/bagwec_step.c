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
 * matrix-vector products, and one output evaluation per BW_ENV_DT. */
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
    if (hist && err > BW_STAGE_GATE * BW_ETD_TOL && err <= DBL_MAX) {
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
