/* FMI 2.0 Model Exchange + Co-Simulation front-end of the bagwec device model.
 *
 * Thin: every function checks the FMI 2.0 state machine first (the table `allowed` below,
 * from the state tables of the standard, sections 3.2.3 and 4.2.4), then calls the model
 * (bagwec_model.h) or the Co-Simulation step (bagwec_step.h). An illegal call returns
 * fmi2Error with a logged message naming the function and the state. Variables:
 * README.md. No global mutable state: every instance owns its memory.
 */
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "bagwec_model.h"
#include "bagwec_step.h"

/* Source-code FMUs compiled together with others are built with FMI2_FUNCTION_PREFIX
 * (e.g. -DFMI2_FUNCTION_PREFIX=bagwec_M_): the functions are then named
 * bagwec_M_fmi2GetReal etc. The standard fmi2Functions.h does this through fmi2FullName;
 * the copy shipped with fmpy always uses the plain names. Redefine fmi2FullName as the
 * standard does (the fmi2* name macros expand it where they are used, so they follow) and
 * declare the prefixed functions with their standard types. */
#ifdef FMI2_FUNCTION_PREFIX
#undef fmi2FullName
#define bw2_paste(a, b) a##b
#define bw2_paste_expanded(a, b) bw2_paste(a, b)
#define fmi2FullName(name) bw2_paste_expanded(FMI2_FUNCTION_PREFIX, name)
#define BW2_DECLARE(f) f##TYPE f;
BW2_DECLARE(fmi2GetTypesPlatform) BW2_DECLARE(fmi2GetVersion)
BW2_DECLARE(fmi2SetDebugLogging) BW2_DECLARE(fmi2Instantiate) BW2_DECLARE(fmi2FreeInstance)
BW2_DECLARE(fmi2SetupExperiment) BW2_DECLARE(fmi2EnterInitializationMode)
BW2_DECLARE(fmi2ExitInitializationMode) BW2_DECLARE(fmi2Terminate) BW2_DECLARE(fmi2Reset)
BW2_DECLARE(fmi2GetReal) BW2_DECLARE(fmi2GetInteger) BW2_DECLARE(fmi2GetBoolean)
BW2_DECLARE(fmi2GetString) BW2_DECLARE(fmi2SetReal) BW2_DECLARE(fmi2SetInteger)
BW2_DECLARE(fmi2SetBoolean) BW2_DECLARE(fmi2SetString) BW2_DECLARE(fmi2GetFMUstate)
BW2_DECLARE(fmi2SetFMUstate) BW2_DECLARE(fmi2FreeFMUstate)
BW2_DECLARE(fmi2SerializedFMUstateSize) BW2_DECLARE(fmi2SerializeFMUstate)
BW2_DECLARE(fmi2DeSerializeFMUstate) BW2_DECLARE(fmi2GetDirectionalDerivative)
BW2_DECLARE(fmi2EnterEventMode) BW2_DECLARE(fmi2NewDiscreteStates)
BW2_DECLARE(fmi2EnterContinuousTimeMode) BW2_DECLARE(fmi2CompletedIntegratorStep)
BW2_DECLARE(fmi2SetTime) BW2_DECLARE(fmi2SetContinuousStates) BW2_DECLARE(fmi2GetDerivatives)
BW2_DECLARE(fmi2GetEventIndicators) BW2_DECLARE(fmi2GetContinuousStates)
BW2_DECLARE(fmi2GetNominalsOfContinuousStates) BW2_DECLARE(fmi2SetRealInputDerivatives)
BW2_DECLARE(fmi2GetRealOutputDerivatives) BW2_DECLARE(fmi2DoStep) BW2_DECLARE(fmi2CancelStep)
BW2_DECLARE(fmi2GetStatus) BW2_DECLARE(fmi2GetRealStatus) BW2_DECLARE(fmi2GetIntegerStatus)
BW2_DECLARE(fmi2GetBooleanStatus) BW2_DECLARE(fmi2GetStringStatus)
#endif

/* ---------------------------------------------------------------- state machine */
/* The states of FMI 2.0 this FMU can be in, one bit each (stepInProgress and stepCanceled
 * never occur: fmi2DoStep is synchronous). Model Exchange goes through instantiated,
 * initializationMode, eventMode and continuousTimeMode, Co-Simulation through instantiated,
 * initializationMode, stepComplete and stepFailed (after fmi2DoStep returned fmi2Discard).
 * error follows a failed fmi2ExitInitializationMode; an invalid value refused by a setter
 * leaves the state as it is. */
enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT = 1 << 1,
    ST_EVENT = 1 << 2,
    ST_CONTINUOUS = 1 << 3,
    ST_STEP_COMPLETE = 1 << 4,
    ST_STEP_FAILED = 1 << 5,
    ST_TERMINATED = 1 << 6,
    ST_ERROR = 1 << 7
};

static const char *state_name(int state) {
    switch (state) {
        case ST_INSTANTIATED: return "instantiated";
        case ST_INIT: return "initializationMode";
        case ST_EVENT: return "eventMode";
        case ST_CONTINUOUS: return "continuousTimeMode";
        case ST_STEP_COMPLETE: return "stepComplete";
        case ST_STEP_FAILED: return "stepFailed";
        case ST_TERMINATED: return "terminated";
        case ST_ERROR: return "error";
        default: return "unknown";
    }
}

/* every state of an instance */
#define ME_ANY (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR)
#define CS_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED \
                | ST_ERROR)
/* variables readable (in the error state for debugging) */
#define ME_GET (ST_INIT | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR)
#define CS_GET (ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)

typedef enum {
    F_SetDebugLogging, F_FreeInstance, F_SetupExperiment, F_EnterInitializationMode,
    F_ExitInitializationMode, F_Terminate, F_Reset, F_GetReal, F_GetInteger, F_GetBoolean,
    F_GetString, F_SetReal, F_SetInteger, F_SetBoolean, F_SetString, F_GetFMUstate,
    F_SetFMUstate, F_FreeFMUstate, F_SerializedFMUstateSize, F_SerializeFMUstate,
    F_DeSerializeFMUstate, F_GetDirectionalDerivative, F_EnterEventMode, F_NewDiscreteStates,
    F_EnterContinuousTimeMode, F_CompletedIntegratorStep, F_SetTime, F_SetContinuousStates,
    F_GetDerivatives, F_GetEventIndicators, F_GetContinuousStates,
    F_GetNominalsOfContinuousStates, F_SetRealInputDerivatives, F_GetRealOutputDerivatives,
    F_DoStep, F_CancelStep, F_GetStatus, F_GetRealStatus, F_GetIntegerStatus,
    F_GetBooleanStatus, F_GetStringStatus, N_FUNCTIONS
} function_t;

/* The states in which each function may be called, for a Model Exchange and for a
 * Co-Simulation instance (0: never). fmi2GetTypesPlatform, fmi2GetVersion and
 * fmi2Instantiate take no instance: they are allowed before any instance exists. */
static const struct {
    const char *name;
    int me, cs;
} allowed[N_FUNCTIONS] = {
    [F_SetDebugLogging] = {"fmi2SetDebugLogging", ME_ANY, CS_ANY},
    [F_FreeInstance] = {"fmi2FreeInstance", ME_ANY, CS_ANY},
    [F_SetupExperiment] = {"fmi2SetupExperiment", ST_INSTANTIATED, ST_INSTANTIATED},
    [F_EnterInitializationMode] = {"fmi2EnterInitializationMode", ST_INSTANTIATED,
                                   ST_INSTANTIATED},
    [F_ExitInitializationMode] = {"fmi2ExitInitializationMode", ST_INIT, ST_INIT},
    [F_Terminate] = {"fmi2Terminate", ST_EVENT | ST_CONTINUOUS,
                     ST_STEP_COMPLETE | ST_STEP_FAILED},
    [F_Reset] = {"fmi2Reset", ME_ANY, CS_ANY},
    [F_GetReal] = {"fmi2GetReal", ME_GET, CS_GET},
    [F_GetInteger] = {"fmi2GetInteger", ME_GET, CS_GET},
    [F_GetBoolean] = {"fmi2GetBoolean", ME_GET, CS_GET},
    [F_GetString] = {"fmi2GetString", ME_GET, CS_GET},
    /* parameters before the end of initialisation, inputs also later (the model checks
     * which variable may be set when) */
    [F_SetReal] = {"fmi2SetReal", ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONTINUOUS,
                   ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE},
    [F_SetInteger] = {"fmi2SetInteger", ST_INSTANTIATED | ST_INIT | ST_EVENT,
                      ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE},
    [F_SetBoolean] = {"fmi2SetBoolean", ST_INSTANTIATED | ST_INIT | ST_EVENT,
                      ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE},
    [F_SetString] = {"fmi2SetString", ST_INSTANTIATED | ST_INIT | ST_EVENT,
                     ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE},
    [F_GetFMUstate] = {"fmi2GetFMUstate", ME_ANY, CS_ANY},
    [F_SetFMUstate] = {"fmi2SetFMUstate", ME_ANY, CS_ANY},
    [F_FreeFMUstate] = {"fmi2FreeFMUstate", ME_ANY, CS_ANY},
    [F_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", ME_ANY, CS_ANY},
    [F_SerializeFMUstate] = {"fmi2SerializeFMUstate", ME_ANY, CS_ANY},
    [F_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", ME_ANY, CS_ANY},
    [F_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", ME_GET, CS_GET},
    /* Model Exchange only */
    [F_EnterEventMode] = {"fmi2EnterEventMode", ST_EVENT | ST_CONTINUOUS, 0},
    [F_NewDiscreteStates] = {"fmi2NewDiscreteStates", ST_EVENT, 0},
    [F_EnterContinuousTimeMode] = {"fmi2EnterContinuousTimeMode", ST_EVENT, 0},
    [F_CompletedIntegratorStep] = {"fmi2CompletedIntegratorStep", ST_CONTINUOUS, 0},
    [F_SetTime] = {"fmi2SetTime", ST_EVENT | ST_CONTINUOUS, 0},
    [F_SetContinuousStates] = {"fmi2SetContinuousStates", ST_CONTINUOUS, 0},
    [F_GetDerivatives] = {"fmi2GetDerivatives", ME_GET, 0},
    [F_GetEventIndicators] = {"fmi2GetEventIndicators", ME_GET, 0},
    [F_GetContinuousStates] = {"fmi2GetContinuousStates", ME_GET, 0},
    [F_GetNominalsOfContinuousStates] = {"fmi2GetNominalsOfContinuousStates",
                                         ST_INSTANTIATED | ST_EVENT | ST_CONTINUOUS
                                         | ST_TERMINATED | ST_ERROR, 0},
    /* Co-Simulation only */
    [F_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", 0,
                                   ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE},
    [F_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives", 0,
                                    ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED
                                    | ST_ERROR},
    [F_DoStep] = {"fmi2DoStep", 0, ST_STEP_COMPLETE},
    [F_CancelStep] = {"fmi2CancelStep", 0, 0},  /* only during an asynchronous step */
    [F_GetStatus] = {"fmi2GetStatus", 0, ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED},
    [F_GetRealStatus] = {"fmi2GetRealStatus", 0,
                         ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED},
    [F_GetIntegerStatus] = {"fmi2GetIntegerStatus", 0,
                            ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED},
    [F_GetBooleanStatus] = {"fmi2GetBooleanStatus", 0,
                            ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED},
    [F_GetStringStatus] = {"fmi2GetStringStatus", 0,
                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED},
};

typedef struct {
    bw_model m;  /* m.s.phase holds the state (saved and restored with the FMU state) */
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Type type;
} instance_t;

/* model messages -> the fmi2 logger, whose message argument is a format string: '%'
 * doubled (importers may or may not format it) */
static void log_sink(void *env, bw_status status, const char *category, const char *message) {
    instance_t *c = (instance_t *)env;
    char msg[1024];
    size_t i, j = 0;
    for (i = 0; message[i] && j + 2 < sizeof(msg); i++) {
        if (message[i] == '%') msg[j++] = '%';
        msg[j++] = message[i];
    }
    msg[j] = 0;
    c->cb.logger(c->cb.componentEnvironment, c->name, (fmi2Status)status, category, msg);
}

static fmi2Status status2(bw_status s) {
    switch (s) {
        case BW_OK: return fmi2OK;
        case BW_WARNING: return fmi2Warning;
        case BW_DISCARD: return fmi2Discard;
        case BW_ERROR: return fmi2Error;
        default: return fmi2Fatal;
    }
}

/* may function f be called now? If not, log why. */
static int allowed_now(instance_t *c, function_t f) {
    int mask;
    if (!c) return 0;
    mask = c->type == fmi2ModelExchange ? allowed[f].me : allowed[f].cs;
    if (c->m.s.phase & mask) return 1;
    bw_model_error(&c->m, "%s: not allowed in state %s of a %s instance", allowed[f].name,
                   state_name(c->m.s.phase),
                   c->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return 0;
}

#define BEGIN(F)                                                                           \
    instance_t *c = (instance_t *)comp;                                                    \
    if (!allowed_now(c, F_##F)) return fmi2Error

/* the arrays of n > 0 values must be given */
#define NEED(ok, F)                                                                        \
    if (n > 0 && !(ok)) return status2(bw_model_error(&c->m, "%s: NULL array argument", #F))

static fmi2Status no_variables(instance_t *c, size_t n, const char *fn, const char *kind) {
    if (n == 0) return fmi2OK;
    return status2(bw_model_error(&c->m, "%s: the FMU has no %s variables", fn, kind));
}

static int parameters_tunable(const instance_t *c) {
    return (c->m.s.phase & (ST_INSTANTIATED | ST_INIT)) != 0;
}

/* ---------------------------------------------------------------- common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    BEGIN(SetDebugLogging);
    (void)n; (void)categories;  /* categories: all or none */
    c->m.logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    instance_t *c;
    const char *who = name ? name : "bagwec";
    (void)location; (void)visible;
    if (!cb || !cb->allocateMemory || !cb->freeMemory) return NULL;
    if (type != fmi2ModelExchange && type != fmi2CoSimulation) {
        if (cb->logger) cb->logger(cb->componentEnvironment, who, fmi2Error, "logStatusError",
                                   "fmi2Instantiate: unknown fmuType");
        return NULL;
    }
    if (!bw_model_token_matches(guid)) {
        if (cb->logger) cb->logger(cb->componentEnvironment, who, fmi2Error, "logStatusError",
                                   "fmi2Instantiate: GUID does not match " BW_GUID);
        return NULL;
    }
    c = (instance_t *)cb->allocateMemory(1, sizeof(instance_t));
    if (!c) return NULL;
    memset(c, 0, sizeof(*c));
    c->cb = *cb;
    snprintf(c->name, sizeof(c->name), "%s", who);
    c->type = type;
    bw_model_init(&c->m, cb->allocateMemory, cb->freeMemory, cb->logger ? log_sink : NULL, c,
                  logging ? 1 : 0);
    c->m.s.phase = ST_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    instance_t *c = (instance_t *)comp;
    fmi2CallbackFreeMemory release;
    if (!c || !allowed_now(c, F_FreeInstance)) return;
    bw_model_release(&c->m);
    release = c->cb.freeMemory;
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    BEGIN(SetupExperiment);
    (void)tol_defined; (void)tol;  /* fixed-step / importer */
    bw_model_set_start_time(&c->m, start);
    bw_model_set_stop_time(&c->m, stop_defined, stop);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    BEGIN(EnterInitializationMode);
    c->m.s.phase = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    BEGIN(ExitInitializationMode);
    if (bw_model_initialise(&c->m) != BW_OK
        || (c->type == fmi2CoSimulation && bw_step_prepare(&c->m) != BW_OK)) {
        c->m.s.phase = ST_ERROR;
        return fmi2Error;
    }
    c->m.s.phase = c->type == fmi2ModelExchange ? ST_EVENT : ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    BEGIN(Terminate);
    c->m.s.phase = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    BEGIN(Reset);
    bw_model_reset(&c->m);
    c->m.s.phase = ST_INSTANTIATED;
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    BEGIN(GetReal);
    NEED(vr && value, fmi2GetReal);
    return status2(bw_model_get_real(&c->m, vr, n, value, "fmi2GetReal"));
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    BEGIN(SetReal);
    NEED(vr && value, fmi2SetReal);
    return status2(bw_model_set_real(&c->m, vr, n, value, parameters_tunable(c),
                                     "fmi2SetReal"));
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    BEGIN(GetInteger);
    NEED(vr && value, fmi2GetInteger);
    return status2(bw_model_get_integer(&c->m, vr, n, value, "fmi2GetInteger"));
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    BEGIN(SetInteger);
    NEED(vr && value, fmi2SetInteger);
    return status2(bw_model_set_integer(&c->m, vr, n, value, parameters_tunable(c),
                                        "fmi2SetInteger"));
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    BEGIN(GetBoolean);
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2GetBoolean", "Boolean");
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    BEGIN(SetBoolean);
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2SetBoolean", "Boolean");
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    BEGIN(GetString);
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2GetString", "String");
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    BEGIN(SetString);
    (void)vr; (void)value;
    return no_variables(c, n, "fmi2SetString", "String");
}

/* ---------------------------------------------------------------- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN(GetFMUstate);
    if (!state) return status2(bw_model_error(&c->m, "fmi2GetFMUstate: state is NULL"));
    return status2(bw_model_get_fmu_state(&c->m, state, "fmi2GetFMUstate"));
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    BEGIN(SetFMUstate);
    /* the state holds the interface state: it must be one of this kind of instance */
    if (state && !(((const bw_snapshot *)state)->phase
                   & (c->type == fmi2ModelExchange ? ME_ANY : CS_ANY)))
        return status2(bw_model_error(&c->m, "fmi2SetFMUstate: the state is one of a %s "
                                      "instance", c->type == fmi2ModelExchange
                                      ? "Co-Simulation" : "Model Exchange"));
    return status2(bw_model_set_fmu_state(&c->m, state, "fmi2SetFMUstate"));
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN(FreeFMUstate);
    bw_model_free_fmu_state(&c->m, state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    BEGIN(SerializedFMUstateSize);
    (void)state;  /* every state has the same size */
    if (!size) return status2(bw_model_error(&c->m, "fmi2SerializedFMUstateSize: size is NULL"));
    *size = bw_model_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    BEGIN(SerializeFMUstate);
    return status2(bw_model_serialize(&c->m, state, bytes, size, "fmi2SerializeFMUstate"));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    BEGIN(DeSerializeFMUstate);
    if (!bytes || !state)
        return status2(bw_model_error(&c->m, "fmi2DeSerializeFMUstate: NULL argument"));
    return status2(bw_model_deserialize(&c->m, bytes, size, state, "fmi2DeSerializeFMUstate"));
}

/* ---------------------------------------------------------------- derivatives */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference unk[],
                                        size_t n_unk, const fmi2ValueReference known[],
                                        size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
    BEGIN(GetDirectionalDerivative);
    if ((n_unk > 0 && (!unk || !dv_unknown)) || (n_known > 0 && (!known || !dv_known)))
        return status2(bw_model_error(&c->m, "fmi2GetDirectionalDerivative: NULL argument"));
    return status2(bw_model_directional_derivative(&c->m, unk, n_unk, known, n_known, dv_known,
                                                   dv_unknown, "fmi2GetDirectionalDerivative"));
}

/* ---------------------------------------------------------------- Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    BEGIN(EnterEventMode);
    c->m.s.phase = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    bw_status st;
    BEGIN(NewDiscreteStates);
    if (!info) return status2(bw_model_error(&c->m, "fmi2NewDiscreteStates: info is NULL"));
    st = bw_model_check_limits(&c->m);  /* no discrete states: only the validity limits */
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = st == BW_WARNING ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return status2(st);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    BEGIN(EnterContinuousTimeMode);
    c->m.s.phase = ST_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean no_set_prior,
                                       fmi2Boolean *enter_event, fmi2Boolean *terminate) {
    bw_status st;
    BEGIN(CompletedIntegratorStep);
    (void)no_set_prior;
    if (!enter_event || !terminate)
        return status2(bw_model_error(&c->m, "fmi2CompletedIntegratorStep: NULL argument"));
    st = bw_model_check_limits(&c->m);
    *enter_event = fmi2False;
    *terminate = st == BW_WARNING ? fmi2True : fmi2False;
    return status2(st);
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real t) {
    BEGIN(SetTime);
    bw_model_set_time(&c->m, t);
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t n) {
    BEGIN(SetContinuousStates);
    NEED(x, fmi2SetContinuousStates);
    return status2(bw_model_set_states(&c->m, x, n, "fmi2SetContinuousStates"));
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t n) {
    BEGIN(GetDerivatives);
    NEED(dx, fmi2GetDerivatives);
    return status2(bw_model_get_derivatives(&c->m, dx, n, "fmi2GetDerivatives"));
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real g[], size_t n) {
    BEGIN(GetEventIndicators);
    NEED(g, fmi2GetEventIndicators);
    return status2(bw_model_get_event_indicators(&c->m, g, n, "fmi2GetEventIndicators"));
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t n) {
    BEGIN(GetContinuousStates);
    NEED(x, fmi2GetContinuousStates);
    return status2(bw_model_get_states(&c->m, x, n, "fmi2GetContinuousStates"));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[], size_t n) {
    BEGIN(GetNominalsOfContinuousStates);
    NEED(x, fmi2GetNominalsOfContinuousStates);
    return status2(bw_model_get_nominals(&c->m, x, n, "fmi2GetNominalsOfContinuousStates"));
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    BEGIN(SetRealInputDerivatives);
    (void)vr; (void)order; (void)value;
    if (n == 0) return fmi2OK;
    return status2(bw_model_error(&c->m, "fmi2SetRealInputDerivatives: not supported (inputs "
                                  "are held constant over a communication step)"));
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
    BEGIN(GetRealOutputDerivatives);
    (void)vr; (void)order; (void)value;
    if (n == 0) return fmi2OK;
    return status2(bw_model_error(&c->m, "fmi2GetRealOutputDerivatives: not supported"));
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    bw_status st;
    BEGIN(DoStep);
    (void)no_prior;  /* the FMU state is kept anyway */
    st = bw_do_step(&c->m, t, h, "fmi2DoStep");
    if (st == BW_DISCARD) c->m.s.phase = ST_STEP_FAILED;
    return status2(st);
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    BEGIN(CancelStep);
    return fmi2Error;  /* unreachable: no state allows it (fmi2DoStep is synchronous) */
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    BEGIN(GetStatus);
    (void)s;
    if (!value) return status2(bw_model_error(&c->m, "fmi2GetStatus: value is NULL"));
    *value = c->m.s.terminated ? fmi2Discard : fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    BEGIN(GetRealStatus);
    if (s != fmi2LastSuccessfulTime || !value)
        return status2(bw_model_error(&c->m, "fmi2GetRealStatus: only fmi2LastSuccessfulTime"));
    *value = c->m.s.last_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *v) {
    BEGIN(GetIntegerStatus);
    (void)s; (void)v;
    return status2(bw_model_error(&c->m, "fmi2GetIntegerStatus: not supported"));
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    BEGIN(GetBooleanStatus);
    if (s != fmi2Terminated || !v)
        return status2(bw_model_error(&c->m, "fmi2GetBooleanStatus: only fmi2Terminated"));
    *v = c->m.s.terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *v) {
    BEGIN(GetStringStatus);
    (void)s; (void)v;
    return status2(bw_model_error(&c->m, "fmi2GetStringStatus: not supported"));
}
