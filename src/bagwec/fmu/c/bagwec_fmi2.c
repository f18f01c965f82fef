/* FMI 2.0 Model Exchange + Co-Simulation wrapper of the bagwec device model.
 *
 * The model itself is CasADi-generated C (bag_model.c: bag_ode, bag_outputs, bag_limits and
 * their forward directional derivatives bag_ode_fwd, bag_out_fwd); model_data.h holds the
 * sizes, default parameters, excitation table and value-reference layout written by
 * bagwec.fmu.export. Variables: bagwec/fmu/c/README.md (documentation/README.md in the FMU).
 * No global mutable state: every instance owns its memory (several instances in one process
 * are independent).
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "bag_model.h"
#include "bagwec_sea.h"
#include "bagwec_solver.h"
#include "model_data.h"

#define PI_D 3.141592653589793

typedef enum { ST_INSTANTIATED, ST_INIT, ST_RUN, ST_EVENT, ST_TERMINATED, ST_ERROR } phase_t;

/* Real parameters in value-reference order (VR_PAR0 + i). */
enum { P_WAVE_AMPLITUDE, P_WAVE_PERIOD, P_HS, P_TP, P_GAMMA, P_RAMP_TIME, P_PTO_CONDUCTANCE,
       P_WAVE_DURATION, P_WAVE_DT, P_STEP_SIZE, N_REAL_PAR };
static const char *real_par_names[N_REAL_PAR] = {
    "wave_amplitude", "wave_period", "hs", "tp", "gamma", "ramp_time", "pto_conductance",
    "wave_duration", "wave_dt", "step_size"};
static const double real_par_lo[N_REAL_PAR] = {0.0, 0.1, 1e-6, 0.1, 1.0, 0.0, 0.0, 1.0, 1e-3,
                                               1e-5};
static const double real_par_hi[N_REAL_PAR] = {1.0, 100.0, 2.0, 100.0, 10.0, 1e6, 1.0, 1e7,
                                               2.0, 1.0};

typedef struct {
    double time, last_time;
    double x[BW_NX];
    double exc_in[BW_NBASIS];
    double pto_control;
    double g_lin;        /* PTO conductance of the linearisation L in use (< 0: none yet) */
    int terminated;
    phase_t phase;
} snapshot_t;

/* the matrices of the exponential step for one step size (bagwec_solver.h), stored by
 * columns padded to BW_NXP rows: the products are axpy loops of fixed length that the
 * compiler vectorises */
#define BW_NXP (((BW_NX) + 3) / 4 * 4)
typedef struct {
    double h;            /* <= 0: empty */
    unsigned long used;  /* last use (least recently used slot is replaced) */
    double a1[BW_NX * BW_NXP], a2[BW_NX * BW_NXP], b0[BW_NX * BW_NXP];
} etd_slot_t;
#define N_ETD_SLOTS 2

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Type type;
    int logging;
    snapshot_t s;
    double par[N_REAL_PAR];
    int wave_mode, seed;
    double p[BW_NP];
    double xdot[BW_NX];
    /* solver: L = d f / d x at the equilibrium for the conductance jac_g (< 0: none) */
    double jac[BW_NX * BW_NX], jac_g;
    etd_slot_t slot[N_ETD_SLOTS];
    unsigned long slot_clock;
    double hl[BW_NX * BW_NX], phi_work[BAGWEC_PHI_WORK(BW_NX)], phi_e[BW_NX * BW_NX], phi_1[BW_NX * BW_NX],
        phi_2[BW_NX * BW_NX];
    double f0[BW_NX], f1[BW_NX], xa[BW_NXP], dx[BW_NXP];
    /* input cache: u is constant over a knot interval (wave_mode 1) or a communication step */
    int u_valid;
    long u_knot;
    /* CasADi work */
    const casadi_real *arg[BW_SZ_ARG];
    casadi_real *res[BW_SZ_RES];
    casadi_int iw[BW_SZ_IW];
    casadi_real w[BW_SZ_W];
    double u[BW_NU], y[BW_NY], g[BW_NLIM];
    int sea_ok;
    bagwec_sea sea;
} inst_t;

/* ---------------------------------------------------------------- logging */
static void logmsg(inst_t *c, fmi2Status st, const char *cat, const char *fmt, ...) {
    char buf[512], msg[1024];
    size_t i, j = 0;
    va_list ap;
    if (!c->cb.logger) return;
    if (st == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    /* the message is the format string: escape '%' (importers may or may not format it) */
    for (i = 0; buf[i] && j + 2 < sizeof(msg); i++) {
        if (buf[i] == '%') msg[j++] = '%';
        msg[j++] = buf[i];
    }
    msg[j] = 0;
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, msg);
}

static fmi2Status fail(inst_t *c, const char *fmt, const char *what) {
    logmsg(c, fmi2Error, "logStatusError", fmt, what);
    return fmi2Error;
}

/* ---------------------------------------------------------------- model calls */
static void call_ode(inst_t *c, double t, const double *x, double *xdot) {
    c->arg[0] = &t; c->arg[1] = x; c->arg[2] = c->u; c->arg[3] = c->p;
    c->res[0] = xdot;
    bag_ode(c->arg, c->res, c->iw, c->w, 0);
}

static void call_outputs(inst_t *c, double t, const double *x) {
    c->arg[0] = &t; c->arg[1] = x; c->arg[2] = c->u; c->arg[3] = c->p;
    c->res[0] = c->y;
    bag_outputs(c->arg, c->res, c->iw, c->w, 0);
}

static void call_limits(inst_t *c, double t, const double *x) {
    c->arg[0] = &t; c->arg[1] = x; c->arg[2] = c->u; c->arg[3] = c->p;
    c->res[0] = c->g;
    bag_limits(c->arg, c->res, c->iw, c->w, 0);
}

/* model parameter vector from the FMU parameters and the PTO control input */
static void make_parameters(inst_t *c) {
    int i;
    double omega = 2.0 * PI_D / c->par[P_WAVE_PERIOD];
    memcpy(c->p, bw_p_default, sizeof(c->p));
    c->p[BW_IP_PTO] = c->par[P_PTO_CONDUCTANCE] * c->s.pto_control;
    c->p[BW_IP_RAMP] = c->par[P_RAMP_TIME];
    c->p[BW_IP_OMEGA] = omega;
    c->p[BW_IP_AMPLITUDE] = c->wave_mode == 0 ? c->par[P_WAVE_AMPLITUDE] : 0.0;
    for (i = 0; i < BW_NEXC; i++) {
        double re = 0.0, im = 0.0;
        if (c->wave_mode == 0) {
            re = bagwec_interp(omega, bw_omega_db, bw_x_re + i, BW_NW, BW_NEXC);
            im = bagwec_interp(omega, bw_omega_db, bw_x_im + i, BW_NW, BW_NEXC);
        }
        c->p[BW_IP_EXC + i] = re;
        c->p[BW_IP_EXC + BW_NEXC + i] = im;
    }
}

/* knot interval of t in the JONSWAP grid (as bagwec_sea_input) */
static long knot_of(inst_t *c, double t) {
    long n;
    if (c->wave_mode != 1 || !c->sea_ok) return 0;
    n = (long)floor(t / c->sea.dt);
    return n < 0 ? 0 : n;
}

/* input vector u(t) (quintic excitation coefficients in local time, see
 * bagwec.timedomain.model): the sea's on the knot interval of t plus the external forces
 * mapped to the model's excitation components. Piecewise constant in t: rebuilt only when
 * the knot interval or an input changed (u_valid). */
static void make_input(inst_t *c, double t) {
    double eta;
    long n = knot_of(c, t);
    int i, b;
    if (c->u_valid && n == c->u_knot) return;
    memset(c->u, 0, sizeof(c->u));
    if (c->wave_mode == 1 && c->sea_ok) bagwec_sea_input(&c->sea, t, c->u, &eta);
    for (i = 0; i < BW_NEXC; i++) {
        double s = 0.0;
        for (b = 0; b < BW_NBASIS; b++) s += bw_basis_map[i * BW_NBASIS + b] * c->s.exc_in[b];
        c->u[i] += s;
    }
    c->u_knot = n;
    c->u_valid = 1;
}

/* incident wave elevation eta(t) at the device axis [m] */
static double elevation(inst_t *c, double t) {
    if (c->wave_mode == 1 && c->sea_ok) {
        double u[BW_NU], eta;
        bagwec_sea_input(&c->sea, t, u, &eta);
        return eta;
    }
    if (c->wave_mode == 0) {
        double tr = c->par[P_RAMP_TIME], r;
        double xr = t / (tr > 1e-9 ? tr : 1e-9);
        r = t <= 0 ? 0.0 : 0.5 * (1.0 - cos(PI_D * (xr < 1.0 ? xr : 1.0)));
        return r * c->par[P_WAVE_AMPLITUDE] * cos(2.0 * PI_D / c->par[P_WAVE_PERIOD] * t);
    }
    return 0.0;
}

static void rhs(inst_t *c, double t, const double *x, double *xdot) {
    make_input(c, t);
    call_ode(c, t, x, xdot);
}

static int all_finite(const double *v, int n) {
    int i;
    for (i = 0; i < n; i++) if (!(fabs(v[i]) <= DBL_MAX)) return 0;
    return 1;
}

/* L = d f / d x at the static equilibrium bw_x0, t = 0, zero input, with the current model
 * parameters (PTO conductance c->p[BW_IP_PTO]): BW_NX forward directional derivatives */
static int linearise(inst_t *c) {
    static const double zero_u[BW_NU] = {0}, zero_p[BW_NP] = {0};
    double dx[BW_NX], col[BW_NX], t = 0.0;
    int i, j, k;
    memset(dx, 0, sizeof(dx));
    for (j = 0; j < BW_NX; j++) {
        dx[j] = 1.0;
        c->arg[0] = &t; c->arg[1] = bw_x0; c->arg[2] = zero_u; c->arg[3] = c->p;
        c->arg[4] = dx; c->arg[5] = zero_u; c->arg[6] = zero_p;
        c->res[0] = col;
        bag_ode_fwd(c->arg, c->res, c->iw, c->w, 0);
        for (i = 0; i < BW_NX; i++) c->jac[i * BW_NX + j] = col[i];
        dx[j] = 0.0;
    }
    c->jac_g = c->p[BW_IP_PTO];
    for (k = 0; k < N_ETD_SLOTS; k++) c->slot[k].h = -1.0;
    return all_finite(c->jac, BW_NX * BW_NX) ? 0 : -1;
}

/* the step matrices A1, A2, B0 for step h (cached in the least recently used slot) */
static etd_slot_t *etd_matrices(inst_t *c, double h) {
    etd_slot_t *sl = &c->slot[0];
    int k, q, i, j, m;
    for (k = 0; k < N_ETD_SLOTS; k++) {
        if (c->slot[k].h == h) { c->slot[k].used = ++c->slot_clock; return &c->slot[k]; }
        if (c->slot[k].used < sl->used) sl = &c->slot[k];
    }
    for (q = 0; q < BW_NX * BW_NX; q++) c->hl[q] = h * c->jac[q];
    if (bagwec_phi_functions(c->hl, BW_NX, c->phi_e, c->phi_1, c->phi_2, c->phi_work) != 0)
        return NULL;
    memset(sl->a1, 0, sizeof(sl->a1));
    memset(sl->a2, 0, sizeof(sl->a2));
    memset(sl->b0, 0, sizeof(sl->b0));
    for (i = 0; i < BW_NX; i++)
        for (j = 0; j < BW_NX; j++) {
            double b0 = h * c->phi_1[i * BW_NX + j];
            for (m = 0; m < BW_NX; m++)  /* B0 = h phi_1 - h phi_2 e^{hL} */
                b0 -= h * c->phi_2[i * BW_NX + m] * c->phi_e[m * BW_NX + j];
            sl->a1[j * BW_NXP + i] = h * c->phi_1[i * BW_NX + j];
            sl->a2[j * BW_NXP + i] = h * c->phi_2[i * BW_NX + j];
            sl->b0[j * BW_NXP + i] = b0;
        }
    sl->h = h;
    sl->used = ++c->slot_clock;
    return sl;
}

/* y += M x for a column-stored padded matrix (etd_slot_t) */
static void col_matvec_add(const double *restrict m, const double *restrict x,
                           double *restrict y) {
    int i, j;
    for (j = 0; j < BW_NX; j++) {
        const double *restrict col = m + j * BW_NXP;
        double xj = x[j];
        for (i = 0; i < BW_NXP; i++) y[i] += col[i] * xj;
    }
}

/* one ETD2RK step of size h from (t, x) in place (bagwec_solver.h); 0 ok */
static int etd2_step(inst_t *c, const etd_slot_t *m, double t, double *x, double h) {
    int i;
    rhs(c, t, x, c->f0);
    memset(c->xa, 0, sizeof(c->xa));
    memcpy(c->xa, x, sizeof(double) * BW_NX);
    col_matvec_add(m->a1, c->f0, c->xa);
    rhs(c, t + h, c->xa, c->f1);
    memset(c->dx, 0, sizeof(c->dx));
    col_matvec_add(m->b0, c->f0, c->dx);
    col_matvec_add(m->a2, c->f1, c->dx);
    for (i = 0; i < BW_NX; i++) x[i] += c->dx[i];
    for (i = 0; i < BW_NX; i++) if (!(fabs(x[i]) <= DBL_MAX)) return -2;
    return 0;
}

/* first violated validity limit at (t, x) or -1 */
static int violated_limit(inst_t *c, double t, const double *x) {
    int i;
    make_input(c, t);
    call_limits(c, t, x);
    for (i = 0; i < BW_NLIM; i++) if (!(c->g[i] >= 0.0)) return i;
    return -1;
}

/* ---------------------------------------------------------------- defaults, checks */
/* forget the cached input, linearisation and step matrices (parameters changed) */
static void invalidate(inst_t *c) {
    int k;
    c->u_valid = 0;
    c->jac_g = -1.0;
    for (k = 0; k < N_ETD_SLOTS; k++) { c->slot[k].h = -1.0; c->slot[k].used = 0; }
}

static void set_defaults(inst_t *c) {
    memset(&c->s, 0, sizeof(c->s));
    c->s.pto_control = 1.0;
    c->s.phase = ST_INSTANTIATED;
    memcpy(c->s.x, bw_x0, sizeof(c->s.x));
    memcpy(c->par, bw_real_par_default, sizeof(c->par));
    c->wave_mode = BW_WAVE_MODE_DEFAULT;
    c->seed = BW_SEED_DEFAULT;
    c->s.g_lin = -1.0;
    invalidate(c);
}

static fmi2Status check_real_par(inst_t *c, int i, double v) {
    if (!(v >= real_par_lo[i] && v <= real_par_hi[i])) {
        logmsg(c, fmi2Error, "logStatusError",
               "parameter %s = %g: must be in [%g, %g]", real_par_names[i], v, real_par_lo[i],
               real_par_hi[i]);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status initialise(inst_t *c) {
    double omega = 2.0 * PI_D / c->par[P_WAVE_PERIOD];
    int i;
    for (i = 0; i < N_REAL_PAR; i++) if (check_real_par(c, i, c->par[i]) != fmi2OK) return fmi2Error;
    if (c->wave_mode < 0 || c->wave_mode > 2) {
        logmsg(c, fmi2Error, "logStatusError", "parameter wave_mode = %d: must be 0 (regular), "
               "1 (JONSWAP) or 2 (external excitation input)", c->wave_mode);
        return fmi2Error;
    }
    if (c->seed < 0) {
        logmsg(c, fmi2Error, "logStatusError", "parameter seed = %d: must be >= 0", c->seed);
        return fmi2Error;
    }
    if (c->wave_mode == 0 && (omega < bw_omega_db[0] * (1 - 1e-12)
                              || omega > bw_omega_db[BW_NW - 1] * (1 + 1e-12))) {
        logmsg(c, fmi2Error, "logStatusError", "parameter wave_period = %g s: the frequency "
               "%g rad/s must lie in the hydrodynamic table [%g, %g] rad/s",
               c->par[P_WAVE_PERIOD], omega, bw_omega_db[0], bw_omega_db[BW_NW - 1]);
        return fmi2Error;
    }
    if (c->wave_mode == 1) {
        int rc;
        if (c->sea_ok) { bagwec_sea_free(&c->sea, c->cb.freeMemory); c->sea_ok = 0; }
        rc = bagwec_sea_init(&c->sea, c->par[P_HS], c->par[P_TP], c->par[P_GAMMA],
                             (uint64_t)c->seed, c->par[P_WAVE_DURATION], c->par[P_WAVE_DT],
                             c->par[P_RAMP_TIME], bw_omega_db, bw_x_re, bw_x_im, BW_NW, BW_NEXC,
                             c->cb.allocateMemory);
        if (rc != 0) {
            bagwec_sea_free(&c->sea, c->cb.freeMemory);
            logmsg(c, fmi2Error, "logStatusError", rc == -1 ? "JONSWAP sea: out of memory" :
                   "JONSWAP sea (hs, tp, wave_duration): no wave component in the band "
                   "[0.5, 5] 2 pi / tp within the hydrodynamic table, or too many (code %d)", rc);
            return fmi2Error;
        }
        c->sea_ok = 1;
    }
    make_parameters(c);
    invalidate(c);
    return fmi2OK;
}

/* number of continuous states (for the FMI 3 adapter bagwec_fmi3.c; not exported) */
int bagwec_n_states(void);
int bagwec_n_states(void) { return BW_NX; }

/* ---------------------------------------------------------------- FMI: common */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String cats[]) {
    (void)n; (void)cats;
    ((inst_t *)comp)->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    inst_t *c;
    (void)location; (void)visible;
    if (!cb || !cb->allocateMemory || !cb->freeMemory) return NULL;
    if (!guid || strcmp(guid, BW_GUID) != 0) {
        if (cb->logger) cb->logger(cb->componentEnvironment, name ? name : "?", fmi2Error,
                                   "logStatusError", "GUID does not match " BW_GUID);
        return NULL;
    }
    c = (inst_t *)cb->allocateMemory(1, sizeof(inst_t));
    if (!c) return NULL;
    memset(c, 0, sizeof(*c));
    c->cb = *cb;
    snprintf(c->name, sizeof(c->name), "%s", name ? name : "bagwec");
    c->type = type;
    c->logging = logging ? 1 : 0;
    set_defaults(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    inst_t *c = (inst_t *)comp;
    fmi2CallbackFreeMemory release;
    if (!c) return;
    if (c->sea_ok) bagwec_sea_free(&c->sea, c->cb.freeMemory);
    release = c->cb.freeMemory;
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    inst_t *c = (inst_t *)comp;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    if (c->s.phase != ST_INSTANTIATED) return fail(c, "%s: only after fmi2Instantiate",
                                                   "fmi2SetupExperiment");
    c->s.time = start;
    c->s.last_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    inst_t *c = (inst_t *)comp;
    if (c->s.phase != ST_INSTANTIATED) return fail(c, "%s: wrong state", "fmi2EnterInitializationMode");
    c->s.phase = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    inst_t *c = (inst_t *)comp;
    if (c->s.phase != ST_INIT) return fail(c, "%s: wrong state", "fmi2ExitInitializationMode");
    if (initialise(c) != fmi2OK) { c->s.phase = ST_ERROR; return fmi2Error; }
    c->s.phase = c->type == fmi2ModelExchange ? ST_EVENT : ST_RUN;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    ((inst_t *)comp)->s.phase = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    inst_t *c = (inst_t *)comp;
    if (c->sea_ok) { bagwec_sea_free(&c->sea, c->cb.freeMemory); c->sea_ok = 0; }
    set_defaults(c);
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */
static int is_tunable_phase(inst_t *c) {
    return c->s.phase == ST_INSTANTIATED || c->s.phase == ST_INIT;
}

static fmi2Status outputs_now(inst_t *c, double *out) {
    double eta = elevation(c, c->s.time);
    int i;
    make_input(c, c->s.time);
    call_outputs(c, c->s.time, c->s.x);
    out[0] = eta;
    for (i = 0; i < BW_NOUT_FMU - 1; i++) out[i + 1] = c->y[bw_out_index[i]] - bw_out_offset[i];
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    inst_t *c = (inst_t *)comp;
    double out[BW_NOUT_FMU];
    int have_out = 0;
    size_t k;
    for (k = 0; k < n; k++) {
        fmi2ValueReference r = vr[k];
        if (r == BW_VR_TIME) value[k] = c->s.time;
        else if (r >= BW_VR_PAR0 && r < BW_VR_PAR0 + N_REAL_PAR) value[k] = c->par[r - BW_VR_PAR0];
        else if (r >= BW_VR_OUT0 && r < BW_VR_OUT0 + BW_NOUT_FMU) {
            if (!have_out) { outputs_now(c, out); have_out = 1; }
            value[k] = out[r - BW_VR_OUT0];
        } else if (r == BW_VR_PTO_CONTROL) value[k] = c->s.pto_control;
        else if (r >= BW_VR_EXC0 && r < BW_VR_EXC0 + BW_NBASIS) value[k] = c->s.exc_in[r - BW_VR_EXC0];
        else if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) value[k] = c->s.x[r - BW_VR_X0];
        else if (r >= BW_VR_DX0 && r < BW_VR_DX0 + BW_NX) {
            rhs(c, c->s.time, c->s.x, c->xdot);
            value[k] = c->xdot[r - BW_VR_DX0];
        } else {
            logmsg(c, fmi2Error, "logStatusError", "fmi2GetReal: unknown value reference %u",
                   (unsigned)r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    inst_t *c = (inst_t *)comp;
    size_t k;
    for (k = 0; k < n; k++) {
        fmi2ValueReference r = vr[k];
        double v = value[k];
        if (r >= BW_VR_PAR0 && r < BW_VR_PAR0 + N_REAL_PAR) {
            int i = (int)(r - BW_VR_PAR0);
            if (!is_tunable_phase(c)) {
                logmsg(c, fmi2Error, "logStatusError", "parameter %s is fixed after "
                       "initialisation", real_par_names[i]);
                return fmi2Error;
            }
            if (check_real_par(c, i, v) != fmi2OK) return fmi2Error;
            c->par[i] = v;
        } else if (r == BW_VR_PTO_CONTROL) {
            if (!(v >= 0.0 && v <= 1e6)) {
                logmsg(c, fmi2Error, "logStatusError", "input pto_control = %g: must be in "
                       "[0, 1e6]", v);
                return fmi2Error;
            }
            c->s.pto_control = v;
            c->p[BW_IP_PTO] = c->par[P_PTO_CONDUCTANCE] * v;
        } else if (r >= BW_VR_EXC0 && r < BW_VR_EXC0 + BW_NBASIS) {
            if (!(fabs(v) <= 1e9)) {
                logmsg(c, fmi2Error, "logStatusError", "input %s = %g: must be finite, |F| <= "
                       "1e9 N", bw_basis_names[r - BW_VR_EXC0], v);
                return fmi2Error;
            }
            c->s.exc_in[r - BW_VR_EXC0] = v;
            c->u_valid = 0;
        } else if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) {
            if (!(fabs(v) <= DBL_MAX)) return fail(c, "%s: non-finite state", "fmi2SetReal");
            c->s.x[r - BW_VR_X0] = v;
        } else {
            logmsg(c, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u is not "
                   "settable", (unsigned)r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    inst_t *c = (inst_t *)comp;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] == BW_VR_WAVE_MODE) value[k] = c->wave_mode;
        else if (vr[k] == BW_VR_SEED) value[k] = c->seed;
        else return fail(c, "%s: unknown value reference", "fmi2GetInteger");
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    inst_t *c = (inst_t *)comp;
    size_t k;
    for (k = 0; k < n; k++) {
        if (!is_tunable_phase(c)) return fail(c, "%s: parameters are fixed after "
                                              "initialisation", "fmi2SetInteger");
        if (vr[k] == BW_VR_WAVE_MODE) {
            if (value[k] < 0 || value[k] > 2) {
                logmsg(c, fmi2Error, "logStatusError", "parameter wave_mode = %d: must be 0 "
                       "(regular), 1 (JONSWAP) or 2 (external excitation input)", value[k]);
                return fmi2Error;
            }
            c->wave_mode = value[k];
        } else if (vr[k] == BW_VR_SEED) {
            if (value[k] < 0) {
                logmsg(c, fmi2Error, "logStatusError", "parameter seed = %d: must be >= 0",
                       value[k]);
                return fmi2Error;
            }
            c->seed = value[k];
        } else return fail(c, "%s: unknown value reference", "fmi2SetInteger");
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    (void)vr; (void)value;
    return n ? fail((inst_t *)comp, "%s: no Boolean variables", "fmi2GetBoolean") : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return n ? fail((inst_t *)comp, "%s: no Boolean variables", "fmi2SetBoolean") : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    (void)vr; (void)value;
    return n ? fail((inst_t *)comp, "%s: no String variables", "fmi2GetString") : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    (void)vr; (void)value;
    return n ? fail((inst_t *)comp, "%s: no String variables", "fmi2SetString") : fmi2OK;
}

/* ---------------------------------------------------------------- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    inst_t *c = (inst_t *)comp;
    snapshot_t *s = *state ? (snapshot_t *)*state
                           : (snapshot_t *)c->cb.allocateMemory(1, sizeof(snapshot_t));
    if (!s) return fail(c, "%s: out of memory", "fmi2GetFMUstate");
    *s = c->s;
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    inst_t *c = (inst_t *)comp;
    if (!state) return fail(c, "%s: null state", "fmi2SetFMUstate");
    c->s = *(snapshot_t *)state;
    make_parameters(c);
    c->u_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    inst_t *c = (inst_t *)comp;
    if (state && *state) { c->cb.freeMemory(*state); *state = NULL; }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)comp; (void)state;
    *size = sizeof(snapshot_t) + sizeof(unsigned);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    unsigned tag = BW_STATE_TAG;
    if (size < sizeof(snapshot_t) + sizeof(unsigned))
        return fail((inst_t *)comp, "%s: buffer too small", "fmi2SerializeFMUstate");
    memcpy(bytes, &tag, sizeof(tag));
    memcpy(bytes + sizeof(tag), state, sizeof(snapshot_t));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    inst_t *c = (inst_t *)comp;
    unsigned tag;
    if (size != sizeof(snapshot_t) + sizeof(unsigned))
        return fail(c, "%s: wrong size", "fmi2DeSerializeFMUstate");
    memcpy(&tag, bytes, sizeof(tag));
    if (tag != BW_STATE_TAG) return fail(c, "%s: not a state of this FMU", "fmi2DeSerializeFMUstate");
    if (!*state) *state = c->cb.allocateMemory(1, sizeof(snapshot_t));
    if (!*state) return fail(c, "%s: out of memory", "fmi2DeSerializeFMUstate");
    memcpy(*state, bytes + sizeof(tag), sizeof(snapshot_t));
    return fmi2OK;
}

/* ---------------------------------------------------------------- derivatives */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference unk[],
                                        size_t n_unk, const fmi2ValueReference known[],
                                        size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
    inst_t *c = (inst_t *)comp;
    double dx[BW_NX], du[BW_NU], dp[BW_NP], dxdot[BW_NX], dy[BW_NY];
    double t = c->s.time;
    size_t k;
    memset(dx, 0, sizeof(dx)); memset(du, 0, sizeof(du)); memset(dp, 0, sizeof(dp));
    for (k = 0; k < n_known; k++) {
        fmi2ValueReference r = known[k];
        if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) dx[r - BW_VR_X0] += dv_known[k];
        else if (r == BW_VR_PTO_CONTROL) dp[BW_IP_PTO] += c->par[P_PTO_CONDUCTANCE] * dv_known[k];
        else if (r >= BW_VR_EXC0 && r < BW_VR_EXC0 + BW_NBASIS) {
            int i;
            for (i = 0; i < BW_NEXC; i++)
                du[i] += bw_basis_map[i * BW_NBASIS + (r - BW_VR_EXC0)] * dv_known[k];
        } else return fail(c, "%s: knowns must be states or inputs",
                           "fmi2GetDirectionalDerivative");
    }
    make_input(c, t);
    c->arg[0] = &t; c->arg[1] = c->s.x; c->arg[2] = c->u; c->arg[3] = c->p;
    c->arg[4] = dx; c->arg[5] = du; c->arg[6] = dp;
    c->res[0] = dxdot;
    bag_ode_fwd(c->arg, c->res, c->iw, c->w, 0);
    c->res[0] = dy;
    bag_out_fwd(c->arg, c->res, c->iw, c->w, 0);
    for (k = 0; k < n_unk; k++) {
        fmi2ValueReference r = unk[k];
        if (r >= BW_VR_DX0 && r < BW_VR_DX0 + BW_NX) dv_unknown[k] = dxdot[r - BW_VR_DX0];
        else if (r == BW_VR_OUT0) dv_unknown[k] = 0.0;  /* eta does not depend on them */
        else if (r > BW_VR_OUT0 && r < BW_VR_OUT0 + BW_NOUT_FMU)
            dv_unknown[k] = dy[bw_out_index[r - BW_VR_OUT0 - 1]];
        else if (r >= BW_VR_X0 && r < BW_VR_X0 + BW_NX) dv_unknown[k] = dx[r - BW_VR_X0];
        else return fail(c, "%s: unknowns must be derivatives or outputs",
                         "fmi2GetDirectionalDerivative");
    }
    return fmi2OK;
}

/* ---------------------------------------------------------------- Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    ((inst_t *)comp)->s.phase = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    inst_t *c = (inst_t *)comp;
    int lim = violated_limit(c, c->s.time, c->s.x);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    if (lim >= 0) {
        logmsg(c, fmi2Warning, "logLimits", "validity limit %s left at t = %.9g s: simulation "
               "terminated", bw_limit_names[lim], c->s.time);
        info->terminateSimulation = fmi2True;
        c->s.terminated = 1;
        return fmi2Warning;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    ((inst_t *)comp)->s.phase = ST_RUN;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean no_set_prior,
                                       fmi2Boolean *enter_event, fmi2Boolean *terminate) {
    inst_t *c = (inst_t *)comp;
    int lim = violated_limit(c, c->s.time, c->s.x);
    (void)no_set_prior;
    *enter_event = fmi2False;
    *terminate = fmi2False;
    if (lim >= 0) {
        logmsg(c, fmi2Warning, "logLimits", "validity limit %s left at t = %.9g s: simulation "
               "terminated", bw_limit_names[lim], c->s.time);
        *terminate = fmi2True;
        c->s.terminated = 1;
        return fmi2Warning;
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real t) {
    ((inst_t *)comp)->s.time = t;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    inst_t *c = (inst_t *)comp;
    if (nx != BW_NX) return fail(c, "%s: wrong number of states", "fmi2SetContinuousStates");
    if (!all_finite(x, BW_NX)) return fail(c, "%s: non-finite state", "fmi2SetContinuousStates");
    memcpy(c->s.x, x, sizeof(c->s.x));
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    inst_t *c = (inst_t *)comp;
    if (nx != BW_NX) return fail(c, "%s: wrong number of states", "fmi2GetDerivatives");
    rhs(c, c->s.time, c->s.x, dx);
    if (!all_finite(dx, BW_NX)) {
        logmsg(c, fmi2Error, "logStatusError", "non-finite derivative at t = %g s (state outside "
               "the model's domain)", c->s.time);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real ind[], size_t ni) {
    inst_t *c = (inst_t *)comp;
    if (ni != BW_NLIM) return fail(c, "%s: wrong number of indicators", "fmi2GetEventIndicators");
    make_input(c, c->s.time);
    call_limits(c, c->s.time, c->s.x);
    memcpy(ind, c->g, sizeof(c->g));
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    inst_t *c = (inst_t *)comp;
    if (nx != BW_NX) return fail(c, "%s: wrong number of states", "fmi2GetContinuousStates");
    memcpy(x, c->s.x, sizeof(c->s.x));
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    int i;
    (void)comp;
    for (i = 0; i < (int)nx; i++) x[i] = 1.0;
    return fmi2OK;
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return n ? fail((inst_t *)comp, "%s: not supported", "fmi2SetRealInputDerivatives") : fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return n ? fail((inst_t *)comp, "%s: not supported", "fmi2GetRealOutputDerivatives")
             : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real H, fmi2Boolean no_prior) {
    inst_t *c = (inst_t *)comp;
    double x_save[BW_NX];
    double h_max = c->par[P_STEP_SIZE], h, g;
    const etd_slot_t *m;
    long n, i;
    int lim;
    (void)no_prior;
    if (c->s.phase != ST_RUN) return fail(c, "%s: not in step mode", "fmi2DoStep");
    if (c->s.terminated) return fail(c, "%s: simulation was terminated", "fmi2DoStep");
    if (!(H > 0.0)) return fail(c, "%s: communication step must be > 0", "fmi2DoStep");
    if (fabs(t - c->s.time) > 1e-9 * (1.0 + fabs(t))) {
        logmsg(c, fmi2Error, "logStatusError", "fmi2DoStep: currentCommunicationPoint %.12g "
               "differs from the FMU time %.12g", t, c->s.time);
        return fmi2Error;
    }
    memcpy(x_save, c->s.x, sizeof(x_save));
    /* linearisation: at the conductance in use unless pto_control moved it by more than
     * max(g_lin, nominal conductance) (explicit treatment of a large change is unstable) */
    g = c->p[BW_IP_PTO];
    if (c->s.g_lin < 0.0 || fabs(g - c->s.g_lin) > fmax(c->s.g_lin, c->par[P_PTO_CONDUCTANCE]))
        c->s.g_lin = g;
    if (c->jac_g != c->s.g_lin) {
        int rc;
        c->p[BW_IP_PTO] = c->s.g_lin;
        rc = linearise(c);
        c->p[BW_IP_PTO] = g;
        if (rc != 0) return fail(c, "%s: non-finite Jacobian at the equilibrium", "fmi2DoStep");
    }
    n = (long)ceil(H / h_max - 1e-9);
    if (n < 1) n = 1;
    h = H / (double)n;
    m = etd_matrices(c, h);
    if (!m) return fail(c, "%s: matrix exponential of h L not finite", "fmi2DoStep");
    for (i = 0; i < n; i++) {
        if (etd2_step(c, m, t + (double)i * h, c->s.x, h) != 0) {
            memcpy(c->s.x, x_save, sizeof(x_save));
            c->s.terminated = 1;
            c->s.last_time = t;
            logmsg(c, fmi2Warning, "logLimits", "integration failed (non-finite state) in "
                   "[%.9g, %.9g] s: the state left the model's domain", t, t + H);
            return fmi2Discard;
        }
    }
    lim = violated_limit(c, t + H, c->s.x);
    if (lim >= 0) {
        memcpy(c->s.x, x_save, sizeof(x_save));
        c->s.terminated = 1;
        c->s.last_time = t;
        logmsg(c, fmi2Warning, "logLimits", "validity limit %s left in [%.9g, %.9g] s: "
               "simulation terminated at %.9g s", bw_limit_names[lim], t, t + H, t);
        return fmi2Discard;
    }
    c->s.time = t + H;
    c->s.last_time = c->s.time;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return fail((inst_t *)comp, "%s: doStep is synchronous", "fmi2CancelStep");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    *value = ((inst_t *)comp)->s.terminated ? fmi2Discard : fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    inst_t *c = (inst_t *)comp;
    if (s != fmi2LastSuccessfulTime) return fail(c, "%s: only fmi2LastSuccessfulTime",
                                                 "fmi2GetRealStatus");
    *value = c->s.last_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v;
    return fail((inst_t *)comp, "%s: not supported", "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    inst_t *c = (inst_t *)comp;
    if (s != fmi2Terminated) return fail(c, "%s: only fmi2Terminated", "fmi2GetBooleanStatus");
    *v = c->s.terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v;
    return fail((inst_t *)comp, "%s: not supported", "fmi2GetStringStatus");
}
