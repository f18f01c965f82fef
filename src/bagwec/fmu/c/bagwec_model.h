/* The bagwec device model behind both FMI interfaces: instance data and its operations.
 *
 * Independent of the FMI version: bagwec_fmi2.c and bagwec_fmi3.c are thin front-ends that
 * check the FMI state machine and translate arguments, and call only the functions declared
 * here (and bw_do_step, the Co-Simulation step of bagwec_step.h). The model equations are
 * CasADi-generated C (bag_model.c: bag_ode, bag_outputs, bag_limits and their forward
 * directional derivatives); model_data.h holds the sizes, tables and value references of
 * one exported model, bagwec_parameters.h the defaults and ranges of the FMU's parameters
 * and inputs (both written by bagwec.fmu.export.generate_sources).
 *
 * No global mutable state: everything lives in one bw_model, owned by the front-end's
 * instance, so instances are independent and may run in different threads.
 */
#ifndef BAGWEC_MODEL_H
#define BAGWEC_MODEL_H

#include <stddef.h>

#include "bag_model.h"
#include "bagwec_parameters.h"
#include "bagwec_sea.h"
#include "bagwec_solver.h"
#include "model_data.h"

#if defined(__GNUC__)
#define BW_PRINTF(fmt, args) __attribute__((format(printf, fmt, args)))
#else
#define BW_PRINTF(fmt, args)
#endif

/* Status of a model call; the numbering is that of fmi2Status and fmi3Status. */
typedef enum { BW_OK = 0, BW_WARNING = 1, BW_DISCARD = 2, BW_ERROR = 3, BW_FATAL = 4 } bw_status;

/* Callbacks of the front-end: memory (calloc-like, free-like) and a sink for the finished
 * log messages (env: the front-end's instance). */
typedef void *(*bw_alloc_fn)(size_t n, size_t size);
typedef void (*bw_free_fn)(void *p);
typedef void (*bw_log_fn)(void *env, bw_status status, const char *category,
                          const char *message);

/* The dynamic part of what fmi*GetFMUstate saves: the time, the continuous state, the
 * inputs, the linearisation in use and the front-end's interface state (an FMI 2 or FMI 3
 * state of bagwec_fmi2.c or bagwec_fmi3.c, opaque here). The saved FMU state (bw_fmu_state)
 * adds the parameters, so a state restored into a fresh instance continues the same run. */
typedef struct {
    double time, last_time;
    double x[BW_NX];
    double exc_in[BW_NBASIS];
    double pto_control;
    double g_lin;        /* PTO conductance of the linearisation L in use (< 0: none yet) */
    /* the step's history (bagwec_step.c): state and right-hand side at the start of the last
     * full sub-step (time hist_t, size hist_h, conductance hist_g; hist_ok 0: none), and the
     * envelopes of the controlled outputs' excursions above and below their equilibrium
     * values (the amplitude scale is half their sum) */
    double hist_x[BW_NX], hist_f[BW_NX], hist_t, hist_h, hist_g;
    double env_hi[BW_N_ERR_OUT], env_lo[BW_N_ERR_OUT];
    int hist_ok;
    int stiff_on;        /* the step's stiff fallback is on (bagwec_step.c full_step) */
    int terminated;
    int phase;
} bw_snapshot;

/* An FMU state: the snapshot first (the front-ends read its phase) and the parameters,
 * which fix the sea (mode, seed, Hs, Tp, gamma, duration, knot spacing, ramp). */
typedef struct {
    bw_snapshot s;
    double par[BW_N_REAL_PAR];
    int wave_mode, seed;
} bw_fmu_state;

/* Matrices of the exponential step for one step size (bagwec_step.c), stored by columns
 * padded to BW_NXP rows: the products are axpy loops of fixed length that the compiler
 * vectorises. */
#define BW_NXP (((BW_NX) + 3) / 4 * 4)
/* the controlled outputs of the step's error test, padded to an even count: the products
 * with the error rows are vectorised over the outputs (bagwec_step.c full_step) */
#define BW_NEP (((BW_N_ERR_OUT) + 1) / 2 * 2)
#define BW_N_ETD_SLOTS 16
typedef struct {
    double h;            /* <= 0: empty */
    double g;            /* PTO conductance of the linearisation L the matrices are for */
    unsigned long used;  /* last use (the least recently used slot is replaced) */
    double a1[BW_NX * BW_NXP], a2[BW_NX * BW_NXP], b0[BW_NX * BW_NXP];
    /* GE = C h (phi_3 - phi_2 / 2)(hL) and GL = GE L, C the Jacobian of the controlled
     * outputs, stored by columns (column j at j BW_NEP): the error estimate of the step */
    double ge[BW_NX * BW_NEP], gl[BW_NX * BW_NEP];
    double decay;        /* exp(-h / BW_ENV_TAU): the envelope's decay over one step */
} bw_etd_slot;

/* Workspace of the Co-Simulation step, used only by bagwec_step.c. */
typedef struct {
    unsigned long epoch;  /* bw_model.epoch the matrices below were made for */
    double jac[BW_NX * BW_NX], jac_g;  /* L at the equilibrium for conductance jac_g (< 0: none) */
    bw_etd_slot slot[BW_N_ETD_SLOTS];
    unsigned long slot_clock;
    double hl[BW_NX * BW_NX], phi_work[BAGWEC_PHI_WORK(BW_NX)], phi_e[BW_NX * BW_NX],
        phi_1[BW_NX * BW_NX], phi_2[BW_NX * BW_NX], phi_3[BW_NX * BW_NX];
    /* C: Jacobian of the controlled outputs at the equilibrium (by columns, as ge) for the
     * conductance jac_g, the outputs y_eq there, and the floor of each output's amplitude
     * scale */
    double cy[BW_NX * BW_NEP], y_eq[BW_NEP], env_floor[BW_N_ERR_OUT];
    double f0[BW_NX], f1[BW_NX], xa[BW_NXP], dx[BW_NXP];
    /* the stiff fallback (bagwec_step.c ros_interval): J(t, x), the LU factors of
     * I / (gamma h) - J with their row permutation, the stages K_1..K_4, the stage state,
     * right-hand sides and f_t (all here: no allocation while stepping) */
    double ros_jac[BW_NX * BW_NX], ros_lu[BW_NX * BW_NX];
    int ros_piv[BW_NX];
    double ros_k[4][BW_NX], ros_y[BW_NX], ros_f[BW_NX], ros_f0[BW_NX], ros_ft[BW_NX];
} bw_step_work;

typedef struct {
    bw_snapshot s;
    double par[BW_N_REAL_PAR];  /* real parameters in value-reference order */
    int wave_mode, seed;
    double p[BW_NP];            /* the CasADi model's parameter vector */
    /* bumped whenever the parameters change: the step's matrices belong to one epoch */
    unsigned long epoch;
    /* input cache: u is constant over a knot interval (wave_mode 1) or until an input changes */
    int u_valid;
    long u_knot;
    double u[BW_NU], y[BW_NY], g[BW_NLIM], xdot[BW_NX];
    /* CasADi work arrays */
    const casadi_real *arg[BW_SZ_ARG];
    casadi_real *res[BW_SZ_RES];
    casadi_int iw[BW_SZ_IW];
    casadi_real w[BW_SZ_W];
    int sea_ok;
    bagwec_sea sea;
    /* stop time of the experiment (fmi2SetupExperiment / fmi3EnterInitializationMode) */
    int stop_defined;
    double stop_time;
    bw_step_work step;
    /* environment given by the front-end */
    bw_alloc_fn alloc;
    bw_free_fn release;
    bw_log_fn log;
    void *log_env;
    int logging;
} bw_model;

/* ---------------------------------------------------------------- life cycle */
/* Set up m (memory owned by the caller) with the start values. */
void bw_model_init(bw_model *m, bw_alloc_fn alloc, bw_free_fn release, bw_log_fn log,
                   void *log_env, int logging);
/* Free what m allocated (the sea); m itself belongs to the caller. */
void bw_model_release(bw_model *m);
/* Back to the start values (fmi*Reset). */
void bw_model_reset(bw_model *m);
/* The instantiation token / GUID of this model? */
int bw_model_token_matches(const char *token);
/* Start time of the experiment. */
void bw_model_set_start_time(bw_model *m, double start);
/* Stop time of the experiment (defined: a Co-Simulation step beyond it is an error). */
void bw_model_set_stop_time(bw_model *m, int defined, double stop);
/* End of initialisation: check the parameters together, build the sea. */
bw_status bw_model_initialise(bw_model *m);

/* ---------------------------------------------------------------- logging */
/* Log a message (printf format); OK messages only with logging on. */
void bw_model_log(bw_model *m, bw_status status, const char *category, const char *fmt, ...)
    BW_PRINTF(4, 5);
/* Log an error (category logStatusError) and return BW_ERROR. */
bw_status bw_model_error(bw_model *m, const char *fmt, ...) BW_PRINTF(2, 3);

/* ---------------------------------------------------------------- variables */
/* fn: the name of the FMI function, for the messages. parameters_tunable: the front-end's
 * state still allows parameters to be set (before the end of initialisation). */
bw_status bw_model_get_real(bw_model *m, const unsigned int vr[], size_t n, double value[],
                            const char *fn);
bw_status bw_model_set_real(bw_model *m, const unsigned int vr[], size_t n,
                            const double value[], int parameters_tunable, const char *fn);
bw_status bw_model_get_integer(bw_model *m, const unsigned int vr[], size_t n, int value[],
                               const char *fn);
bw_status bw_model_set_integer(bw_model *m, const unsigned int vr[], size_t n,
                               const int value[], int parameters_tunable, const char *fn);

/* ---------------------------------------------------------------- Model Exchange */
void bw_model_set_time(bw_model *m, double t);
bw_status bw_model_set_states(bw_model *m, const double x[], size_t n, const char *fn);
bw_status bw_model_get_states(bw_model *m, double x[], size_t n, const char *fn);
bw_status bw_model_get_derivatives(bw_model *m, double dx[], size_t n, const char *fn);
bw_status bw_model_get_nominals(bw_model *m, double x[], size_t n, const char *fn);
bw_status bw_model_get_event_indicators(bw_model *m, double g[], size_t n, const char *fn);
/* The validity limits at the current time and state: BW_OK, or BW_WARNING after logging the
 * limit left and marking the simulation terminated. */
bw_status bw_model_check_limits(bw_model *m);
/* Forward directional derivative of outputs and derivatives (unknowns) with respect to
 * states and inputs (knowns). */
bw_status bw_model_directional_derivative(bw_model *m, const unsigned int unknown[],
                                          size_t n_unknown, const unsigned int known[],
                                          size_t n_known, const double seed[],
                                          double sensitivity[], const char *fn);

/* ---------------------------------------------------------------- for the step */
/* Right-hand side f(t, x) with the current inputs. */
void bw_model_rhs(bw_model *m, double t, const double *x, double *xdot);
/* L = d f / d x at the static equilibrium (t = 0, zero input) with PTO conductance g
 * (row-major BW_NX x BW_NX); 0, or -1 if not finite. */
int bw_model_jacobian(bw_model *m, double g, double *jac);
/* J = d f / d x at (t, x) with the current inputs and PTO conductance (row-major
 * BW_NX x BW_NX, forward directional derivatives of the generated C, one per column): the
 * Jacobian of the step's stiff fallback (bagwec_step.c); 0, or -1 if not finite. */
int bw_model_state_jacobian(bw_model *m, double t, const double *x, double *jac);
/* d y_k / d x at the static equilibrium with PTO conductance g, y_k the controlled outputs
 * (bw_err_out_index), by columns: cols[j BW_NEP + k], and y_eq the outputs there; 0, or -1
 * if not finite. */
int bw_model_output_jacobian(bw_model *m, double g, double *cols, double *y_eq);
/* The controlled outputs y_k (bw_err_out_index) at (t, x) with the inputs at t. */
void bw_model_err_outputs(bw_model *m, double t, const double *x, double *y);
/* The effective PTO conductance now and the nominal one (the parameter). */
double bw_model_pto_conductance(const bw_model *m);
double bw_model_nominal_pto_conductance(const bw_model *m);
/* Largest internal step of Co-Simulation [s]. */
double bw_model_max_step(const bw_model *m);
/* First validity limit violated at (t, x), or -1; its name. */
int bw_model_violated_limit(bw_model *m, double t, const double *x);
const char *bw_model_limit_name(int limit);
/* Finite (not NaN or infinite) values? */
int bw_all_finite(const double *v, size_t n);

/* ---------------------------------------------------------------- FMU state */
bw_status bw_model_get_fmu_state(bw_model *m, void **state, const char *fn);
bw_status bw_model_set_fmu_state(bw_model *m, const void *state, const char *fn);
void bw_model_free_fmu_state(bw_model *m, void **state);
size_t bw_model_serialized_size(void);
bw_status bw_model_serialize(bw_model *m, const void *state, void *bytes, size_t size,
                             const char *fn);
bw_status bw_model_deserialize(bw_model *m, const void *bytes, size_t size, void **state,
                               const char *fn);

#endif
