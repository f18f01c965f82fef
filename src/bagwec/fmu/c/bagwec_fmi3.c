/* FMI 3.0 Model Exchange + Co-Simulation front-end of the bagwec device model.
 *
 * Thin, like bagwec_fmi2.c and written over the same model interface (bagwec_model.h,
 * bagwec_step.h): every function checks the FMI 3.0 state machine first (the table
 * `allowed` below) and returns fmi3Error with a logged message naming the function and the
 * state if the call is illegal. Value references are those of FMI 2 (bagwec.fmu.description
 * .VR); `time` (value reference 0) is the independent variable. Memory: calloc and free
 * (FMI 3 has no memory callbacks). Source-code FMUs may be built with FMI3_FUNCTION_PREFIX
 * (fmi3Functions.h prefixes the names). Validity limits: in Model Exchange they are the
 * event indicators (the local variables limit_<name>, value references from BW_VR_LIM0, read
 * here), needsCompletedIntegratorStep is declared, and fmi3CompletedIntegratorStep /
 * fmi3UpdateDiscreteStates return terminateSimulation when one is left; fmi3DoStep returns fmi3OK with
 * terminateSimulation, lastSuccessfulTime = the end of the last internal step inside the
 * limits (the FMU state is kept there) and earlyReturn when that is before the end of the
 * communication step and the importer allowed early return (mightReturnEarlyFromDoStep).
 * Not provided: Co-Simulation event mode, intermediate update, clocks,
 * Scheduled Execution, adjoint derivatives, variable types other than Float64 and Int32.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "bagwec_model.h"
#include "bagwec_step.h"

/* ---------------------------------------------------------------- state machine */
/* The states of FMI 3.0 this FMU can be in, one bit each: Model Exchange goes through
 * Instantiated, InitializationMode, EventMode and ContinuousTimeMode, Co-Simulation (without
 * event mode) through Instantiated, InitializationMode and StepMode. ERROR follows a failed
 * fmi3ExitInitializationMode (only the getters, the FMU state functions, fmi3Reset and
 * fmi3FreeInstance are left); an invalid value refused by a setter leaves the state as it is.
 * ConfigurationMode, ClockActivationMode, StepDiscarded and IntermediateUpdateMode never
 * occur (no structural parameters, clocks, discarded steps or intermediate update). */
enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT = 1 << 1,
    ST_EVENT = 1 << 2,
    ST_CONTINUOUS = 1 << 3,
    ST_STEP = 1 << 4,
    ST_TERMINATED = 1 << 5,
    ST_ERROR = 1 << 6
};

static const char *state_name(int state) {
    switch (state) {
        case ST_INSTANTIATED: return "Instantiated";
        case ST_INIT: return "InitializationMode";
        case ST_EVENT: return "EventMode";
        case ST_CONTINUOUS: return "ContinuousTimeMode";
        case ST_STEP: return "StepMode";
        case ST_TERMINATED: return "Terminated";
        case ST_ERROR: return "error (failed initialisation)";
        default: return "unknown";
    }
}

#define ME_ANY (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR)
#define CS_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_TERMINATED | ST_ERROR)
/* variables readable (in the error state for debugging) */
#define ME_GET (ST_INIT | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR)
#define CS_GET (ST_INIT | ST_STEP | ST_TERMINATED | ST_ERROR)
/* Float64 may be set (parameters before the end of initialisation, continuous inputs and
 * states also later: the model checks which variable when); other types: discrete inputs,
 * not in ContinuousTimeMode */
#define ME_SET_FLOAT (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONTINUOUS)
#define CS_SET_FLOAT (ST_INSTANTIATED | ST_INIT | ST_STEP)
#define ME_SET (ST_INSTANTIATED | ST_INIT | ST_EVENT)
#define CS_SET CS_SET_FLOAT

typedef enum {
    F_SetDebugLogging, F_FreeInstance, F_EnterInitializationMode, F_ExitInitializationMode,
    F_EnterEventMode, F_Terminate, F_Reset, F_GetFloat64, F_SetFloat64, F_GetInt32, F_SetInt32,
    F_GetOther, F_SetOther, F_GetBinary, F_SetBinary, F_GetClock, F_SetClock, F_Intervals,
    F_GetNumberOfVariableDependencies, F_GetVariableDependencies, F_GetFMUState,
    F_SetFMUState, F_FreeFMUState, F_SerializedFMUStateSize, F_SerializeFMUState,
    F_DeserializeFMUState, F_GetDirectionalDerivative, F_GetAdjointDerivative,
    F_EnterConfigurationMode, F_ExitConfigurationMode, F_EvaluateDiscreteStates,
    F_UpdateDiscreteStates, F_EnterContinuousTimeMode, F_CompletedIntegratorStep, F_SetTime,
    F_SetContinuousStates, F_GetContinuousStateDerivatives, F_GetEventIndicators,
    F_GetContinuousStates, F_GetNominalsOfContinuousStates, F_GetNumberOfEventIndicators,
    F_GetNumberOfContinuousStates, F_EnterStepMode, F_GetOutputDerivatives, F_DoStep,
    F_ActivateModelPartition, N_FUNCTIONS
} function_t;

/* The states in which each function may be called, for a Model Exchange and for a
 * Co-Simulation instance (0: never). fmi3GetVersion and the fmi3Instantiate* functions
 * take no instance: they are allowed before any instance exists. Functions the FMU does
 * not support are allowed where the standard allows them and then refuse the call
 * themselves. The row of the getters and setters of the other types (Float32, Int8 ...,
 * Boolean, String) is shared; their names come from the caller. */
static const struct {
    const char *name;
    int me, cs;
} allowed[N_FUNCTIONS] = {
    [F_SetDebugLogging] = {"fmi3SetDebugLogging", ME_ANY, CS_ANY},
    [F_FreeInstance] = {"fmi3FreeInstance", ME_ANY, CS_ANY},
    [F_EnterInitializationMode] = {"fmi3EnterInitializationMode", ST_INSTANTIATED,
                                   ST_INSTANTIATED},
    [F_ExitInitializationMode] = {"fmi3ExitInitializationMode", ST_INIT, ST_INIT},
    [F_EnterEventMode] = {"fmi3EnterEventMode", ST_CONTINUOUS, 0},  /* CS: no event mode */
    [F_Terminate] = {"fmi3Terminate", ST_EVENT | ST_CONTINUOUS, ST_STEP},
    [F_Reset] = {"fmi3Reset", ME_ANY, CS_ANY},
    [F_GetFloat64] = {"fmi3GetFloat64", ME_GET, CS_GET},
    [F_SetFloat64] = {"fmi3SetFloat64", ME_SET_FLOAT, CS_SET_FLOAT},
    [F_GetInt32] = {"fmi3GetInt32", ME_GET, CS_GET},
    [F_SetInt32] = {"fmi3SetInt32", ME_SET, CS_SET},
    [F_GetOther] = {"fmi3Get<type>", ME_GET, CS_GET},
    [F_SetOther] = {"fmi3Set<type>", ME_SET, CS_SET},
    [F_GetBinary] = {"fmi3GetBinary", ME_GET, CS_GET},
    [F_SetBinary] = {"fmi3SetBinary", ME_SET, CS_SET},
    [F_GetClock] = {"fmi3GetClock", ST_EVENT, 0},
    [F_SetClock] = {"fmi3SetClock", ST_EVENT, 0},
    [F_Intervals] = {"fmi3Get/SetInterval/Shift", ME_ANY, CS_ANY},
    [F_GetNumberOfVariableDependencies] = {"fmi3GetNumberOfVariableDependencies", ME_ANY,
                                           CS_ANY},
    [F_GetVariableDependencies] = {"fmi3GetVariableDependencies", ME_ANY, CS_ANY},
    [F_GetFMUState] = {"fmi3GetFMUState", ME_ANY, CS_ANY},
    [F_SetFMUState] = {"fmi3SetFMUState", ME_ANY, CS_ANY},
    [F_FreeFMUState] = {"fmi3FreeFMUState", ME_ANY, CS_ANY},
    [F_SerializedFMUStateSize] = {"fmi3SerializedFMUStateSize", ME_ANY, CS_ANY},
    [F_SerializeFMUState] = {"fmi3SerializeFMUState", ME_ANY, CS_ANY},
    [F_DeserializeFMUState] = {"fmi3DeserializeFMUState", ME_ANY, CS_ANY},
    [F_GetDirectionalDerivative] = {"fmi3GetDirectionalDerivative", ME_GET, CS_GET},
    [F_GetAdjointDerivative] = {"fmi3GetAdjointDerivative", ME_GET, CS_GET},
    [F_EnterConfigurationMode] = {"fmi3EnterConfigurationMode", ST_INSTANTIATED,
                                  ST_INSTANTIATED | ST_STEP},
    [F_ExitConfigurationMode] = {"fmi3ExitConfigurationMode", 0, 0},
    [F_EvaluateDiscreteStates] = {"fmi3EvaluateDiscreteStates", ST_EVENT | ST_CONTINUOUS,
                                  ST_STEP},
    [F_UpdateDiscreteStates] = {"fmi3UpdateDiscreteStates", ST_EVENT, 0},
    /* Model Exchange only */
    [F_EnterContinuousTimeMode] = {"fmi3EnterContinuousTimeMode", ST_EVENT, 0},
    [F_CompletedIntegratorStep] = {"fmi3CompletedIntegratorStep", ST_CONTINUOUS, 0},
    [F_SetTime] = {"fmi3SetTime", ST_EVENT | ST_CONTINUOUS, 0},
    [F_SetContinuousStates] = {"fmi3SetContinuousStates", ST_CONTINUOUS, 0},
    [F_GetContinuousStateDerivatives] = {"fmi3GetContinuousStateDerivatives", ME_GET, 0},
    [F_GetEventIndicators] = {"fmi3GetEventIndicators", ME_GET, 0},
    [F_GetContinuousStates] = {"fmi3GetContinuousStates", ME_GET, 0},
    [F_GetNominalsOfContinuousStates] = {"fmi3GetNominalsOfContinuousStates", ME_GET, 0},
    [F_GetNumberOfEventIndicators] = {"fmi3GetNumberOfEventIndicators", ME_ANY, CS_ANY},
    [F_GetNumberOfContinuousStates] = {"fmi3GetNumberOfContinuousStates", ME_ANY, CS_ANY},
    /* Co-Simulation only */
    [F_EnterStepMode] = {"fmi3EnterStepMode", 0, ST_EVENT},  /* never: no event mode */
    [F_GetOutputDerivatives] = {"fmi3GetOutputDerivatives", 0, ST_STEP | ST_TERMINATED},
    [F_DoStep] = {"fmi3DoStep", 0, ST_STEP},
    [F_ActivateModelPartition] = {"fmi3ActivateModelPartition", 0, 0},
};

typedef struct {
    bw_model m;  /* m.s.phase holds the state (saved and restored with the FMU state) */
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    int model_exchange;
    int early_return_allowed;  /* earlyReturnAllowed of fmi3InstantiateCoSimulation */
    /* fmi3DoStep holds back the limit message of a whole communication step while it may
     * still locate the limit internal step by internal step (see fmi3DoStep) */
    int hold_limits, held;
    fmi3Status held_status;
    char held_message[512];
} instance_t;

static void log_sink(void *env, bw_status status, const char *category, const char *message) {
    instance_t *c = (instance_t *)env;
    if (c->hold_limits && strcmp(category, "logLimits") == 0) {
        c->held = 1;
        c->held_status = (fmi3Status)status;
        snprintf(c->held_message, sizeof(c->held_message), "%s", message);
        return;
    }
    c->log(c->env, (fmi3Status)status, category, message);
}

static fmi3Status status3(bw_status s) {
    switch (s) {
        case BW_OK: return fmi3OK;
        case BW_WARNING: return fmi3Warning;
        case BW_DISCARD: return fmi3Discard;
        case BW_ERROR: return fmi3Error;
        default: return fmi3Fatal;
    }
}

/* may function f (name: its name) be called now? If not, log why. */
static int allowed_now(instance_t *c, function_t f, const char *name) {
    int mask;
    if (!c) return 0;
    mask = c->model_exchange ? allowed[f].me : allowed[f].cs;
    if (c->m.s.phase & mask) return 1;
    bw_model_error(&c->m, "%s: not allowed in state %s of a %s instance", name,
                   state_name(c->m.s.phase),
                   c->model_exchange ? "Model Exchange" : "Co-Simulation");
    return 0;
}

#define BEGIN(F)                                                                           \
    instance_t *c = (instance_t *)instance;                                                \
    if (!allowed_now(c, F_##F, allowed[F_##F].name)) return fmi3Error

static fmi3Status refuse(instance_t *c, const char *fn, const char *why) {
    return status3(bw_model_error(&c->m, "%s: %s", fn, why));
}

/* getters and setters: nValues == nValueReferences (scalar variables only), arrays given */
static int scalar_arrays(instance_t *c, const char *fn, size_t n, size_t n_values,
                         const void *vr, const void *values) {
    if (n_values != n) {
        bw_model_error(&c->m, "%s: nValues = %lu, nValueReferences = %lu: the variables are "
                       "scalars", fn, (unsigned long)n_values, (unsigned long)n);
        return 0;
    }
    if (n > 0 && (!vr || !values)) {
        bw_model_error(&c->m, "%s: NULL array argument", fn);
        return 0;
    }
    return 1;
}

static fmi3Instance instantiate(fmi3String token, fmi3Boolean logging,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                int model_exchange) {
    instance_t *c;
    if (!bw_model_token_matches(token)) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiationToken does not match "
                     BW_GUID);
        return NULL;
    }
    c = (instance_t *)calloc(1, sizeof(instance_t));
    if (!c) {
        if (log) log(env, fmi3Error, "logStatusError", "out of memory");
        return NULL;
    }
    c->log = log;
    c->env = env;
    c->model_exchange = model_exchange;
    bw_model_init(&c->m, calloc, free, log ? log_sink : NULL, c, logging ? 1 : 0);
    c->m.s.phase = ST_INSTANTIATED;
    return c;
}

/* ---------------------------------------------------------------- common functions */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean on, size_t n,
                               const fmi3String categories[]) {
    BEGIN(SetDebugLogging);
    (void)n; (void)categories;  /* categories: all or none */
    c->m.logging = on ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                          fmi3String resource, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log) {
    (void)name; (void)resource; (void)visible;
    return instantiate(token, logging, env, log, 1);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token,
                                         fmi3String resource, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean event_mode,
                                         fmi3Boolean early_return,
                                         const fmi3ValueReference required[], size_t n_required,
                                         fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    instance_t *c;
    (void)name; (void)resource; (void)visible; (void)required;
    (void)update;  /* no intermediate update */
    if (event_mode || n_required) {
        if (log) log(env, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: event "
                     "mode and intermediate variables are not supported");
        return NULL;
    }
    c = (instance_t *)instantiate(token, logging, env, log, 0);
    if (c) c->early_return_allowed = early_return ? 1 : 0;
    return c;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String resource, fmi3Boolean visible,
    fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
    fmi3ClockUpdateCallback clock, fmi3LockPreemptionCallback lock,
    fmi3UnlockPreemptionCallback unlock) {
    (void)name; (void)token; (void)resource; (void)visible; (void)logging; (void)clock;
    (void)lock; (void)unlock;
    if (log) log(env, fmi3Error, "logStatusError", "Scheduled Execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    instance_t *c = (instance_t *)instance;
    if (!c || !allowed_now(c, F_FreeInstance, allowed[F_FreeInstance].name)) return;
    bw_model_release(&c->m);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tol_defined,
                                       fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stop_defined, fmi3Float64 stop) {
    BEGIN(EnterInitializationMode);
    (void)tol_defined; (void)tol;  /* fixed-step / importer */
    bw_model_set_start_time(&c->m, start);
    bw_model_set_stop_time(&c->m, stop_defined, stop);
    c->m.s.phase = ST_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN(ExitInitializationMode);
    if (bw_model_initialise(&c->m) != BW_OK
        || (!c->model_exchange && bw_step_prepare(&c->m) != BW_OK)) {
        c->m.s.phase = ST_ERROR;
        return fmi3Error;
    }
    c->m.s.phase = c->model_exchange ? ST_EVENT : ST_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    BEGIN(EnterEventMode);
    c->m.s.phase = ST_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN(Terminate);
    c->m.s.phase = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN(Reset);
    bw_model_reset(&c->m);
    c->m.s.phase = ST_INSTANTIATED;
    return fmi3OK;
}

/* ---------------------------------------------------------------- get / set */
/* value reference of a variable limit_<name>: FMI 3 has event indicators as variables */
static int is_limit_vr(fmi3ValueReference vr) {
    return vr >= (fmi3ValueReference)BW_VR_LIM0
        && vr < (fmi3ValueReference)(BW_VR_LIM0 + BW_NLIM);
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 values[], size_t n_values) {
    size_t i;
    int limits = 0;
    BEGIN(GetFloat64);
    if (!scalar_arrays(c, "fmi3GetFloat64", n, n_values, vr, values)) return fmi3Error;
    for (i = 0; i < n; i++) limits |= is_limit_vr(vr[i]);
    if (!limits) return status3(bw_model_get_real(&c->m, vr, n, values, "fmi3GetFloat64"));
    {   /* the variables limit_<name> (the event indicators) among them */
        double g[BW_NLIM];
        bw_status st = bw_model_get_event_indicators(&c->m, g, BW_NLIM, "fmi3GetFloat64");
        for (i = 0; i < n && st < BW_ERROR; i++) {
            bw_status si = BW_OK;
            if (is_limit_vr(vr[i])) values[i] = g[vr[i] - BW_VR_LIM0];
            else si = bw_model_get_real(&c->m, &vr[i], 1, &values[i], "fmi3GetFloat64");
            if (si > st) st = si;
        }
        return status3(st);
    }
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 values[], size_t n_values) {
    BEGIN(SetFloat64);
    if (!scalar_arrays(c, "fmi3SetFloat64", n, n_values, vr, values)) return fmi3Error;
    return status3(bw_model_set_real(&c->m, vr, n, values,
                                     (c->m.s.phase & (ST_INSTANTIATED | ST_INIT)) != 0,
                                     "fmi3SetFloat64"));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Int32 values[], size_t n_values) {
    BEGIN(GetInt32);
    if (!scalar_arrays(c, "fmi3GetInt32", n, n_values, vr, values)) return fmi3Error;
    return status3(bw_model_get_integer(&c->m, vr, n, values, "fmi3GetInt32"));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Int32 values[], size_t n_values) {
    BEGIN(SetInt32);
    if (!scalar_arrays(c, "fmi3SetInt32", n, n_values, vr, values)) return fmi3Error;
    return status3(bw_model_set_integer(&c->m, vr, n, values,
                                        (c->m.s.phase & (ST_INSTANTIATED | ST_INIT)) != 0,
                                        "fmi3SetInt32"));
}

/* variable types the FMU does not have: an error unless nothing is asked */
#define NO_VARIABLES(fn, row, ctype)                                                       \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,        \
                  ctype values[], size_t n_values) {                                       \
        instance_t *c = (instance_t *)instance;                                            \
        if (!allowed_now(c, row, #fn)) return fmi3Error;                                   \
        (void)vr; (void)values; (void)n_values;                                            \
        if (n == 0) return fmi3OK;                                                         \
        return refuse(c, #fn, "the FMU has no variables of this type");                    \
    }
NO_VARIABLES(fmi3GetFloat32, F_GetOther, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, F_GetOther, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, F_GetOther, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, F_GetOther, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, F_GetOther, fmi3UInt16)
NO_VARIABLES(fmi3GetUInt32, F_GetOther, fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, F_GetOther, fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, F_GetOther, fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, F_GetOther, fmi3Boolean)
NO_VARIABLES(fmi3GetString, F_GetOther, fmi3String)
NO_VARIABLES(fmi3SetFloat32, F_SetOther, const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, F_SetOther, const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, F_SetOther, const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, F_SetOther, const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, F_SetOther, const fmi3UInt16)
NO_VARIABLES(fmi3SetUInt32, F_SetOther, const fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, F_SetOther, const fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, F_SetOther, const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, F_SetOther, const fmi3Boolean)
NO_VARIABLES(fmi3SetString, F_SetOther, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         size_t sizes[], fmi3Binary values[], size_t n_values) {
    BEGIN(GetBinary);
    (void)vr; (void)sizes; (void)values; (void)n_values;
    return n == 0 ? fmi3OK : refuse(c, "fmi3GetBinary", "the FMU has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary values[], size_t n_values) {
    BEGIN(SetBinary);
    (void)vr; (void)sizes; (void)values; (void)n_values;
    return n == 0 ? fmi3OK : refuse(c, "fmi3SetBinary", "the FMU has no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Clock values[]) {
    BEGIN(GetClock);
    (void)vr; (void)values;
    return n == 0 ? fmi3OK : refuse(c, "fmi3GetClock", "the FMU has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock values[]) {
    BEGIN(SetClock);
    (void)vr; (void)values;
    return n == 0 ? fmi3OK : refuse(c, "fmi3SetClock", "the FMU has no clocks");
}

/* the interval and shift functions of clocks (the FMU has none) */
#define BEGIN_CLOCK(fn)                                                                    \
    instance_t *c = (instance_t *)instance;                                                \
    if (!allowed_now(c, F_Intervals, #fn)) return fmi3Error;                               \
    (void)vr; (void)n

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t n, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    BEGIN_CLOCK(fmi3GetIntervalDecimal);
    (void)intervals; (void)qualifiers;
    return refuse(c, "fmi3GetIntervalDecimal", "the FMU has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t n, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    BEGIN_CLOCK(fmi3GetIntervalFraction);
    (void)counters; (void)resolutions; (void)qualifiers;
    return refuse(c, "fmi3GetIntervalFraction", "the FMU has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               fmi3Float64 shifts[]) {
    BEGIN_CLOCK(fmi3GetShiftDecimal);
    (void)shifts;
    return refuse(c, "fmi3GetShiftDecimal", "the FMU has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    BEGIN_CLOCK(fmi3GetShiftFraction);
    (void)counters; (void)resolutions;
    return refuse(c, "fmi3GetShiftFraction", "the FMU has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t n, const fmi3Float64 intervals[]) {
    BEGIN_CLOCK(fmi3SetIntervalDecimal);
    (void)intervals;
    return refuse(c, "fmi3SetIntervalDecimal", "the FMU has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t n, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    BEGIN_CLOCK(fmi3SetIntervalFraction);
    (void)counters; (void)resolutions;
    return refuse(c, "fmi3SetIntervalFraction", "the FMU has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[]) {
    BEGIN_CLOCK(fmi3SetShiftDecimal);
    (void)shifts;
    return refuse(c, "fmi3SetShiftDecimal", "the FMU has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    BEGIN_CLOCK(fmi3SetShiftFraction);
    (void)counters; (void)resolutions;
    return refuse(c, "fmi3SetShiftFraction", "the FMU has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr,
                                               size_t *n) {
    BEGIN(GetNumberOfVariableDependencies);
    (void)vr; (void)n;
    return refuse(c, "fmi3GetNumberOfVariableDependencies", "not supported (dense)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t idx_dep[], fmi3ValueReference independents[],
                                       size_t idx_ind[], fmi3DependencyKind kinds[],
                                       size_t n) {
    BEGIN(GetVariableDependencies);
    (void)dependent; (void)idx_dep; (void)independents; (void)idx_ind; (void)kinds; (void)n;
    return refuse(c, "fmi3GetVariableDependencies", "not supported (dense)");
}

/* ---------------------------------------------------------------- FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    BEGIN(GetFMUState);
    if (!state) return refuse(c, "fmi3GetFMUState", "state is NULL");
    return status3(bw_model_get_fmu_state(&c->m, state, "fmi3GetFMUState"));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    BEGIN(SetFMUState);
    /* the state holds the interface state: it must be one of this kind of instance */
    if (state && !(((const bw_snapshot *)state)->phase & (c->model_exchange ? ME_ANY : CS_ANY)))
        return refuse(c, "fmi3SetFMUState", c->model_exchange
                      ? "the state is one of a Co-Simulation instance"
                      : "the state is one of a Model Exchange instance");
    return status3(bw_model_set_fmu_state(&c->m, state, "fmi3SetFMUState"));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    BEGIN(FreeFMUState);
    bw_model_free_fmu_state(&c->m, state);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state,
                                      size_t *size) {
    BEGIN(SerializedFMUStateSize);
    (void)state;  /* every state has the same size */
    if (!size) return refuse(c, "fmi3SerializedFMUStateSize", "size is NULL");
    *size = bw_model_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size) {
    BEGIN(SerializeFMUState);
    return status3(bw_model_serialize(&c->m, state, bytes, size, "fmi3SerializeFMUState"));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state) {
    BEGIN(DeserializeFMUState);
    if (!bytes || !state) return refuse(c, "fmi3DeserializeFMUState", "NULL argument");
    return status3(bw_model_deserialize(&c->m, bytes, size, state, "fmi3DeserializeFMUState"));
}

/* ---------------------------------------------------------------- derivatives */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unk[],
                                        size_t n_unk, const fmi3ValueReference known[],
                                        size_t n_known, const fmi3Float64 seed[],
                                        size_t n_seed, fmi3Float64 sens[], size_t n_sens) {
    BEGIN(GetDirectionalDerivative);
    if (n_seed != n_known || n_sens != n_unk)
        return refuse(c, "fmi3GetDirectionalDerivative", "scalar variables only");
    if ((n_unk > 0 && (!unk || !sens)) || (n_known > 0 && (!known || !seed)))
        return refuse(c, "fmi3GetDirectionalDerivative", "NULL argument");
    return status3(bw_model_directional_derivative(&c->m, unk, n_unk, known, n_known, seed,
                                                   sens, "fmi3GetDirectionalDerivative"));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unk[],
                                    size_t n_unk, const fmi3ValueReference known[],
                                    size_t n_known, const fmi3Float64 seed[], size_t n_seed,
                                    fmi3Float64 sens[], size_t n_sens) {
    BEGIN(GetAdjointDerivative);
    (void)unk; (void)n_unk; (void)known; (void)n_known; (void)seed; (void)n_seed; (void)sens;
    (void)n_sens;
    return refuse(c, "fmi3GetAdjointDerivative", "not supported");
}

/* ---------------------------------------------------------------- configuration, events */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    BEGIN(EnterConfigurationMode);
    return refuse(c, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    BEGIN(ExitConfigurationMode);
    return fmi3Error;  /* unreachable: ConfigurationMode is never entered */
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    BEGIN(EvaluateDiscreteStates);
    return fmi3OK;  /* no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *need_update,
                                    fmi3Boolean *terminate, fmi3Boolean *nominals_changed,
                                    fmi3Boolean *values_changed, fmi3Boolean *next_defined,
                                    fmi3Float64 *next_time) {
    bw_status st;
    BEGIN(UpdateDiscreteStates);
    if (!need_update || !terminate || !nominals_changed || !values_changed || !next_defined
        || !next_time)
        return refuse(c, "fmi3UpdateDiscreteStates", "NULL argument");
    st = bw_model_check_limits(&c->m);  /* no discrete states: only the validity limits */
    *need_update = fmi3False;
    *terminate = st == BW_WARNING ? fmi3True : fmi3False;
    *nominals_changed = fmi3False;
    *values_changed = fmi3False;
    *next_defined = fmi3False;
    *next_time = 0.0;
    return status3(st);
}

/* ---------------------------------------------------------------- Model Exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    BEGIN(EnterContinuousTimeMode);
    c->m.s.phase = ST_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean no_set_prior,
                                       fmi3Boolean *enter_event, fmi3Boolean *terminate) {
    bw_status st;
    BEGIN(CompletedIntegratorStep);
    (void)no_set_prior;
    if (!enter_event || !terminate)
        return refuse(c, "fmi3CompletedIntegratorStep", "NULL argument");
    st = bw_model_check_limits(&c->m);
    *enter_event = fmi3False;
    *terminate = st == BW_WARNING ? fmi3True : fmi3False;
    return status3(st);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 t) {
    BEGIN(SetTime);
    bw_model_set_time(&c->m, t);
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t n) {
    BEGIN(SetContinuousStates);
    if (n > 0 && !x) return refuse(c, "fmi3SetContinuousStates", "NULL array argument");
    return status3(bw_model_set_states(&c->m, x, n, "fmi3SetContinuousStates"));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[],
                                             size_t n) {
    BEGIN(GetContinuousStateDerivatives);
    if (n > 0 && !dx) return refuse(c, "fmi3GetContinuousStateDerivatives", "NULL array");
    return status3(bw_model_get_derivatives(&c->m, dx, n, "fmi3GetContinuousStateDerivatives"));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 ind[], size_t n) {
    BEGIN(GetEventIndicators);
    if (n > 0 && !ind) return refuse(c, "fmi3GetEventIndicators", "NULL array argument");
    return status3(bw_model_get_event_indicators(&c->m, ind, n, "fmi3GetEventIndicators"));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) {
    BEGIN(GetContinuousStates);
    if (n > 0 && !x) return refuse(c, "fmi3GetContinuousStates", "NULL array argument");
    return status3(bw_model_get_states(&c->m, x, n, "fmi3GetContinuousStates"));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 x[],
                                             size_t n) {
    BEGIN(GetNominalsOfContinuousStates);
    if (n > 0 && !x) return refuse(c, "fmi3GetNominalsOfContinuousStates", "NULL array");
    return status3(bw_model_get_nominals(&c->m, x, n, "fmi3GetNominalsOfContinuousStates"));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    BEGIN(GetNumberOfEventIndicators);
    if (!n) return refuse(c, "fmi3GetNumberOfEventIndicators", "NULL argument");
    *n = (size_t)BW_NLIM;  /* the validity limits, variables limit_<name> */
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    BEGIN(GetNumberOfContinuousStates);
    if (!n) return refuse(c, "fmi3GetNumberOfContinuousStates", "NULL argument");
    *n = (size_t)BW_NX;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    BEGIN(EnterStepMode);
    c->m.s.phase = ST_STEP;  /* unreachable: EventMode is never entered in Co-Simulation */
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t n, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t n_values) {
    BEGIN(GetOutputDerivatives);
    (void)vr; (void)orders; (void)values; (void)n_values;
    return n == 0 ? fmi3OK : refuse(c, "fmi3GetOutputDerivatives", "not supported");
}

/* bw_do_step left a validity limit in [t, t + h] and kept the state at t: step the n
 * internal steps of that communication step one by one (the same arithmetic, the limits
 * checked after each) so that the state and lastSuccessfulTime are those of the last
 * internal step inside the limits. The held message of the whole step is replaced by the
 * one of the internal step. */
static bw_status locate_limit(instance_t *c, double t, double h) {
    long n = (long)ceil(h / bw_model_max_step(&c->m) - 1e-9), i;
    double hi;
    bw_status st = BW_OK;
    if (n <= 1) return BW_DISCARD;
    hi = h / (double)n;
    c->held = 0;
    c->m.s.terminated = 0;
    for (i = 0; i < n && st == BW_OK; i++)
        st = bw_do_step(&c->m, t + (double)i * hi, hi, "fmi3DoStep");
    if (st == BW_OK) {  /* inside the limits at each internal step after all */
        c->m.s.time = t + h;
        c->m.s.last_time = t + h;
    }
    return st;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean no_set_prior, fmi3Boolean *event_needed,
                      fmi3Boolean *terminate, fmi3Boolean *early_return,
                      fmi3Float64 *last_time) {
    bw_status st;
    BEGIN(DoStep);
    (void)no_set_prior;  /* the FMU state is kept anyway */
    if (!event_needed || !terminate || !early_return || !last_time)
        return refuse(c, "fmi3DoStep", "NULL argument");
    c->hold_limits = 1;
    c->held = 0;
    st = bw_do_step(&c->m, t, h, "fmi3DoStep");
    c->hold_limits = 0;
    if (st == BW_DISCARD && c->m.s.terminated && c->m.s.last_time == t)
        st = locate_limit(c, t, h);
    if (c->held) c->log(c->env, c->held_status, "logLimits", c->held_message);
    c->held = 0;
    *event_needed = fmi3False;
    *terminate = c->m.s.terminated ? fmi3True : fmi3False;
    *last_time = st == BW_OK ? t + h : c->m.s.last_time;
    *early_return = (st == BW_DISCARD && c->m.s.terminated && c->early_return_allowed
                     && c->m.s.last_time < t + h) ? fmi3True : fmi3False;
    /* a validity limit left (logged as a warning, state kept at lastSuccessfulTime): a
     * termination condition of the model, so fmi3OK with terminateSimulation */
    if (st == BW_DISCARD && c->m.s.terminated) return fmi3OK;
    return status3(st);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clock,
                                      fmi3Float64 t) {
    BEGIN(ActivateModelPartition);
    (void)clock; (void)t;
    return fmi3Error;  /* unreachable: Scheduled Execution is not supported */
}
