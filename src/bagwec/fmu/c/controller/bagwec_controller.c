/* FMI 2.0 Co-Simulation FMU of the sampled PTO controller of bagwec (issue 16).
 *
 * The causal law of docs: /work/briefs/control_design.md, the same as the Python reference
 * bagwec.timedomain.control.Controller, in the units of the WEC FMU's input pto_control
 * (the conductance relative to the WEC FMU's parameter pto_conductance):
 *
 *   sample k at t_k = t_start + k dt measures dp_k = p1(t_k) - p2(t_k) [Pa] (the inputs
 *   set before the doStep from t_k); the output over [t_k, t_k+1) is u_k; u_0 = on_control.
 *   State: mode (0 normal, 1 special), n (samples left in special mode), s (sign of dp at
 *   the last normal-mode sample, -1, 0 or +1, initially 0). At sample k:
 *     mode 0: if N_hold > 0 and s != 0 and dp_k != 0 and sign(dp_k) != s:
 *                 mode = 1, n = N_hold           (N_hold = floor(hold_time / dt + 0.5))
 *             if dp_k != 0: s = sign(dp_k)
 *     mode 1: n = n - 1; if n == 0: mode = 0, s = sign(dp_k) (0 if dp_k == 0)
 *   u_k+1 = special_control if mode == 1 else on_control
 *
 * The doStep from t_k computes u_k+1 from the inputs at t_k and exposes it as the output at
 * t_k+1: the output never depends on the current inputs (no direct feedthrough), a
 * one-sample delay. Every doStep must be one sample: h = sample_interval (to 1e-6 of it,
 * the rounding of an importer's communication points), from the current time.
 *
 * FMI calling rules: every function checks the FMI 2.0 Co-Simulation state machine
 * (instantiated, initializationMode, stepComplete, terminated, error) first; an illegal
 * call, a NULL argument, an unknown value reference, a non-finite or out-of-range value, a
 * fixed parameter set after initialisation, a step of another size are fmi2Error with a
 * message through the logger. Model Exchange functions return fmi2Error (a Co-Simulation
 * only FMU). FMU state: get/set/serialise (parameters, inputs, controller state, time).
 *
 * The exporter (bagwec.fmu.controller) puts a block of #defines before this text in the
 * FMU's sources/bagwec_controller.c: BWC_GUID and the start values BWC_ON_CONTROL,
 * BWC_SPECIAL_CONTROL, BWC_HOLD_TIME, BWC_SAMPLE_INTERVAL (the modelDescription.xml's).
 * Value references: p1 0, p2 1, pto_control 2, on_control 10, special_control 11,
 * hold_time 12, sample_interval 13.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef BWC_GUID
#error "BWC_GUID and the start values are defined by bagwec.fmu.controller"
#endif

/* ranges: the modelDescription.xml's min/max (bagwec.fmu.controller.VARIABLES) */
#define BWC_CONTROL_MAX 1e6      /* the WEC FMU's pto_control maximum */
#define BWC_HOLD_MAX 1e5         /* s */
#define BWC_DT_MIN 1e-6          /* s */
#define BWC_DT_MAX 1e3           /* s */
#define BWC_PRESSURE_MAX 1e9     /* |p1|, |p2| [Pa] */
#define BWC_STEP_TOL 1e-6        /* relative to sample_interval: step size, time */
#define BWC_MAX_SAMPLES 1e12     /* N_hold and the sample counter stay exact in a double */

enum { VR_P1 = 0, VR_P2 = 1, VR_U = 2, VR_ON = 10, VR_SPECIAL = 11, VR_HOLD = 12, VR_DT = 13 };

enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT = 1 << 1,
    ST_STEP_COMPLETE = 1 << 2,
    ST_TERMINATED = 1 << 3,
    ST_ERROR = 1 << 4
};
#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)
#define ST_GET (ST_INIT | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)

/* everything an FMU state holds */
typedef struct {
    unsigned magic;
    int phase;
    double on, special, hold, dt;  /* parameters */
    double p1, p2;                 /* inputs */
    double u;                      /* output: u_k over [t_k, t_k+1) */
    int mode, s;                   /* controller state */
    double n, n_hold;              /* counters (integers held exactly in doubles) */
    double t_start, k;             /* time t_k = t_start + k dt */
    int stop_defined;
    double t_stop;
} bwc_state;

#define BWC_STATE_MAGIC 0x42574331u /* "BWC1" */

typedef struct {
    bwc_state st;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
} instance_t;

static const char *state_name(int phase) {
    switch (phase) {
        case ST_INSTANTIATED: return "instantiated";
        case ST_INIT: return "initializationMode";
        case ST_STEP_COMPLETE: return "stepComplete";
        case ST_TERMINATED: return "terminated";
        case ST_ERROR: return "error";
        default: return "unknown";
    }
}

static void log_msg(instance_t *c, fmi2Status status, const char *category, const char *fmt,
                    ...) {
    char buf[512], esc[1024];
    size_t i, j = 0;
    va_list ap;
    if (!c->cb.logger) return;
    if (status == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    for (i = 0; buf[i] && j + 2 < sizeof(esc); i++) {  /* the message is a format string */
        if (buf[i] == '%') esc[j++] = '%';
        esc[j++] = buf[i];
    }
    esc[j] = 0;
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, esc);
}

#define ERR(c, ...) (log_msg((c), fmi2Error, "logStatusError", __VA_ARGS__), fmi2Error)

static int allowed(instance_t *c, int mask, const char *fn) {
    if (!c) return 0;
    if (c->st.phase & mask) return 1;
    log_msg(c, fmi2Error, "logStatusError", "%s: not allowed in state %s", fn,
            state_name(c->st.phase));
    return 0;
}

#define BEGIN(mask, fn)                                                                    \
    instance_t *c = (instance_t *)comp;                                                    \
    if (!allowed(c, (mask), (fn))) return fmi2Error

static void defaults(bwc_state *s) {
    memset(s, 0, sizeof(*s));
    s->magic = BWC_STATE_MAGIC;
    s->phase = ST_INSTANTIATED;
    s->on = BWC_ON_CONTROL;
    s->special = BWC_SPECIAL_CONTROL;
    s->hold = BWC_HOLD_TIME;
    s->dt = BWC_SAMPLE_INTERVAL;
    s->u = s->on;
}

/* ---------------------------------------------------------------- the law */
static int sign_of(double dp) { return dp > 0.0 ? 1 : (dp < 0.0 ? -1 : 0); }

/* one sample with the current inputs: the controller state after sample k, u_k+1 */
static void sample(bwc_state *s) {
    double dp = s->p1 - s->p2;
    if (s->mode == 0) {
        if (s->n_hold > 0.0 && s->s != 0 && dp != 0.0 && sign_of(dp) != s->s) {
            s->mode = 1;
            s->n = s->n_hold;
        }
        if (dp != 0.0) s->s = sign_of(dp);
    } else {
        s->n -= 1.0;
        if (s->n == 0.0) {
            s->mode = 0;
            s->s = sign_of(dp);
        }
    }
    s->u = s->mode == 1 ? s->special : s->on;
}

/* ---------------------------------------------------------------- checks */
static int in_range(double v, double lo, double hi) { return v >= lo && v <= hi; }

static fmi2Status check_parameter(instance_t *c, fmi2ValueReference vr, double v,
                                  const char *fn) {
    switch (vr) {
        case VR_ON:
            if (!(v > 0.0 && v <= BWC_CONTROL_MAX))
                return ERR(c, "%s: on_control = %g: must be in (0, %g] (g_on / pto_conductance "
                           "of the WEC FMU)", fn, v, BWC_CONTROL_MAX);
            return fmi2OK;
        case VR_SPECIAL:
            if (!in_range(v, 0.0, BWC_CONTROL_MAX))
                return ERR(c, "%s: special_control = %g: must be in [0, %g] (0 latching, "
                           "g_max / pto_conductance declutching)", fn, v, BWC_CONTROL_MAX);
            return fmi2OK;
        case VR_HOLD:
            if (!in_range(v, 0.0, BWC_HOLD_MAX))
                return ERR(c, "%s: hold_time = %g s: must be in [0, %g] s", fn, v,
                           BWC_HOLD_MAX);
            return fmi2OK;
        case VR_DT:
            if (!in_range(v, BWC_DT_MIN, BWC_DT_MAX))
                return ERR(c, "%s: sample_interval = %g s: must be in [%g, %g] s", fn, v,
                           BWC_DT_MIN, BWC_DT_MAX);
            return fmi2OK;
        default:
            return ERR(c, "%s: value reference %u is not a parameter", fn, (unsigned)vr);
    }
}

/* An input is sampled by fmi2DoStep: a non-finite value set before the end of
 * initialisation (an importer forwarding a connected output that is not computed yet, e.g.
 * libcosim during initialisation) is kept with a warning, and is an error if it is still
 * there at the first doStep; a finite value out of range is an error at once. */
static fmi2Status check_input(instance_t *c, fmi2ValueReference vr, double v, const char *fn) {
    if (!isfinite(v) && (c->st.phase & (ST_INSTANTIATED | ST_INIT))) {
        log_msg(c, fmi2Warning, "logStatusWarning", "%s: %s = %g Pa before the end of "
                "initialisation: kept, but it must be finite when fmi2DoStep samples it", fn,
                vr == VR_P1 ? "p1" : "p2", v);
        return fmi2Warning;
    }
    if (!in_range(v, -BWC_PRESSURE_MAX, BWC_PRESSURE_MAX))
        return ERR(c, "%s: %s = %g Pa: must be finite and in [%g, %g] Pa", fn,
                   vr == VR_P1 ? "p1" : "p2", v, -BWC_PRESSURE_MAX, BWC_PRESSURE_MAX);
    return fmi2OK;
}

/* N_hold = floor(hold_time / sample_interval + 0.5), within BWC_MAX_SAMPLES */
static fmi2Status hold_samples(instance_t *c, const char *fn) {
    double n = floor(c->st.hold / c->st.dt + 0.5);
    if (!(n <= BWC_MAX_SAMPLES))
        return ERR(c, "%s: hold_time / sample_interval = %g: must be at most %g samples", fn,
                   c->st.hold / c->st.dt, BWC_MAX_SAMPLES);
    c->st.n_hold = n;
    return fmi2OK;
}

/* ---------------------------------------------------------------- common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    BEGIN(ST_ANY, "fmi2SetDebugLogging");
    if (n > 0 && !categories) return ERR(c, "fmi2SetDebugLogging: NULL categories");
    c->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    instance_t *c;
    const char *who = name ? name : "bagwec_controller";
    (void)location; (void)visible;
    if (!cb || !cb->allocateMemory || !cb->freeMemory) return NULL;
    if (type != fmi2CoSimulation) {
        if (cb->logger) cb->logger(cb->componentEnvironment, who, fmi2Error, "logStatusError",
                                   "fmi2Instantiate: a Co-Simulation only FMU (fmuType "
                                   "must be fmi2CoSimulation)");
        return NULL;
    }
    if (!guid || strcmp(guid, BWC_GUID) != 0) {
        if (cb->logger) cb->logger(cb->componentEnvironment, who, fmi2Error, "logStatusError",
                                   "fmi2Instantiate: GUID does not match " BWC_GUID);
        return NULL;
    }
    c = (instance_t *)cb->allocateMemory(1, sizeof(instance_t));
    if (!c) return NULL;
    memset(c, 0, sizeof(*c));
    c->cb = *cb;
    snprintf(c->name, sizeof(c->name), "%s", who);
    c->logging = logging ? 1 : 0;
    defaults(&c->st);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    instance_t *c = (instance_t *)comp;
    fmi2CallbackFreeMemory release;
    if (!c || !allowed(c, ST_ANY, "fmi2FreeInstance")) return;
    release = c->cb.freeMemory;
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    BEGIN(ST_INSTANTIATED, "fmi2SetupExperiment");
    (void)tol_defined; (void)tol;  /* a discrete controller: no tolerance */
    if (!isfinite(start))
        return ERR(c, "fmi2SetupExperiment: startTime = %g: must be finite", start);
    if (stop_defined && !(isfinite(stop) && stop >= start))
        return ERR(c, "fmi2SetupExperiment: stopTime = %g: must be finite and >= startTime "
                   "%g", stop, start);
    c->st.t_start = start;
    c->st.stop_defined = stop_defined ? 1 : 0;
    c->st.t_stop = stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    BEGIN(ST_INSTANTIATED, "fmi2EnterInitializationMode");
    c->st.phase = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    BEGIN(ST_INIT, "fmi2ExitInitializationMode");
    if (hold_samples(c, "fmi2ExitInitializationMode") != fmi2OK) {
        c->st.phase = ST_ERROR;
        return fmi2Error;
    }
    c->st.mode = 0;
    c->st.s = 0;
    c->st.n = 0.0;
    c->st.k = 0.0;
    c->st.u = c->st.on;  /* u_0 = on_control */
    c->st.phase = ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    BEGIN(ST_STEP_COMPLETE, "fmi2Terminate");
    c->st.phase = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    BEGIN(ST_ANY, "fmi2Reset");
    defaults(&c->st);
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    size_t i;
    BEGIN(ST_GET, "fmi2GetReal");
    if (n > 0 && (!vr || !value)) return ERR(c, "fmi2GetReal: NULL array argument");
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_P1: value[i] = c->st.p1; break;
            case VR_P2: value[i] = c->st.p2; break;
            /* in initializationMode the output is u_0 of the parameters set so far */
            case VR_U: value[i] = c->st.phase == ST_INIT ? c->st.on : c->st.u; break;
            case VR_ON: value[i] = c->st.on; break;
            case VR_SPECIAL: value[i] = c->st.special; break;
            case VR_HOLD: value[i] = c->st.hold; break;
            case VR_DT: value[i] = c->st.dt; break;
            default:
                return ERR(c, "fmi2GetReal: unknown value reference %u", (unsigned)vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    size_t i;
    int tunable;
    fmi2Status status = fmi2OK;
    BEGIN(ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE, "fmi2SetReal");
    if (n > 0 && (!vr || !value)) return ERR(c, "fmi2SetReal: NULL array argument");
    tunable = (c->st.phase & (ST_INSTANTIATED | ST_INIT)) != 0;
    /* check all first: a refused call changes nothing */
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_P1: case VR_P2:
                switch (check_input(c, vr[i], value[i], "fmi2SetReal")) {
                    case fmi2OK: break;
                    case fmi2Warning: status = fmi2Warning; break;
                    default: return fmi2Error;
                }
                break;
            case VR_U:
                return ERR(c, "fmi2SetReal: pto_control is an output (value reference %u)",
                           (unsigned)vr[i]);
            case VR_ON: case VR_SPECIAL: case VR_HOLD: case VR_DT:
                if (!tunable)
                    return ERR(c, "fmi2SetReal: value reference %u is a fixed parameter: "
                               "settable only before fmi2ExitInitializationMode (state %s)",
                               (unsigned)vr[i], state_name(c->st.phase));
                if (check_parameter(c, vr[i], value[i], "fmi2SetReal") != fmi2OK)
                    return fmi2Error;
                break;
            default:
                return ERR(c, "fmi2SetReal: unknown value reference %u", (unsigned)vr[i]);
        }
    }
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_P1: c->st.p1 = value[i]; break;
            case VR_P2: c->st.p2 = value[i]; break;
            case VR_ON: c->st.on = c->st.u = value[i]; break;  /* u_0 = on_control */
            case VR_SPECIAL: c->st.special = value[i]; break;
            case VR_HOLD: c->st.hold = value[i]; break;
            default: c->st.dt = value[i]; break;
        }
    }
    return status;
}

static fmi2Status no_variables(instance_t *c, size_t n, const char *fn, const char *kind) {
    if (n == 0) return fmi2OK;
    return ERR(c, "%s: the FMU has no %s variables", fn, kind);
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    BEGIN(ST_GET, "fmi2GetInteger");
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2GetInteger", "Integer");
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    BEGIN(ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE, "fmi2SetInteger");
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2SetInteger", "Integer");
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    BEGIN(ST_GET, "fmi2GetBoolean");
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2GetBoolean", "Boolean");
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    BEGIN(ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE, "fmi2SetBoolean");
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2SetBoolean", "Boolean");
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    BEGIN(ST_GET, "fmi2GetString");
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2GetString", "String");
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    BEGIN(ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE, "fmi2SetString");
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2SetString", "String");
}

/* ---------------------------------------------------------------- FMU state */
static int state_valid(const bwc_state *s) {
    return s->magic == BWC_STATE_MAGIC
           && (s->phase == ST_INSTANTIATED || s->phase == ST_INIT
               || s->phase == ST_STEP_COMPLETE || s->phase == ST_TERMINATED
               || s->phase == ST_ERROR)
           && s->on > 0.0 && s->on <= BWC_CONTROL_MAX && in_range(s->special, 0.0,
                                                                   BWC_CONTROL_MAX)
           && in_range(s->hold, 0.0, BWC_HOLD_MAX) && in_range(s->dt, BWC_DT_MIN, BWC_DT_MAX)
           && ((in_range(s->p1, -BWC_PRESSURE_MAX, BWC_PRESSURE_MAX)
                && in_range(s->p2, -BWC_PRESSURE_MAX, BWC_PRESSURE_MAX))
               || (s->phase & (ST_INSTANTIATED | ST_INIT)))
           && (s->mode == 0 || s->mode == 1) && s->s >= -1 && s->s <= 1
           && in_range(s->n, 0.0, BWC_MAX_SAMPLES) && in_range(s->n_hold, 0.0, BWC_MAX_SAMPLES)
           && isfinite(s->t_start) && in_range(s->k, 0.0, BWC_MAX_SAMPLES)
           && (s->u == s->on || s->u == s->special);
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN(ST_ANY, "fmi2GetFMUstate");
    if (!state) return ERR(c, "fmi2GetFMUstate: state is NULL");
    if (!*state) *state = c->cb.allocateMemory(1, sizeof(bwc_state));
    if (!*state) return ERR(c, "fmi2GetFMUstate: out of memory");
    memcpy(*state, &c->st, sizeof(bwc_state));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    BEGIN(ST_ANY, "fmi2SetFMUstate");
    if (!state) return ERR(c, "fmi2SetFMUstate: state is NULL");
    if (!state_valid((const bwc_state *)state))
        return ERR(c, "fmi2SetFMUstate: not a state of this FMU");
    memcpy(&c->st, state, sizeof(bwc_state));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN(ST_ANY, "fmi2FreeFMUstate");
    if (!state) return ERR(c, "fmi2FreeFMUstate: state is NULL");
    if (*state) c->cb.freeMemory(*state);
    *state = NULL;
    return fmi2OK;
}

/* serialised: the GUID (64 bytes, NUL padded), the state, an FNV-1a checksum of both */
#define BWC_SER_GUID 64
#define BWC_SER_SIZE (BWC_SER_GUID + sizeof(bwc_state) + sizeof(unsigned long long))

static unsigned long long fnv1a(const unsigned char *p, size_t n) {
    unsigned long long h = 1469598103934665603ULL;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ULL; }
    return h;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    BEGIN(ST_ANY, "fmi2SerializedFMUstateSize");
    if (!state || !size) return ERR(c, "fmi2SerializedFMUstateSize: NULL argument");
    *size = BWC_SER_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    unsigned char *b = (unsigned char *)bytes;
    unsigned long long sum;
    BEGIN(ST_ANY, "fmi2SerializeFMUstate");
    if (!state || !bytes) return ERR(c, "fmi2SerializeFMUstate: NULL argument");
    if (size < BWC_SER_SIZE)
        return ERR(c, "fmi2SerializeFMUstate: buffer of %lu bytes too small (%lu needed)",
                   (unsigned long)size, (unsigned long)BWC_SER_SIZE);
    memset(b, 0, BWC_SER_GUID);
    strncpy((char *)b, BWC_GUID, BWC_SER_GUID - 1);
    memcpy(b + BWC_SER_GUID, state, sizeof(bwc_state));
    sum = fnv1a(b, BWC_SER_GUID + sizeof(bwc_state));
    memcpy(b + BWC_SER_GUID + sizeof(bwc_state), &sum, sizeof(sum));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    const unsigned char *b = (const unsigned char *)bytes;
    char guid[BWC_SER_GUID];
    unsigned long long sum;
    bwc_state s;
    BEGIN(ST_ANY, "fmi2DeSerializeFMUstate");
    if (!bytes || !state) return ERR(c, "fmi2DeSerializeFMUstate: NULL argument");
    if (size != BWC_SER_SIZE)
        return ERR(c, "fmi2DeSerializeFMUstate: %lu bytes, a state of this FMU has %lu",
                   (unsigned long)size, (unsigned long)BWC_SER_SIZE);
    memcpy(guid, b, BWC_SER_GUID);
    guid[BWC_SER_GUID - 1] = 0;
    if (strcmp(guid, BWC_GUID) != 0)
        return ERR(c, "fmi2DeSerializeFMUstate: the state is one of another FMU (GUID %s; "
                   "this FMU is %s)", guid, BWC_GUID);
    memcpy(&sum, b + BWC_SER_GUID + sizeof(bwc_state), sizeof(sum));
    if (sum != fnv1a(b, BWC_SER_GUID + sizeof(bwc_state)))
        return ERR(c, "fmi2DeSerializeFMUstate: corrupt state (checksum mismatch)");
    memcpy(&s, b + BWC_SER_GUID, sizeof(s));
    if (!state_valid(&s)) return ERR(c, "fmi2DeSerializeFMUstate: corrupt state (values)");
    if (!*state) *state = c->cb.allocateMemory(1, sizeof(bwc_state));
    if (!*state) return ERR(c, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(*state, &s, sizeof(s));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference unk[],
                                        size_t n_unk, const fmi2ValueReference known[],
                                        size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
    BEGIN(ST_ANY, "fmi2GetDirectionalDerivative");
    (void)unk; (void)n_unk; (void)known; (void)n_known; (void)dv_known; (void)dv_unknown;
    return ERR(c, "fmi2GetDirectionalDerivative: not provided (a discrete controller; "
               "providesDirectionalDerivative is false)");
}

/* ---------------------------------------------------------------- Model Exchange: none */
#define NOT_ME(fn)                                                                          \
    instance_t *c = (instance_t *)comp;                                                     \
    if (!c) return fmi2Error;                                                               \
    return ERR(c, fn ": a Co-Simulation only FMU (no Model Exchange)")

fmi2Status fmi2EnterEventMode(fmi2Component comp) { NOT_ME("fmi2EnterEventMode"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    (void)info;
    NOT_ME("fmi2NewDiscreteStates");
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    NOT_ME("fmi2EnterContinuousTimeMode");
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean no_set_prior,
                                       fmi2Boolean *enter_event, fmi2Boolean *terminate) {
    (void)no_set_prior; (void)enter_event; (void)terminate;
    NOT_ME("fmi2CompletedIntegratorStep");
}
fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real t) { (void)t; NOT_ME("fmi2SetTime"); }
fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t n) {
    (void)x; (void)n;
    NOT_ME("fmi2SetContinuousStates");
}
fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t n) {
    (void)dx; (void)n;
    NOT_ME("fmi2GetDerivatives");
}
fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real g[], size_t n) {
    (void)g; (void)n;
    NOT_ME("fmi2GetEventIndicators");
}
fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t n) {
    (void)x; (void)n;
    NOT_ME("fmi2GetContinuousStates");
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[], size_t n) {
    (void)x; (void)n;
    NOT_ME("fmi2GetNominalsOfContinuousStates");
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    BEGIN(ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE, "fmi2SetRealInputDerivatives");
    (void)vr; (void)order; (void)value;
    if (n == 0) return fmi2OK;
    return ERR(c, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs is "
               "false: the inputs are sampled at the communication points)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
    BEGIN(ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR, "fmi2GetRealOutputDerivatives");
    (void)vr; (void)order; (void)value;
    if (n == 0) return fmi2OK;
    return ERR(c, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder 0)");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    double now, tol;
    BEGIN(ST_STEP_COMPLETE, "fmi2DoStep");
    (void)no_prior;
    tol = BWC_STEP_TOL * c->st.dt;
    now = c->st.t_start + c->st.k * c->st.dt;
    if (!isfinite(t) || !isfinite(h))
        return ERR(c, "fmi2DoStep: currentCommunicationPoint = %g, step = %g: must be "
                   "finite", t, h);
    if (fabs(h - c->st.dt) > tol)
        return ERR(c, "fmi2DoStep: communication step %.17g s differs from sample_interval "
                   "%.17g s: every step must be one sample of the controller", h, c->st.dt);
    if (fabs(t - now) > tol)
        return ERR(c, "fmi2DoStep: currentCommunicationPoint %.17g s: the FMU is at %.17g s "
                   "(startTime + %.0f sample_interval)", t, now, c->st.k);
    if (c->st.stop_defined && t + h > c->st.t_stop + tol)
        return ERR(c, "fmi2DoStep: the step to %.17g s passes stopTime %.17g s", t + h,
                   c->st.t_stop);
    if (!isfinite(c->st.p1) || !isfinite(c->st.p2))
        return ERR(c, "fmi2DoStep: the inputs p1 = %g Pa, p2 = %g Pa sampled at %.17g s: must "
                   "be finite", c->st.p1, c->st.p2, t);
    if (c->st.k + 1.0 > BWC_MAX_SAMPLES)
        return ERR(c, "fmi2DoStep: more than %g samples", BWC_MAX_SAMPLES);
    sample(&c->st);
    c->st.k += 1.0;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    BEGIN(ST_STEP_COMPLETE, "fmi2CancelStep");
    return ERR(c, "fmi2CancelStep: no asynchronous step to cancel (fmi2DoStep is "
               "synchronous)");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    BEGIN(ST_STEP_COMPLETE | ST_TERMINATED, "fmi2GetStatus");
    if (s != fmi2DoStepStatus || !value)
        return ERR(c, "fmi2GetStatus: only fmi2DoStepStatus, with a value pointer");
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    BEGIN(ST_STEP_COMPLETE | ST_TERMINATED, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || !value)
        return ERR(c, "fmi2GetRealStatus: only fmi2LastSuccessfulTime, with a value pointer");
    *value = c->st.t_start + c->st.k * c->st.dt;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *v) {
    BEGIN(ST_STEP_COMPLETE | ST_TERMINATED, "fmi2GetIntegerStatus");
    (void)s; (void)v;
    return ERR(c, "fmi2GetIntegerStatus: not supported");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    BEGIN(ST_STEP_COMPLETE | ST_TERMINATED, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated || !v)
        return ERR(c, "fmi2GetBooleanStatus: only fmi2Terminated, with a value pointer");
    *v = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *v) {
    BEGIN(ST_STEP_COMPLETE | ST_TERMINATED, "fmi2GetStringStatus");
    (void)s; (void)v;
    return ERR(c, "fmi2GetStringStatus: not supported");
}
