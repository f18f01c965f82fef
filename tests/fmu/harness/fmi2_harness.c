/* A small FMI 2.0 master for the platform tests (tests/fmu/test_platforms.py); not part of
 * any FMU. Loads the FMU's shared library (dlopen, or LoadLibrary on Windows), runs it as
 * Co-Simulation (fmi2DoStep at the communication points n dt, fmpy's sequence) or as Model
 * Exchange with a fixed-step explicit Euler (x += dt f(t, x), the arithmetic of fmpy's
 * "Euler" solver) and writes a CSV of the time and the requested real variables to stdout.
 *
 *   fmi2_harness LIBRARY GUID cs|me STOP DT NX VR,VR,... [VR=VALUE ...]
 *
 * NX: number of continuous states (Model Exchange; 0 for cs). VR=VALUE: real start values.
 * Exit status 0 at the stop time or at a requested termination, 1 on an FMI error, 2 on a
 * usage or loading error. Builds warning-free with gcc and x86_64-w64-mingw32-gcc
 * (-std=c99 -Wall -Wextra -Werror) against the FMI 2.0 headers.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_t lib, const char *name) {
    FARPROC p = GetProcAddress(lib, name);
    void *q;
    memcpy(&q, &p, sizeof(q));  /* function pointer -> void * without a cast warning */
    return q;
}
static void close_library(library_t lib) { FreeLibrary(lib); }
#else
#include <dlfcn.h>
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_t lib, const char *name) { return dlsym(lib, name); }
static void close_library(library_t lib) { dlclose(lib); }
#endif

#define MAX_VARS 256

static struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetBooleanStatusTYPE *get_boolean_status;
    fmi2EnterEventModeTYPE *enter_event_mode;
    fmi2NewDiscreteStatesTYPE *new_discrete_states;
    fmi2EnterContinuousTimeModeTYPE *enter_continuous;
    fmi2CompletedIntegratorStepTYPE *completed_step;
    fmi2SetTimeTYPE *set_time;
    fmi2SetContinuousStatesTYPE *set_states;
    fmi2GetContinuousStatesTYPE *get_states;
    fmi2GetDerivativesTYPE *get_derivatives;
} api;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name ? name : "?", (int)status, category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static int load(library_t lib) {
#define LOAD(field, name)                                                                  \
    do {                                                                                   \
        void *p = symbol(lib, name);                                                       \
        if (!p) { fprintf(stderr, "symbol %s not found\n", name); return 0; }              \
        memcpy(&api.field, &p, sizeof(p));                                                 \
    } while (0)
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(free_instance, "fmi2FreeInstance");
    LOAD(setup_experiment, "fmi2SetupExperiment");
    LOAD(enter_init, "fmi2EnterInitializationMode");
    LOAD(exit_init, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(get_real, "fmi2GetReal");
    LOAD(set_real, "fmi2SetReal");
    LOAD(do_step, "fmi2DoStep");
    LOAD(get_boolean_status, "fmi2GetBooleanStatus");
    LOAD(enter_event_mode, "fmi2EnterEventMode");
    LOAD(new_discrete_states, "fmi2NewDiscreteStates");
    LOAD(enter_continuous, "fmi2EnterContinuousTimeMode");
    LOAD(completed_step, "fmi2CompletedIntegratorStep");
    LOAD(set_time, "fmi2SetTime");
    LOAD(set_states, "fmi2SetContinuousStates");
    LOAD(get_states, "fmi2GetContinuousStates");
    LOAD(get_derivatives, "fmi2GetDerivatives");
#undef LOAD
    return 1;
}

static int parse_vrs(char *text, fmi2ValueReference *vr) {
    int n = 0;
    char *tok = strtok(text, ",");
    while (tok && n < MAX_VARS) {
        vr[n++] = (fmi2ValueReference)strtoul(tok, NULL, 10);
        tok = strtok(NULL, ",");
    }
    return n;
}

static int record(fmi2Component c, double t, const fmi2ValueReference *vr, int n) {
    double v[MAX_VARS];
    int i;
    if (api.get_real(c, vr, (size_t)n, v) > fmi2Warning) return 0;
    printf("%.17g", t);
    for (i = 0; i < n; i++) printf(",%.17g", v[i]);
    printf("\n");
    return 1;
}

/* event iteration of Model Exchange; 1 if the simulation is to stop */
static int event_iteration(fmi2Component c) {
    fmi2EventInfo info;
    memset(&info, 0, sizeof(info));
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded && !info.terminateSimulation)
        if (api.new_discrete_states(c, &info) > fmi2Warning) return -1;
    return info.terminateSimulation ? 1 : 0;
}

#define CHECK(call)                                                                        \
    do {                                                                                   \
        if ((call) > fmi2Warning) { fprintf(stderr, "%s failed\n", #call); goto fail; }    \
    } while (0)

int main(int argc, char **argv) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference out[MAX_VARS], par[MAX_VARS];
    double val[MAX_VARS], stop, dt, t = 0.0, *x = NULL, *dx = NULL;
    int n_out, n_par = 0, nx, me, i, rc = 1;
    long n = 0;
    library_t lib;
    fmi2Component c = NULL;
    if (argc < 8) {
        fprintf(stderr, "usage: %s LIBRARY GUID cs|me STOP DT NX VR,VR,... [VR=VALUE ...]\n",
                argv[0]);
        return 2;
    }
    me = strcmp(argv[3], "me") == 0;
    stop = atof(argv[4]);
    dt = atof(argv[5]);
    nx = atoi(argv[6]);
    n_out = parse_vrs(argv[7], out);
    for (i = 8; i < argc && n_par < MAX_VARS; i++) {
        char *eq = strchr(argv[i], '=');
        if (!eq) { fprintf(stderr, "bad start value %s\n", argv[i]); return 2; }
        par[n_par] = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        val[n_par++] = atof(eq + 1);
    }
    lib = open_library(argv[1]);
    if (!lib) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    if (!load(lib)) { close_library(lib); return 2; }
    c = api.instantiate("harness", me ? fmi2ModelExchange : fmi2CoSimulation, argv[2], NULL,
                        &cb, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); close_library(lib); return 1; }
    CHECK(api.setup_experiment(c, fmi2False, 0.0, 0.0, fmi2True, stop));
    CHECK(api.set_real(c, par, (size_t)n_par, val));
    CHECK(api.enter_init(c));
    CHECK(api.exit_init(c));
    printf("time");
    for (i = 0; i < n_out; i++) printf(",%u", (unsigned)out[i]);
    printf("\n");
    if (me) {
        x = (double *)calloc((size_t)(nx > 0 ? nx : 1), sizeof(double));
        dx = (double *)calloc((size_t)(nx > 0 ? nx : 1), sizeof(double));
        if (!x || !dx) goto fail;
        if (event_iteration(c) != 0) goto fail;
        CHECK(api.enter_continuous(c));
    }
    if (!record(c, t, out, n_out)) goto fail;
    while (t < stop - 1e-9 * dt) {
        double t_next = (double)(n + 1) * dt;
        if (me) {
            fmi2Boolean enter_event = fmi2False, terminate = fmi2False;
            CHECK(api.get_states(c, x, (size_t)nx));
            CHECK(api.get_derivatives(c, dx, (size_t)nx));
            for (i = 0; i < nx; i++) x[i] += (t_next - t) * dx[i];
            CHECK(api.set_time(c, t_next));
            CHECK(api.set_states(c, x, (size_t)nx));
            CHECK(api.completed_step(c, fmi2True, &enter_event, &terminate));
            t = t_next;
            if (terminate) { rc = 0; break; }
            if (enter_event) {
                int stop_now;
                CHECK(api.enter_event_mode(c));
                stop_now = event_iteration(c);
                if (stop_now < 0) goto fail;
                if (stop_now) { rc = 0; break; }
                CHECK(api.enter_continuous(c));
            }
        } else {
            fmi2Status st = api.do_step(c, t, t_next - t, fmi2True);
            if (st == fmi2Discard) {
                fmi2Boolean terminated = fmi2False;
                CHECK(api.get_boolean_status(c, fmi2Terminated, &terminated));
                if (terminated) { rc = 0; break; }
            }
            if (st > fmi2Warning) { fprintf(stderr, "fmi2DoStep failed\n"); goto fail; }
            t = t_next;
        }
        n++;
        if (!record(c, t, out, n_out)) goto fail;
    }
    if (t >= stop - 1e-9 * dt) rc = 0;
    api.terminate(c);
fail:
    if (c) api.free_instance(c);
    free(x);
    free(dx);
    close_library(lib);
    fflush(stdout);
    return rc;
}
