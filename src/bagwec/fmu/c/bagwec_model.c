/* The bagwec device model behind both FMI interfaces (see bagwec_model.h, README.md). */
#include "bagwec_model.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define PI_D 3.141592653589793

/* ---------------------------------------------------------------- logging */
static void vlog(bw_model *m, bw_status status, const char *category, const char *fmt,
                 va_list ap) {
    char buf[512];
    if (!m->log) return;
    if (status == BW_OK && !m->logging) return;
    vsnprintf(buf, sizeof(buf), fmt, ap);
    m->log(m->log_env, status, category, buf);
}

void bw_model_log(bw_model *m, bw_status status, const char *category, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(m, status, category, fmt, ap);
    va_end(ap);
}

bw_status bw_model_error(bw_model *m, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(m, BW_ERROR, "logStatusError", fmt, ap);
    va_end(ap);
    return BW_ERROR;
}

/* ---------------------------------------------------------------- model calls */
static void call_ode(bw_model *m, double t, const double *x, double *xdot) {
    m->arg[0] = &t; m->arg[1] = x; m->arg[2] = m->u; m->arg[3] = m->p;
    m->res[0] = xdot;
    bag_ode(m->arg, m->res, m->iw, m->w, 0);
}

static void call_outputs(bw_model *m, double t, const double *x) {
    m->arg[0] = &t; m->arg[1] = x; m->arg[2] = m->u; m->arg[3] = m->p;
    m->res[0] = m->y;
    bag_outputs(m->arg, m->res, m->iw, m->w, 0);
}

static void call_limits(bw_model *m, double t, const double *x) {
    m->arg[0] = &t; m->arg[1] = x; m->arg[2] = m->u; m->arg[3] = m->p;
    m->res[0] = m->g;
    bag_limits(m->arg, m->res, m->iw, m->w, 0);
}

/* model parameter vector from the FMU parameters and the PTO control input */
static void make_parameters(bw_model *m) {
    int i;
    double omega = 2.0 * PI_D / m->par[BW_P_WAVE_PERIOD];
    memcpy(m->p, bw_p_default, sizeof(m->p));
    m->p[BW_IP_PTO] = m->par[BW_P_PTO_CONDUCTANCE] * m->s.pto_control;
    m->p[BW_IP_RAMP] = m->par[BW_P_RAMP_TIME];
    m->p[BW_IP_OMEGA] = omega;
    m->p[BW_IP_AMPLITUDE] = m->wave_mode == 0 ? m->par[BW_P_WAVE_AMPLITUDE] : 0.0;
    for (i = 0; i < BW_NEXC; i++) {
        double re = 0.0, im = 0.0;
        if (m->wave_mode == 0) {
            re = bagwec_interp(omega, bw_omega_db, bw_x_re + i, BW_NW, BW_NEXC);
            im = bagwec_interp(omega, bw_omega_db, bw_x_im + i, BW_NW, BW_NEXC);
        }
        m->p[BW_IP_EXC + i] = re;
        m->p[BW_IP_EXC + BW_NEXC + i] = im;
    }
}

/* knot interval of t in the JONSWAP grid (as bagwec_sea_input) */
static long knot_of(const bw_model *m, double t) {
    long n;
    if (m->wave_mode != 1 || !m->sea_ok) return 0;
    n = (long)floor(t / m->sea.dt);
    return n < 0 ? 0 : n;
}

/* input vector u(t) (quintic excitation coefficients in local time, see bagwec.timedomain.model): the
 * sea's on the knot interval of t plus the external forces mapped to the model's
 * excitation components. Piecewise constant in t: rebuilt only when the knot interval or
 * an input changed (u_valid). */
static void make_input(bw_model *m, double t) {
    double eta;
    long n = knot_of(m, t);
    int i, b;
    if (m->u_valid && n == m->u_knot) return;
    memset(m->u, 0, sizeof(m->u));
    if (m->wave_mode == 1 && m->sea_ok) bagwec_sea_input(&m->sea, t, m->u, &eta);
    for (i = 0; i < BW_NEXC; i++) {
        double s = 0.0;
        for (b = 0; b < BW_NBASIS; b++) s += bw_basis_map[i * BW_NBASIS + b] * m->s.exc_in[b];
        m->u[i] += s;
    }
    m->u_knot = n;
    m->u_valid = 1;
}

/* incident wave elevation eta(t) at the device axis [m] */
static double elevation(bw_model *m, double t) {
    if (m->wave_mode == 1 && m->sea_ok) {
        double u[BW_NU], eta;
        bagwec_sea_input(&m->sea, t, u, &eta);
        return eta;
    }
    if (m->wave_mode == 0) {
        double tr = m->par[BW_P_RAMP_TIME], r;
        double xr = t / (tr > 1e-9 ? tr : 1e-9);
        r = t <= 0 ? 0.0 : 0.5 * (1.0 - cos(PI_D * (xr < 1.0 ? xr : 1.0)));
        return r * m->par[BW_P_WAVE_AMPLITUDE] * cos(2.0 * PI_D / m->par[BW_P_WAVE_PERIOD] * t);
    }
    return 0.0;
}

void bw_model_rhs(bw_model *m, double t, const double *x, double *xdot) {
    make_input(m, t);
    call_ode(m, t, x, xdot);
}

int bw_all_finite(const double *v, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) if (!(fabs(v[i]) <= DBL_MAX)) return 0;
    return 1;
}

int bw_model_jacobian(bw_model *m, double g, double *jac) {
    static const double zero_u[BW_NU] = {0}, zero_p[BW_NP] = {0};
    double dx[BW_NX], col[BW_NX], t = 0.0, g_now = m->p[BW_IP_PTO];
    int i, j;
    m->p[BW_IP_PTO] = g;
    memset(dx, 0, sizeof(dx));
    for (j = 0; j < BW_NX; j++) {
        dx[j] = 1.0;
        m->arg[0] = &t; m->arg[1] = bw_x0; m->arg[2] = zero_u; m->arg[3] = m->p;
        m->arg[4] = dx; m->arg[5] = zero_u; m->arg[6] = zero_p;
        m->res[0] = col;
        bag_ode_fwd(m->arg, m->res, m->iw, m->w, 0);
        for (i = 0; i < BW_NX; i++) jac[i * BW_NX + j] = col[i];
        dx[j] = 0.0;
    }
    m->p[BW_IP_PTO] = g_now;
    return bw_all_finite(jac, (size_t)BW_NX * BW_NX) ? 0 : -1;
}

int bw_model_state_jacobian(bw_model *m, double t, const double *x, double *jac) {
    static const double zero_u[BW_NU] = {0}, zero_p[BW_NP] = {0};
    double dx[BW_NX], col[BW_NX];
    int i, j;
    make_input(m, t);
    memset(dx, 0, sizeof(dx));
    for (j = 0; j < BW_NX; j++) {
        dx[j] = 1.0;
        m->arg[0] = &t; m->arg[1] = x; m->arg[2] = m->u; m->arg[3] = m->p;
        m->arg[4] = dx; m->arg[5] = zero_u; m->arg[6] = zero_p;
        m->res[0] = col;
        bag_ode_fwd(m->arg, m->res, m->iw, m->w, 0);
        for (i = 0; i < BW_NX; i++) jac[i * BW_NX + j] = col[i];
        dx[j] = 0.0;
    }
    return bw_all_finite(jac, (size_t)BW_NX * BW_NX) ? 0 : -1;
}

int bw_model_output_jacobian(bw_model *m, double g, double *cols, double *y_eq) {
    static const double zero_u[BW_NU] = {0}, zero_p[BW_NP] = {0};
    double dx[BW_NX], dy[BW_NY], t = 0.0, g_now = m->p[BW_IP_PTO];
    int j, k;
    m->p[BW_IP_PTO] = g;
    m->arg[0] = &t; m->arg[1] = bw_x0; m->arg[2] = zero_u; m->arg[3] = m->p;
    m->res[0] = dy;
    bag_outputs(m->arg, m->res, m->iw, m->w, 0);
    for (k = 0; k < BW_N_ERR_OUT; k++) y_eq[k] = dy[bw_err_out_index[k]];
    memset(dx, 0, sizeof(dx));
    memset(cols, 0, sizeof(double) * BW_NX * BW_NEP);
    for (j = 0; j < BW_NX; j++) {
        dx[j] = 1.0;
        m->arg[0] = &t; m->arg[1] = bw_x0; m->arg[2] = zero_u; m->arg[3] = m->p;
        m->arg[4] = dx; m->arg[5] = zero_u; m->arg[6] = zero_p;
        m->res[0] = dy;
        bag_out_fwd(m->arg, m->res, m->iw, m->w, 0);
        for (k = 0; k < BW_N_ERR_OUT; k++) cols[j * BW_NEP + k] = dy[bw_err_out_index[k]];
        dx[j] = 0.0;
    }
    m->p[BW_IP_PTO] = g_now;
    return bw_all_finite(cols, (size_t)BW_NX * BW_NEP) ? 0 : -1;
}

void bw_model_err_outputs(bw_model *m, double t, const double *x, double *y) {
    int k;
    make_input(m, t);
    call_outputs(m, t, x);
    for (k = 0; k < BW_N_ERR_OUT; k++) y[k] = m->y[bw_err_out_index[k]];
}

double bw_model_pto_conductance(const bw_model *m) { return m->p[BW_IP_PTO]; }
double bw_model_nominal_pto_conductance(const bw_model *m) {
    return m->par[BW_P_PTO_CONDUCTANCE];
}
double bw_model_max_step(const bw_model *m) { return m->par[BW_P_STEP_SIZE]; }

int bw_model_violated_limit(bw_model *m, double t, const double *x) {
    int i;
    make_input(m, t);
    call_limits(m, t, x);
    for (i = 0; i < BW_NLIM; i++) if (!(m->g[i] >= 0.0)) return i;
    return -1;
}

const char *bw_model_limit_name(int limit) {
    return limit >= 0 && limit < BW_NLIM ? bw_limit_names[limit] : "?";
}

/* ---------------------------------------------------------------- life cycle */
/* forget the cached input and, through the epoch, the step's linearisation and matrices
 * (the parameters changed) */
static void invalidate(bw_model *m) {
    m->u_valid = 0;
    m->epoch++;
}

static void set_defaults(bw_model *m) {
    memset(&m->s, 0, sizeof(m->s));
    m->s.pto_control = BW_PTO_CONTROL_DEFAULT;
    memcpy(m->s.x, bw_x0, sizeof(m->s.x));
    memcpy(m->par, bw_real_par_default, sizeof(m->par));
    m->wave_mode = BW_WAVE_MODE_DEFAULT;
    m->seed = BW_SEED_DEFAULT;
    m->s.g_lin = -1.0;
    m->stop_defined = 0;
    m->stop_time = 0.0;
    make_parameters(m);  /* outputs read before the end of initialisation are the start
                          * values' (not a zero parameter vector: p2 would be 0/0) */
    invalidate(m);
}

void bw_model_init(bw_model *m, bw_alloc_fn alloc, bw_free_fn release, bw_log_fn log,
                   void *log_env, int logging) {
    memset(m, 0, sizeof(*m));
    m->alloc = alloc;
    m->release = release;
    m->log = log;
    m->log_env = log_env;
    m->logging = logging;
    set_defaults(m);
}

static void free_sea(bw_model *m) {
    if (m->sea_ok) { bagwec_sea_free(&m->sea, m->release); m->sea_ok = 0; }
}

void bw_model_release(bw_model *m) { free_sea(m); }

void bw_model_reset(bw_model *m) {
    free_sea(m);
    set_defaults(m);
}

int bw_model_token_matches(const char *token) {
    return token != NULL && strcmp(token, BW_GUID) == 0;
}

void bw_model_set_start_time(bw_model *m, double start) {
    m->s.time = start;
    m->s.last_time = start;
}

void bw_model_set_stop_time(bw_model *m, int defined, double stop) {
    m->stop_defined = defined ? 1 : 0;
    m->stop_time = stop;
}

/* ---------------------------------------------------------------- checks */
/* integer range check through long long: the limits may be those of the int type itself */
static int in_int_range(long long v, long long lo, long long hi) { return v >= lo && v <= hi; }

static bw_status check_real_par(bw_model *m, int i, double v) {
    if (!(v >= bw_real_par_min[i] && v <= bw_real_par_max[i]))
        return bw_model_error(m, "parameter %s = %g: must be in [%g, %g]", bw_real_par_names[i],
                              v, bw_real_par_min[i], bw_real_par_max[i]);
    return BW_OK;
}

static bw_status check_wave_mode(bw_model *m, int v) {
    if (!in_int_range(v, BW_WAVE_MODE_MIN, BW_WAVE_MODE_MAX))
        return bw_model_error(m, "parameter wave_mode = %d: must be 0 (regular), 1 (JONSWAP) "
                              "or 2 (external excitation input)", v);
    return BW_OK;
}

static bw_status check_seed(bw_model *m, int v) {
    if (!in_int_range(v, BW_SEED_MIN, BW_SEED_MAX))
        return bw_model_error(m, "parameter seed = %d: must be in [%lld, %lld]", v,
                              (long long)BW_SEED_MIN, (long long)BW_SEED_MAX);
    return BW_OK;
}

/* the JONSWAP sea of the parameters (wave_mode 1) */
static bw_status build_sea(bw_model *m, const char *fn) {
    int rc;
    rc = bagwec_sea_init(&m->sea, m->par[BW_P_HS], m->par[BW_P_TP], m->par[BW_P_GAMMA],
                         (uint64_t)m->seed, m->par[BW_P_WAVE_DURATION], m->par[BW_P_WAVE_DT],
                         m->par[BW_P_RAMP_TIME], BW_REPEAT_FACTOR, BW_JONSWAP_BAND_LO,
                         BW_JONSWAP_BAND_HI, bw_omega_db, bw_x_re, bw_x_im, BW_NW,
                         BW_NEXC, m->alloc);
    if (rc != 0) {
        bagwec_sea_free(&m->sea, m->release);
        if (rc == -1) return bw_model_error(m, "%s: JONSWAP sea: out of memory", fn);
        if (rc == -3)
            return bw_model_error(m, "%s: JONSWAP sea: more than 4e6 wave components (lower "
                                  "wave_duration = %g s)", fn, m->par[BW_P_WAVE_DURATION]);
        return bw_model_error(m, "%s: JONSWAP sea (hs, tp, wave_duration): no wave component "
                              "in the band [0.5, 5] 2 pi / tp within the hydrodynamic "
                              "table (code %d)", fn, rc);
    }
    m->sea_ok = 1;
    return BW_OK;
}

/* Precompute the sea's grid from the knot of `start` to the stop time of the experiment
 * (or, without one, one repeat period 1.05 wave_duration), at most BW_SEA_GRID_BYTES: no
 * transform is left for fmi*DoStep / the Model Exchange calls inside that range. */
#define BW_SEA_GRID_BYTES (512.0 * 1024.0 * 1024.0)
static bw_status precompute_sea(bw_model *m, double start, const char *fn) {
    double dt = m->sea.dt, end, per_knot = 3.0 * 8.0 * (1 + BW_NEXC), n_max;
    long n_first = start > 0.0 ? (long)floor(start / dt) : 0, n_last;
    end = m->stop_defined && m->stop_time > start ? m->stop_time
                                                   : start + BW_REPEAT_FACTOR
                                                     * m->par[BW_P_WAVE_DURATION];
    n_max = floor(BW_SEA_GRID_BYTES / per_knot);
    n_last = (long)fmin(ceil(end / dt) + 2.0, (double)n_first + n_max - 1.0);
    if ((double)n_last < ceil(end / dt) + 2.0)
        bw_model_log(m, BW_WARNING, "logStatusWarning", "%s: JONSWAP grid precomputed up to "
                     "%.6g s only (%.0f MB at most): later knots are computed in blocks "
                     "inside the steps", fn, (double)n_last * dt, BW_SEA_GRID_BYTES / 1048576.0);
    if (bagwec_sea_precompute(&m->sea, n_first, n_last, m->alloc) != 0)
        return bw_model_error(m, "%s: JONSWAP sea grid: out of memory", fn);
    return BW_OK;
}

bw_status bw_model_initialise(bw_model *m) {
    double omega = 2.0 * PI_D / m->par[BW_P_WAVE_PERIOD];
    int i;
    for (i = 0; i < BW_N_REAL_PAR; i++)
        if (check_real_par(m, i, m->par[i]) != BW_OK) return BW_ERROR;
    if (check_wave_mode(m, m->wave_mode) != BW_OK || check_seed(m, m->seed) != BW_OK)
        return BW_ERROR;
    if (m->wave_mode == 0 && (omega < bw_omega_db[0] * (1 - 1e-12)
                              || omega > bw_omega_db[BW_NW - 1] * (1 + 1e-12)))
        return bw_model_error(m, "parameter wave_period = %g s: the frequency %g rad/s must lie "
                              "in the hydrodynamic table [%g, %g] rad/s",
                              m->par[BW_P_WAVE_PERIOD], omega, bw_omega_db[0],
                              bw_omega_db[BW_NW - 1]);
    if (m->wave_mode == 1) {
        free_sea(m);
        if (build_sea(m, "fmi*ExitInitializationMode") != BW_OK
            || precompute_sea(m, m->s.time, "fmi*ExitInitializationMode") != BW_OK)
            return BW_ERROR;
    }
    make_parameters(m);
    invalidate(m);
    return BW_OK;
}

/* ---------------------------------------------------------------- variables */
static void outputs_now(bw_model *m, double *out) {
    double eta = elevation(m, m->s.time);
    int i;
    make_input(m, m->s.time);
    call_outputs(m, m->s.time, m->s.x);
    out[0] = eta;
    for (i = 0; i < BW_NOUT_FMU - 1; i++) out[i + 1] = m->y[bw_out_index[i]] - bw_out_offset[i];
}

bw_status bw_model_get_real(bw_model *m, const unsigned int vr[], size_t n, double value[],
                            const char *fn) {
    double out[BW_NOUT_FMU];
    int have_out = 0;  /* the outputs are evaluated once per call */
    size_t k;
    for (k = 0; k < n; k++) {
        unsigned int r = vr[k];
        if (r == BW_VR_TIME) value[k] = m->s.time;
        else if (r >= BW_VR_PAR0 && r < BW_VR_PAR0 + BW_N_REAL_PAR)
            value[k] = m->par[r - BW_VR_PAR0];
        else if (r >= BW_VR_OUT0 && r < BW_VR_OUT0 + BW_NOUT_FMU) {
            if (!have_out) { outputs_now(m, out); have_out = 1; }
            value[k] = out[r - BW_VR_OUT0];
        } else if (r == BW_VR_PTO_CONTROL) value[k] = m->s.pto_control;
        else if (r >= BW_VR_EXC0 && r < BW_VR_EXC0 + BW_NBASIS)
            value[k] = m->s.exc_in[r - BW_VR_EXC0];
        else if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) value[k] = m->s.x[r - BW_VR_X0];
        else if (r >= BW_VR_DX0 && r < BW_VR_DX0 + BW_NX) {
            bw_model_rhs(m, m->s.time, m->s.x, m->xdot);
            value[k] = m->xdot[r - BW_VR_DX0];
        } else return bw_model_error(m, "%s: unknown value reference %u", fn, r);
    }
    return BW_OK;
}

bw_status bw_model_set_real(bw_model *m, const unsigned int vr[], size_t n,
                            const double value[], int parameters_tunable, const char *fn) {
    size_t k;
    for (k = 0; k < n; k++) {
        unsigned int r = vr[k];
        double v = value[k];
        if (r >= BW_VR_PAR0 && r < BW_VR_PAR0 + BW_N_REAL_PAR) {
            int i = (int)(r - BW_VR_PAR0);
            if (!parameters_tunable)
                return bw_model_error(m, "parameter %s is fixed after initialisation",
                                      bw_real_par_names[i]);
            if (check_real_par(m, i, v) != BW_OK) return BW_ERROR;
            m->par[i] = v;
            make_parameters(m);  /* the outputs in initialisation mode follow it */
            invalidate(m);
        } else if (r == BW_VR_PTO_CONTROL) {
            if (!(v >= BW_PTO_CONTROL_MIN && v <= BW_PTO_CONTROL_MAX))
                return bw_model_error(m, "input pto_control = %g: must be in [%g, %g]", v,
                                      BW_PTO_CONTROL_MIN, BW_PTO_CONTROL_MAX);
            m->s.pto_control = v;
            m->p[BW_IP_PTO] = m->par[BW_P_PTO_CONDUCTANCE] * v;
        } else if (r >= BW_VR_EXC0 && r < BW_VR_EXC0 + BW_NBASIS) {
            if (!(v >= BW_EXCITATION_MIN && v <= BW_EXCITATION_MAX))
                return bw_model_error(m, "input %s = %g: must be in [%g, %g] N",
                                      bw_basis_names[r - BW_VR_EXC0], v, BW_EXCITATION_MIN,
                                      BW_EXCITATION_MAX);
            m->s.exc_in[r - BW_VR_EXC0] = v;
            m->u_valid = 0;
        } else if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) {
            if (!(fabs(v) <= DBL_MAX)) return bw_model_error(m, "%s: non-finite state", fn);
            m->s.x[r - BW_VR_X0] = v;
            m->s.hist_ok = 0;  /* the step's history belongs to the former state */
            m->s.stiff_on = 0;
        } else return bw_model_error(m, "%s: value reference %u is not settable", fn, r);
    }
    return BW_OK;
}

bw_status bw_model_get_integer(bw_model *m, const unsigned int vr[], size_t n, int value[],
                               const char *fn) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] == BW_VR_WAVE_MODE) value[k] = m->wave_mode;
        else if (vr[k] == BW_VR_SEED) value[k] = m->seed;
        else return bw_model_error(m, "%s: unknown value reference %u", fn, vr[k]);
    }
    return BW_OK;
}

bw_status bw_model_set_integer(bw_model *m, const unsigned int vr[], size_t n,
                               const int value[], int parameters_tunable, const char *fn) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (!parameters_tunable)
            return bw_model_error(m, "%s: parameters are fixed after initialisation", fn);
        if (vr[k] == BW_VR_WAVE_MODE) {
            if (check_wave_mode(m, value[k]) != BW_OK) return BW_ERROR;
            m->wave_mode = value[k];
            make_parameters(m);
            invalidate(m);
        } else if (vr[k] == BW_VR_SEED) {
            if (check_seed(m, value[k]) != BW_OK) return BW_ERROR;
            m->seed = value[k];
        } else return bw_model_error(m, "%s: unknown value reference %u", fn, vr[k]);
    }
    return BW_OK;
}

/* ---------------------------------------------------------------- Model Exchange */
void bw_model_set_time(bw_model *m, double t) { m->s.time = t; }

static bw_status check_n_states(bw_model *m, size_t n, const char *fn) {
    if (n != BW_NX)
        return bw_model_error(m, "%s: %lu states asked for, the model has %d", fn,
                              (unsigned long)n, BW_NX);
    return BW_OK;
}

bw_status bw_model_set_states(bw_model *m, const double x[], size_t n, const char *fn) {
    if (check_n_states(m, n, fn) != BW_OK) return BW_ERROR;
    if (!bw_all_finite(x, BW_NX)) return bw_model_error(m, "%s: non-finite state", fn);
    memcpy(m->s.x, x, sizeof(m->s.x));
    m->s.hist_ok = 0;
    m->s.stiff_on = 0;
    return BW_OK;
}

bw_status bw_model_get_states(bw_model *m, double x[], size_t n, const char *fn) {
    if (check_n_states(m, n, fn) != BW_OK) return BW_ERROR;
    memcpy(x, m->s.x, sizeof(m->s.x));
    return BW_OK;
}

bw_status bw_model_get_derivatives(bw_model *m, double dx[], size_t n, const char *fn) {
    if (check_n_states(m, n, fn) != BW_OK) return BW_ERROR;
    bw_model_rhs(m, m->s.time, m->s.x, dx);
    if (!bw_all_finite(dx, BW_NX))
        return bw_model_error(m, "%s: non-finite derivative at t = %g s (state outside the "
                              "model's domain)", fn, m->s.time);
    return BW_OK;
}

bw_status bw_model_get_nominals(bw_model *m, double x[], size_t n, const char *fn) {
    size_t i;
    if (check_n_states(m, n, fn) != BW_OK) return BW_ERROR;
    for (i = 0; i < n; i++) x[i] = 1.0;  /* the states are scaled to order one */
    return BW_OK;
}

bw_status bw_model_get_event_indicators(bw_model *m, double g[], size_t n, const char *fn) {
    if (n != BW_NLIM)
        return bw_model_error(m, "%s: %lu event indicators asked for, the model has %d", fn,
                              (unsigned long)n, BW_NLIM);
    make_input(m, m->s.time);
    call_limits(m, m->s.time, m->s.x);
    memcpy(g, m->g, sizeof(m->g));
    return BW_OK;
}

bw_status bw_model_check_limits(bw_model *m) {
    int lim = bw_model_violated_limit(m, m->s.time, m->s.x);
    if (lim < 0) return BW_OK;
    /* fmi*CompletedIntegratorStep and the event update both check: one message (the
     * terminated flag is set only here and by a failed Co-Simulation step) */
    if (m->s.terminated) return BW_WARNING;
    bw_model_log(m, BW_WARNING, "logLimits", "validity limit %s left at t = %.9g s: simulation "
                 "terminated", bw_model_limit_name(lim), m->s.time);
    m->s.terminated = 1;
    return BW_WARNING;
}

bw_status bw_model_directional_derivative(bw_model *m, const unsigned int unknown[],
                                          size_t n_unknown, const unsigned int known[],
                                          size_t n_known, const double seed[],
                                          double sensitivity[], const char *fn) {
    double dx[BW_NX], du[BW_NU], dp[BW_NP], dxdot[BW_NX], dy[BW_NY];
    double t = m->s.time;
    size_t k;
    memset(dx, 0, sizeof(dx)); memset(du, 0, sizeof(du)); memset(dp, 0, sizeof(dp));
    for (k = 0; k < n_known; k++) {
        unsigned int r = known[k];
        if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) dx[r - BW_VR_X0] += seed[k];
        else if (r == BW_VR_PTO_CONTROL) dp[BW_IP_PTO] += m->par[BW_P_PTO_CONDUCTANCE] * seed[k];
        else if (r >= BW_VR_EXC0 && r < BW_VR_EXC0 + BW_NBASIS) {
            int i;
            for (i = 0; i < BW_NEXC; i++)
                du[i] += bw_basis_map[i * BW_NBASIS + (r - BW_VR_EXC0)] * seed[k];
        } else return bw_model_error(m, "%s: knowns must be states or inputs", fn);
    }
    make_input(m, t);
    m->arg[0] = &t; m->arg[1] = m->s.x; m->arg[2] = m->u; m->arg[3] = m->p;
    m->arg[4] = dx; m->arg[5] = du; m->arg[6] = dp;
    m->res[0] = dxdot;
    bag_ode_fwd(m->arg, m->res, m->iw, m->w, 0);
    m->res[0] = dy;
    bag_out_fwd(m->arg, m->res, m->iw, m->w, 0);
    for (k = 0; k < n_unknown; k++) {
        unsigned int r = unknown[k];
        if (r >= BW_VR_DX0 && r < BW_VR_DX0 + BW_NX) sensitivity[k] = dxdot[r - BW_VR_DX0];
        else if (r == BW_VR_OUT0) sensitivity[k] = 0.0;  /* eta does not depend on them */
        else if (r > BW_VR_OUT0 && r < BW_VR_OUT0 + BW_NOUT_FMU)
            sensitivity[k] = dy[bw_out_index[r - BW_VR_OUT0 - 1]];
        else if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) sensitivity[k] = dx[r - BW_VR_X0];
        else return bw_model_error(m, "%s: unknowns must be derivatives or outputs", fn);
    }
    return BW_OK;
}

/* ---------------------------------------------------------------- FMU state */
bw_status bw_model_get_fmu_state(bw_model *m, void **state, const char *fn) {
    bw_fmu_state *s = *state ? (bw_fmu_state *)*state
                             : (bw_fmu_state *)m->alloc(1, sizeof(bw_fmu_state));
    if (!s) return bw_model_error(m, "%s: out of memory", fn);
    s->s = m->s;
    memcpy(s->par, m->par, sizeof(s->par));
    s->wave_mode = m->wave_mode;
    s->seed = m->seed;
    *state = s;
    return BW_OK;
}

static int same_parameters(const bw_model *m, const bw_fmu_state *s) {
    return memcmp(m->par, s->par, sizeof(m->par)) == 0 && m->wave_mode == s->wave_mode
           && m->seed == s->seed;
}

bw_status bw_model_set_fmu_state(bw_model *m, const void *state, const char *fn) {
    const bw_fmu_state *s = (const bw_fmu_state *)state;
    if (!state) return bw_model_error(m, "%s: null state", fn);
    if (!same_parameters(m, s) || (s->wave_mode == 1 && !m->sea_ok)) {
        /* other parameters (or a fresh instance): take them, rebuild the sea */
        memcpy(m->par, s->par, sizeof(m->par));
        m->wave_mode = s->wave_mode;
        m->seed = s->seed;
        free_sea(m);
        if (m->wave_mode == 1 && (build_sea(m, fn) != BW_OK
                                  || precompute_sea(m, s->s.time, fn) != BW_OK))
            return BW_ERROR;
        invalidate(m);
    }
    m->s = s->s;
    make_parameters(m);
    m->u_valid = 0;
    return BW_OK;
}

void bw_model_free_fmu_state(bw_model *m, void **state) {
    if (state && *state) { m->release(*state); *state = NULL; }
}

/* Serialised FMU state: a header (magic, format version, this FMU's GUID, payload size),
 * the bw_fmu_state and an FNV-1a checksum of all that. Another FMU's state (GUID, sizes)
 * or a damaged buffer is refused with a message. */
#define BW_SER_MAGIC 0x42575331u /* "BWS1" */
#define BW_SER_VERSION 5u
#define BW_SER_GUID 64
typedef struct {
    unsigned magic, version, tag;
    char guid[BW_SER_GUID];
    unsigned long long payload, n_x, n_par;
} bw_ser_header;

static unsigned long long fnv1a(const unsigned char *p, size_t n) {
    unsigned long long h = 1469598103934665603ULL;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ULL; }
    return h;
}

static void make_header(bw_ser_header *h) {
    memset(h, 0, sizeof(*h));
    h->magic = BW_SER_MAGIC;
    h->version = BW_SER_VERSION;
    h->tag = BW_STATE_TAG;
    strncpy(h->guid, BW_GUID, BW_SER_GUID - 1);
    h->payload = sizeof(bw_fmu_state);
    h->n_x = BW_NX;
    h->n_par = BW_N_REAL_PAR;
}

size_t bw_model_serialized_size(void) {
    return sizeof(bw_ser_header) + sizeof(bw_fmu_state) + sizeof(unsigned long long);
}

bw_status bw_model_serialize(bw_model *m, const void *state, void *bytes, size_t size,
                             const char *fn) {
    bw_ser_header h;
    unsigned char *b = (unsigned char *)bytes;
    unsigned long long sum;
    size_t n = sizeof(h) + sizeof(bw_fmu_state);
    if (!state || !bytes) return bw_model_error(m, "%s: null state or buffer", fn);
    if (size < bw_model_serialized_size())
        return bw_model_error(m, "%s: buffer of %lu bytes too small (%lu needed)", fn,
                              (unsigned long)size, (unsigned long)bw_model_serialized_size());
    make_header(&h);
    memcpy(b, &h, sizeof(h));
    memcpy(b + sizeof(h), state, sizeof(bw_fmu_state));
    sum = fnv1a(b, n);
    memcpy(b + n, &sum, sizeof(sum));
    return BW_OK;
}

bw_status bw_model_deserialize(bw_model *m, const void *bytes, size_t size, void **state,
                               const char *fn) {
    bw_ser_header h, want;
    bw_fmu_state s;
    const unsigned char *b = (const unsigned char *)bytes;
    unsigned long long sum;
    size_t n = sizeof(h) + sizeof(bw_fmu_state);
    int i;
    make_header(&want);
    if (size < sizeof(h))
        return bw_model_error(m, "%s: %lu bytes are not a serialised FMU state", fn,
                              (unsigned long)size);
    memcpy(&h, b, sizeof(h));
    if (h.magic != BW_SER_MAGIC)
        return bw_model_error(m, "%s: not a serialised bagwec FMU state (bad magic number)", fn);
    h.guid[BW_SER_GUID - 1] = 0;
    if (h.version != want.version || h.tag != want.tag || strcmp(h.guid, want.guid) != 0
        || h.payload != want.payload || h.n_x != want.n_x || h.n_par != want.n_par)
        return bw_model_error(m, "%s: the state is one of another FMU (GUID %s, %llu states, "
                              "format %u); this FMU is %s with %d states, format %u", fn,
                              h.guid, h.n_x, h.version, BW_GUID, BW_NX, BW_SER_VERSION);
    if (size != bw_model_serialized_size())
        return bw_model_error(m, "%s: %lu bytes, a state of this FMU has %lu", fn,
                              (unsigned long)size, (unsigned long)bw_model_serialized_size());
    memcpy(&sum, b + n, sizeof(sum));
    if (sum != fnv1a(b, n))
        return bw_model_error(m, "%s: corrupt state (checksum mismatch)", fn);
    memcpy(&s, b + sizeof(h), sizeof(s));
    for (i = 0; i < BW_N_REAL_PAR; i++)
        if (!(s.par[i] >= bw_real_par_min[i] && s.par[i] <= bw_real_par_max[i]))
            return bw_model_error(m, "%s: corrupt state (parameter %s = %g)", fn,
                                  bw_real_par_names[i], s.par[i]);
    if (!bw_all_finite(s.s.x, BW_NX) || !in_int_range(s.wave_mode, BW_WAVE_MODE_MIN,
                                                      BW_WAVE_MODE_MAX)
        || !in_int_range(s.seed, BW_SEED_MIN, BW_SEED_MAX))
        return bw_model_error(m, "%s: corrupt state (state, wave_mode or seed)", fn);
    if (!*state) *state = m->alloc(1, sizeof(bw_fmu_state));
    if (!*state) return bw_model_error(m, "%s: out of memory", fn);
    memcpy(*state, &s, sizeof(s));
    return BW_OK;
}
