/* FMI 3.0 Model Exchange + Co-Simulation interface of the bagwec device model.
 *
 * A thin adapter over the FMI 2.0 implementation of bagwec_fmi2.c (compiled into the same
 * library; its fmi2* symbols are hidden by the exporter's linker version script, so an FMI 3
 * FMU exports only fmi3*): every fmi3 call maps onto the fmi2 call with the same meaning,
 * with the FMI 3 logger behind an fmi2 logger and calloc/free as memory callbacks. Value
 * references are the same as in FMI 2 (bagwec.fmu.description.VR); `time` (value reference 0) is
 * the independent variable. Not provided: event indicators (the validity limits stop Model
 * Exchange through fmi3CompletedIntegratorStep / fmi3UpdateDiscreteStates and Co-Simulation
 * through fmi3DoStep), Co-Simulation event mode, early return, clocks, Scheduled Execution,
 * adjoint derivatives, variable types other than Float64 and Int32.
 */
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"

int bagwec_n_states(void);  /* bagwec_fmi2.c */

typedef struct {
    fmi2Component inner;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    int model_exchange;
    int n_states;
} w3_t;

/* fmi2 logger -> fmi3 logMessage (the fmi2 wrapper doubled '%' for printf-like loggers) */
static void log2to3(fmi2ComponentEnvironment env, fmi2String name, fmi2Status st,
                    fmi2String cat, fmi2String msg, ...) {
    w3_t *w = (w3_t *)env;
    char buf[1024];
    size_t i, j = 0;
    (void)name;
    if (!w || !w->log) return;
    for (i = 0; msg[i] && j + 1 < sizeof(buf); i++) {
        if (msg[i] == '%' && msg[i + 1] == '%') i++;
        buf[j++] = msg[i];
    }
    buf[j] = 0;
    w->log(w->env, (fmi3Status)st, cat, buf);
}

static void *alloc_cb(size_t n, size_t size) { return calloc(n, size); }
static void free_cb(void *p) { free(p); }

static void say(w3_t *w, fmi3Status st, const char *msg) {
    if (w && w->log) w->log(w->env, st, "logStatusError", msg);
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3Boolean visible,
                                fmi3Boolean logging, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback log, int model_exchange) {
    fmi2CallbackFunctions cb;
    w3_t *w = (w3_t *)calloc(1, sizeof(w3_t));
    if (!w) return NULL;
    w->log = log;
    w->env = env;
    w->model_exchange = model_exchange;
    cb.logger = log2to3;
    cb.allocateMemory = alloc_cb;
    cb.freeMemory = free_cb;
    cb.stepFinished = NULL;
    cb.componentEnvironment = w;
    w->inner = fmi2Instantiate(name, model_exchange ? fmi2ModelExchange : fmi2CoSimulation,
                               token, "", &cb, visible, logging);
    if (!w->inner) { free(w); return NULL; }
    w->n_states = bagwec_n_states();
    return w;
}

#define W ((w3_t *)instance)
#define IN (((w3_t *)instance)->inner)

/* ---------------------------------------------------------------- common */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean on, size_t n,
                               const fmi3String categories[]) {
    return (fmi3Status)fmi2SetDebugLogging(IN, on, n, categories);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                          fmi3String resource, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log) {
    (void)resource;
    return instantiate(name, token, visible, logging, env, log, 1);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token,
                                         fmi3String resource, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean event_mode,
                                         fmi3Boolean early_return,
                                         const fmi3ValueReference required[], size_t n_required,
                                         fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    (void)resource; (void)early_return; (void)required; (void)update;
    if (event_mode || n_required) {
        if (log) log(env, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: event "
                     "mode and intermediate variables are not supported");
        return NULL;
    }
    return instantiate(name, token, visible, logging, env, log, 0);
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
    if (!instance) return;
    fmi2FreeInstance(IN);
    free(W);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tol_defined,
                                       fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stop_defined, fmi3Float64 stop) {
    fmi2Status st = fmi2SetupExperiment(IN, tol_defined, tol, start, stop_defined, stop);
    if (st != fmi2OK) return (fmi3Status)st;
    return (fmi3Status)fmi2EnterInitializationMode(IN);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    return (fmi3Status)fmi2ExitInitializationMode(IN);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return (fmi3Status)fmi2EnterEventMode(IN);
}

fmi3Status fmi3Terminate(fmi3Instance instance) { return (fmi3Status)fmi2Terminate(IN); }
fmi3Status fmi3Reset(fmi3Instance instance) { return (fmi3Status)fmi2Reset(IN); }

/* ---------------------------------------------------------------- get / set */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 values[], size_t n_values) {
    if (n_values != n) { say(W, fmi3Error, "fmi3GetFloat64: nValues != nValueReferences"); return fmi3Error; }
    return (fmi3Status)fmi2GetReal(IN, vr, n, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 values[], size_t n_values) {
    if (n_values != n) { say(W, fmi3Error, "fmi3SetFloat64: nValues != nValueReferences"); return fmi3Error; }
    return (fmi3Status)fmi2SetReal(IN, vr, n, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Int32 values[], size_t n_values) {
    if (n_values != n) { say(W, fmi3Error, "fmi3GetInt32: nValues != nValueReferences"); return fmi3Error; }
    return (fmi3Status)fmi2GetInteger(IN, vr, n, (fmi2Integer *)values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Int32 values[], size_t n_values) {
    if (n_values != n) { say(W, fmi3Error, "fmi3SetInt32: nValues != nValueReferences"); return fmi3Error; }
    return (fmi3Status)fmi2SetInteger(IN, vr, n, (const fmi2Integer *)values);
}

/* variable types the FMU does not have: an error unless nothing is asked */
#define NO_VARIABLES(fn, ctype)                                                            \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,        \
                  ctype values[], size_t n_values) {                                       \
        (void)vr; (void)values; (void)n_values;                                            \
        if (!n) return fmi3OK;                                                             \
        say(W, fmi3Error, #fn ": the FMU has no variables of this type");                  \
        return fmi3Error;                                                                  \
    }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean)
NO_VARIABLES(fmi3GetString, fmi3String)
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, const fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean)
NO_VARIABLES(fmi3SetString, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         size_t sizes[], fmi3Binary values[], size_t n_values) {
    (void)vr; (void)sizes; (void)values; (void)n_values;
    if (!n) return fmi3OK;
    say(W, fmi3Error, "fmi3GetBinary: the FMU has no Binary variables");
    return fmi3Error;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary values[], size_t n_values) {
    (void)vr; (void)sizes; (void)values; (void)n_values;
    if (!n) return fmi3OK;
    say(W, fmi3Error, "fmi3SetBinary: the FMU has no Binary variables");
    return fmi3Error;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Clock values[]) {
    (void)vr; (void)values;
    if (!n) return fmi3OK;
    say(W, fmi3Error, "fmi3GetClock: the FMU has no clocks");
    return fmi3Error;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock values[]) {
    (void)vr; (void)values;
    if (!n) return fmi3OK;
    say(W, fmi3Error, "fmi3SetClock: the FMU has no clocks");
    return fmi3Error;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr,
                                               size_t *n) {
    (void)vr; (void)n;
    say(W, fmi3Error, "fmi3GetNumberOfVariableDependencies: not supported (dense)");
    return fmi3Error;
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t idx_dep[], fmi3ValueReference independents[],
                                       size_t idx_ind[], fmi3DependencyKind kinds[],
                                       size_t n) {
    (void)dependent; (void)idx_dep; (void)independents; (void)idx_ind; (void)kinds; (void)n;
    say(W, fmi3Error, "fmi3GetVariableDependencies: not supported (dense)");
    return fmi3Error;
}

/* ---------------------------------------------------------------- FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    return (fmi3Status)fmi2GetFMUstate(IN, (fmi2FMUstate *)state);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    return (fmi3Status)fmi2SetFMUstate(IN, (fmi2FMUstate)state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    return (fmi3Status)fmi2FreeFMUstate(IN, (fmi2FMUstate *)state);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state,
                                      size_t *size) {
    return (fmi3Status)fmi2SerializedFMUstateSize(IN, (fmi2FMUstate)state, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size) {
    return (fmi3Status)fmi2SerializeFMUstate(IN, (fmi2FMUstate)state, (fmi2Byte *)bytes, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state) {
    return (fmi3Status)fmi2DeSerializeFMUstate(IN, (const fmi2Byte *)bytes, size,
                                               (fmi2FMUstate *)state);
}

/* ---------------------------------------------------------------- derivatives */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unk[],
                                        size_t n_unk, const fmi3ValueReference known[],
                                        size_t n_known, const fmi3Float64 seed[],
                                        size_t n_seed, fmi3Float64 sens[], size_t n_sens) {
    if (n_seed != n_known || n_sens != n_unk) {
        say(W, fmi3Error, "fmi3GetDirectionalDerivative: scalar variables only");
        return fmi3Error;
    }
    return (fmi3Status)fmi2GetDirectionalDerivative(IN, unk, n_unk, known, n_known, seed, sens);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unk[],
                                    size_t n_unk, const fmi3ValueReference known[],
                                    size_t n_known, const fmi3Float64 seed[], size_t n_seed,
                                    fmi3Float64 sens[], size_t n_sens) {
    (void)unk; (void)n_unk; (void)known; (void)n_known; (void)seed; (void)n_seed; (void)sens;
    (void)n_sens;
    say(W, fmi3Error, "fmi3GetAdjointDerivative: not supported");
    return fmi3Error;
}

/* ---------------------------------------------------------------- configuration, clocks */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    say(W, fmi3Error, "fmi3EnterConfigurationMode: no structural parameters");
    return fmi3Error;
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    say(W, fmi3Error, "fmi3ExitConfigurationMode: no structural parameters");
    return fmi3Error;
}

#define NO_CLOCKS(fn, ...)                                                                 \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,        \
                  __VA_ARGS__) {                                                           \
        (void)vr; (void)n;                                                                 \
        say(W, fmi3Error, #fn ": the FMU has no clocks");                                  \
        return fmi3Error;                                                                  \
    }
NO_CLOCKS(fmi3GetIntervalDecimal, fmi3Float64 a[], fmi3IntervalQualifier q[])
NO_CLOCKS(fmi3GetIntervalFraction, fmi3UInt64 a[], fmi3UInt64 b[], fmi3IntervalQualifier q[])
NO_CLOCKS(fmi3GetShiftDecimal, fmi3Float64 a[])
NO_CLOCKS(fmi3GetShiftFraction, fmi3UInt64 a[], fmi3UInt64 b[])
NO_CLOCKS(fmi3SetIntervalDecimal, const fmi3Float64 a[])
NO_CLOCKS(fmi3SetIntervalFraction, const fmi3UInt64 a[], const fmi3UInt64 b[])
NO_CLOCKS(fmi3SetShiftDecimal, const fmi3Float64 a[])
NO_CLOCKS(fmi3SetShiftFraction, const fmi3UInt64 a[], const fmi3UInt64 b[])

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    (void)instance;
    return fmi3OK;  /* no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *need_update,
                                    fmi3Boolean *terminate, fmi3Boolean *nominals_changed,
                                    fmi3Boolean *values_changed, fmi3Boolean *next_defined,
                                    fmi3Float64 *next_time) {
    fmi2EventInfo info;
    fmi2Status st = fmi2NewDiscreteStates(IN, &info);
    *need_update = fmi3False;
    *terminate = info.terminateSimulation ? fmi3True : fmi3False;
    *nominals_changed = fmi3False;
    *values_changed = fmi3False;
    *next_defined = fmi3False;
    *next_time = 0.0;
    return (fmi3Status)st;
}

/* ---------------------------------------------------------------- Model Exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return (fmi3Status)fmi2EnterContinuousTimeMode(IN);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean no_set_prior,
                                       fmi3Boolean *enter_event, fmi3Boolean *terminate) {
    fmi2Boolean e = fmi2False, t = fmi2False;
    fmi2Status st = fmi2CompletedIntegratorStep(IN, no_set_prior, &e, &t);
    *enter_event = e ? fmi3True : fmi3False;
    *terminate = t ? fmi3True : fmi3False;
    return (fmi3Status)st;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 t) {
    return (fmi3Status)fmi2SetTime(IN, t);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t n) {
    return (fmi3Status)fmi2SetContinuousStates(IN, x, n);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[],
                                             size_t n) {
    return (fmi3Status)fmi2GetDerivatives(IN, dx, n);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 ind[], size_t n) {
    (void)ind;
    if (!n) return fmi3OK;
    say(W, fmi3Error, "fmi3GetEventIndicators: the FMI 3 interface has no event indicators");
    return fmi3Error;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) {
    return (fmi3Status)fmi2GetContinuousStates(IN, x, n);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 x[],
                                             size_t n) {
    return (fmi3Status)fmi2GetNominalsOfContinuousStates(IN, x, n);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    (void)instance;
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    *n = (size_t)W->n_states;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    (void)instance;
    return fmi3OK;  /* Co-Simulation goes to step mode at the end of initialisation */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t n, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t n_values) {
    (void)vr; (void)orders; (void)values; (void)n_values;
    if (!n) return fmi3OK;
    say(W, fmi3Error, "fmi3GetOutputDerivatives: not supported");
    return fmi3Error;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean no_set_prior, fmi3Boolean *event_needed,
                      fmi3Boolean *terminate, fmi3Boolean *early_return,
                      fmi3Float64 *last_time) {
    fmi2Status st = fmi2DoStep(IN, t, h, no_set_prior);
    fmi2Boolean terminated = fmi2False;
    fmi2Real last = t;
    *event_needed = fmi3False;
    *early_return = fmi3False;
    if (st == fmi2OK) {
        *terminate = fmi3False;
        *last_time = t + h;
        return fmi3OK;
    }
    fmi2GetBooleanStatus(IN, fmi2Terminated, &terminated);
    fmi2GetRealStatus(IN, fmi2LastSuccessfulTime, &last);
    *terminate = terminated ? fmi3True : fmi3False;
    *last_time = last;
    /* a validity limit left (logged as a warning, state kept at t = lastSuccessfulTime):
     * a termination condition of the model, so fmi3OK with terminateSimulation */
    if (st == fmi2Discard && terminated) return fmi3OK;
    return (fmi3Status)st;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clock,
                                      fmi3Float64 t) {
    (void)clock; (void)t;
    say(W, fmi3Error, "fmi3ActivateModelPartition: Scheduled Execution is not supported");
    return fmi3Error;
}
