/* The FMU's front binary: every FMI 2.0 co-simulation call checked against the FMI state
 * machine and the variables' declared ranges, then passed to the pythonfmu binary beside it.
 *
 * pythonfmu maps a refused step to fmi2Discard and any Python exception to fmi2Fatal, so an
 * importer could never see fmi2Error for bad use. This layer refuses bad use itself, with
 * fmi2Error and a logged message naming the variable or argument, before Python is reached:
 * a call out of the FMI state machine's order (a step before initialisation), a step size or
 * communication point that is not a positive finite time or not where the last step ended,
 * a value that is not finite or out of its variable's range, a fixed parameter set after
 * initialisation, an output set, an unknown value reference, and a robot whose parameters
 * the model refuses at fmi2ExitInitializationMode. After fmi2Error the instance is in FMI's
 * error state: it answers fmi2Get*, fmi2Reset and fmi2FreeInstance and refuses the rest.
 *
 * omni_analysis.fmu.export_fmu compiles this file with a generated table of the FMU's
 * variables (guard_variables.h, from its modelDescription.xml) and renames pythonfmu's
 * binary to <modelIdentifier>_pythonfmu; nothing here touches Python.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the FMI 2.0 types this file needs (as fmi2TypesPlatform.h / fmi2FunctionTypes.h) */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated
} fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#else
#define EXPORT __attribute__((visibility("default")))
#endif

/* ---- the variables (generated) */
enum kind { INPUT, FIXED, OUTPUT, LOCAL };
enum rule { FINITE, POSITIVE, NONNEGATIVE, EVEN_AT_LEAST_2, ANY };
enum type { REAL, INTEGER, BOOLEAN, STRING };
typedef struct {
    fmi2ValueReference vr;
    enum type type;
    enum kind kind;
    enum rule rule;
    const char *name;
    const char *unit;
} variable;
#include "guard_variables.h" /* VARIABLES[], N_VARIABLES, VALID_VR, INNER_SUFFIX */

/* ---- the instance */
enum state { INSTANTIATED, INITIALISING, STEPPING, TERMINATED, ERROR, FATAL };
static const char *STATE_NAMES[] = {"instantiated", "initialisation mode", "stepping",
                                    "terminated", "error (after an fmi2Error)", "fatal"};

typedef struct {
    fmi2Status (*SetDebugLogging)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
    fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
    fmi2Status (*GetBoolean)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
    fmi2Status (*GetString)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Integer[]);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Boolean[]);
    fmi2Status (*SetString)(fmi2Component, const fmi2ValueReference[], size_t,
                            const fmi2String[]);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*CancelStep)(fmi2Component);
    fmi2Status (*GetStatus)(fmi2Component, const fmi2StatusKind, fmi2Status *);
    fmi2Status (*GetRealStatus)(fmi2Component, const fmi2StatusKind, fmi2Real *);
    fmi2Status (*GetIntegerStatus)(fmi2Component, const fmi2StatusKind, fmi2Integer *);
    fmi2Status (*GetBooleanStatus)(fmi2Component, const fmi2StatusKind, fmi2Boolean *);
    fmi2Status (*GetStringStatus)(fmi2Component, const fmi2StatusKind, fmi2String *);
} inner_functions;

typedef struct {
    fmi2Component inner;
    enum state state;
    double start_time, last_end; /* where the next step must start */
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    char *name;
} instance;

static inner_functions INNER;
static void *INNER_LIBRARY = NULL;

static void refuse_log(instance *c, fmi2Status status, const char *format, ...) {
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    for (char *p = message; *p; ++p) /* the importer's logger may read it as a format */
        if (*p == '%') *p = ' ';
    if (c && c->logger)
        c->logger(c->environment, c->name, status, status == fmi2Error ? "logStatusError" :
                  "logStatusFatal", message);
    else
        fprintf(stderr, "%s\n", message);
}

/* fmi2Error with its message; the instance enters FMI's error state */
static fmi2Status refuse(instance *c, const char *format, ...) {
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    refuse_log(c, fmi2Error, "%s", message);
    if (c && c->state != FATAL) c->state = ERROR;
    return fmi2Error;
}

/* the shortest of %.15g / %.17g that reads back as the value */
static const char *shown(double value, char *buffer) {
    snprintf(buffer, 32, "%.15g", value);
    if (isfinite(value) && strtod(buffer, NULL) != value) snprintf(buffer, 32, "%.17g", value);
    return buffer;
}

static fmi2Status passed(instance *c, fmi2Status status) {
    if (status == fmi2Error && c->state != FATAL) c->state = ERROR;
    if (status == fmi2Fatal) c->state = FATAL;
    return status;
}

static int load_inner(void) {
    if (INNER_LIBRARY) return 1;
    Dl_info info;
    if (!dladdr((void *)&load_inner, &info) || !info.dli_fname) return 0;
    char path[4096];
    const char *dot = strrchr(info.dli_fname, '.');
    if (!dot || (size_t)(dot - info.dli_fname) + strlen(INNER_SUFFIX) + 16 > sizeof path)
        return 0;
    snprintf(path, sizeof path, "%.*s%s%s", (int)(dot - info.dli_fname), info.dli_fname,
             INNER_SUFFIX, dot);
    int flags = RTLD_NOW | RTLD_LOCAL;
#ifdef RTLD_DEEPBIND
    flags |= RTLD_DEEPBIND; /* its fmi2 symbols bind to itself, never to these */
#endif
    void *lib = dlopen(path, flags);
    if (!lib) {
        fprintf(stderr, "omni_analysis FMU: cannot load %s: %s\n", path, dlerror());
        return 0;
    }
#define BIND(f)                                                            \
    if (!(*(void **)(&INNER.f) = dlsym(lib, "fmi2" #f))) {                 \
        fprintf(stderr, "omni_analysis FMU: %s has no fmi2" #f "\n", path); \
        return 0;                                                          \
    }
    BIND(SetDebugLogging) BIND(Instantiate) BIND(FreeInstance) BIND(SetupExperiment)
    BIND(EnterInitializationMode) BIND(ExitInitializationMode) BIND(Terminate) BIND(Reset)
    BIND(GetReal) BIND(GetInteger) BIND(GetBoolean) BIND(GetString) BIND(SetReal)
    BIND(SetInteger) BIND(SetBoolean) BIND(SetString) BIND(DoStep) BIND(CancelStep)
    BIND(GetStatus) BIND(GetRealStatus) BIND(GetIntegerStatus) BIND(GetBooleanStatus)
    BIND(GetStringStatus)
#undef BIND
    INNER_LIBRARY = lib; /* kept loaded: an embedded Python is not unloaded safely */
    return 1;
}

static const variable *find(fmi2ValueReference vr, enum type type) {
    for (size_t k = 0; k < N_VARIABLES; ++k)
        if (VARIABLES[k].vr == vr && VARIABLES[k].type == type) return &VARIABLES[k];
    return NULL;
}

static const char *TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};

/* A call allowed only in the given states; otherwise fmi2Error naming the call and state. */
static int allowed(instance *c, const char *call, unsigned states) {
    if (!c) return 0;
    if (states & (1u << c->state)) return 1;
    if (c->state == FATAL) return 0;
    if (c->state == ERROR)
        refuse(c, "%s refused: the instance is in FMI's error state after an earlier fmi2Error;"
                  " call fmi2Reset (or fmi2FreeInstance)", call);
    else if (c->state == INSTANTIATED && !strcmp(call, "fmi2DoStep"))
        refuse(c, "doStep before the FMU was initialised: call fmi2EnterInitializationMode and "
                  "fmi2ExitInitializationMode first (the instance is %s)",
               STATE_NAMES[c->state]);
    else
        refuse(c, "%s is not allowed while the instance is %s (the FMI 2.0 co-simulation "
                  "state machine)", call, STATE_NAMES[c->state]);
    return 0;
}
#define IN(s) (1u << (s))
#define READABLE (IN(INITIALISING) | IN(STEPPING) | IN(TERMINATED) | IN(ERROR))
#define SETTABLE (IN(INSTANTIATED) | IN(INITIALISING) | IN(STEPPING))

/* Every value checked before any is passed on: a refused call sets none. */
static int settable(instance *c, const char *call, const fmi2ValueReference vr[], size_t nvr,
                    enum type type, const double *values) {
    char a[32];
    for (size_t k = 0; k < nvr; ++k) {
        const variable *v = find(vr[k], type);
        if (!v) {
            refuse(c, "%s: no %s variable has value reference %u", call, TYPE_NAMES[type],
                   vr[k]);
            return 0;
        }
        if (v->kind == OUTPUT || v->kind == LOCAL) {
            refuse(c, "%s: %s is an output of the FMU; it cannot be set", call, v->name);
            return 0;
        }
        if (v->kind == FIXED && c->state == STEPPING) {
            refuse(c, "parameter %s cannot change after initialisation (it is fixed): set it "
                      "before fmi2ExitInitializationMode, or fmi2Reset first; got %s",
                   v->name, shown(values[k], a));
            return 0;
        }
        double x = values[k];
        const char *what = v->kind == INPUT ? "input" : "parameter";
        if (!isfinite(x) && v->rule != ANY) {
            if (v->kind == INPUT && !strcmp(v->unit, "V"))
                refuse(c, "input %s = %s is not a finite voltage [V]", v->name, shown(x, a));
            else
                refuse(c, "%s %s = %s must be finite [%s]", what, v->name, shown(x, a), v->unit);
            return 0;
        }
        if ((v->rule == POSITIVE && !(x > 0)) || (v->rule == NONNEGATIVE && !(x >= 0))) {
            refuse(c, "%s %s = %s must be %s [%s]", what, v->name, shown(x, a),
                   v->rule == POSITIVE ? "positive" : "zero or positive", v->unit);
            return 0;
        }
        if (v->rule == EVEN_AT_LEAST_2 && (x < 2 || fmod(x, 2.0) != 0)) {
            refuse(c, "parameter %s = %s must be an even integer >= 2", v->name, shown(x, a));
            return 0;
        }
    }
    return 1;
}

/* ---- the FMI 2.0 co-simulation functions */
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *f,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    if (!f || !f->logger) return NULL;
    instance probe = {NULL, INSTANTIATED, 0.0, 0.0, f->logger, f->componentEnvironment,
                      (char *)(name ? name : "")};
    if (type != fmi2CoSimulation) {
        refuse_log(&probe, fmi2Error, "fmi2Instantiate: this FMU is for co-simulation only");
        return NULL;
    }
    if (!load_inner()) {
        refuse_log(&probe, fmi2Error, "fmi2Instantiate: cannot load the FMU's Python binary "
                                      "(<modelIdentifier>%s beside this one)", INNER_SUFFIX);
        return NULL;
    }
    instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->name = strdup(name ? name : "");
    c->logger = f->logger;
    c->environment = f->componentEnvironment;
    c->inner = INNER.Instantiate(name, type, guid, resources, f, visible, loggingOn);
    if (!c->inner) {
        free(c->name);
        free(c);
        return NULL;
    }
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component component) {
    instance *c = component;
    if (!c) return;
    INNER.FreeInstance(c->inner);
    free(c->name);
    free(c);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean on, size_t n,
                                      const fmi2String categories[]) {
    instance *c = component;
    if (!c) return fmi2Error;
    return passed(c, INNER.SetDebugLogging(c->inner, on, n, categories));
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined,
                                      fmi2Real tolerance, fmi2Real startTime,
                                      fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    instance *c = component;
    char a[32];
    if (!allowed(c, "fmi2SetupExperiment", IN(INSTANTIATED))) return fmi2Error;
    if (!isfinite(startTime))
        return refuse(c, "fmi2SetupExperiment: startTime = %s must be a finite time [s]",
                      shown(startTime, a));
    if (stopTimeDefined && !(stopTime >= startTime))
        return refuse(c, "fmi2SetupExperiment: stopTime = %s must not be before startTime",
                      shown(stopTime, a));
    c->start_time = c->last_end = startTime;
    return passed(c, INNER.SetupExperiment(c->inner, toleranceDefined, tolerance, startTime,
                                           stopTimeDefined, stopTime));
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    instance *c = component;
    if (!allowed(c, "fmi2EnterInitializationMode", IN(INSTANTIATED))) return fmi2Error;
    fmi2Status status = INNER.EnterInitializationMode(c->inner);
    if (status <= fmi2Warning) c->state = INITIALISING;
    return passed(c, status);
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    instance *c = component;
    if (!allowed(c, "fmi2ExitInitializationMode", IN(INITIALISING))) return fmi2Error;
    fmi2Status status = INNER.ExitInitializationMode(c->inner);
    if (status > fmi2Warning) return passed(c, status);
    c->state = STEPPING;
    c->last_end = c->start_time;
    fmi2ValueReference vr = VALID_VR;
    fmi2Boolean valid = 0;
    status = INNER.GetBoolean(c->inner, &vr, 1, &valid);
    if (status > fmi2Warning) return passed(c, status);
    if (!valid) /* the model logged which parameter it refused */
        return refuse(c, "fmi2ExitInitializationMode: the robot's parameters are not valid "
                         "(see the message above)");
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component component) {
    instance *c = component;
    if (!allowed(c, "fmi2Terminate", IN(STEPPING))) return fmi2Error;
    fmi2Status status = INNER.Terminate(c->inner);
    if (status <= fmi2Warning) c->state = TERMINATED;
    return passed(c, status);
}

EXPORT fmi2Status fmi2Reset(fmi2Component component) {
    instance *c = component;
    if (!allowed(c, "fmi2Reset", SETTABLE | IN(TERMINATED) | IN(ERROR))) return fmi2Error;
    fmi2Status status = INNER.Reset(c->inner);
    if (status <= fmi2Warning) {
        c->state = INSTANTIATED;
        c->start_time = c->last_end = 0.0;
    }
    return passed(c, status);
}

#define GETTER(T, type_)                                                                     \
    EXPORT fmi2Status fmi2Get##T(fmi2Component component, const fmi2ValueReference vr[],     \
                                 size_t nvr, fmi2##T values[]) {                             \
        instance *c = component;                                                             \
        if (!allowed(c, "fmi2Get" #T, READABLE | IN(INSTANTIATED))) return fmi2Error;       \
        for (size_t k = 0; k < nvr; ++k)                                                     \
            if (!find(vr[k], type_))                                                         \
                return refuse(c, "fmi2Get" #T ": no " #T " variable has value reference %u", \
                              vr[k]);                                                        \
        return passed(c, INNER.Get##T(c->inner, vr, nvr, values));                          \
    }
GETTER(Real, REAL)
GETTER(Integer, INTEGER)
GETTER(Boolean, BOOLEAN)
GETTER(String, STRING)

static fmi2Status set_numbers(instance *c, const char *call, const fmi2ValueReference vr[],
                              size_t nvr, enum type type, const double *values) {
    if (!allowed(c, call, SETTABLE)) return fmi2Error;
    if (!settable(c, call, vr, nvr, type, values)) return fmi2Error;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[],
                              size_t nvr, const fmi2Real values[]) {
    instance *c = component;
    if (set_numbers(c, "fmi2SetReal", vr, nvr, REAL, values) != fmi2OK) return fmi2Error;
    return passed(c, INNER.SetReal(c->inner, vr, nvr, values));
}

#define INT_SETTER(T, type_)                                                                \
    EXPORT fmi2Status fmi2Set##T(fmi2Component component, const fmi2ValueReference vr[],    \
                                 size_t nvr, const fmi2##T values[]) {                      \
        instance *c = component;                                                            \
        double *as_real = malloc((nvr ? nvr : 1) * sizeof *as_real);                        \
        if (!as_real) return refuse(c, "fmi2Set" #T ": out of memory");                    \
        for (size_t k = 0; k < nvr; ++k) as_real[k] = (double)values[k];                    \
        fmi2Status status = set_numbers(c, "fmi2Set" #T, vr, nvr, type_, as_real);          \
        free(as_real);                                                                      \
        if (status != fmi2OK) return fmi2Error;                                             \
        return passed(c, INNER.Set##T(c->inner, vr, nvr, values));                         \
    }
INT_SETTER(Integer, INTEGER)
INT_SETTER(Boolean, BOOLEAN)

EXPORT fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[],
                                size_t nvr, const fmi2String values[]) {
    instance *c = component;
    if (!allowed(c, "fmi2SetString", SETTABLE)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k)
        if (!find(vr[k], STRING))
            return refuse(c, "fmi2SetString: no String variable has value reference %u",
                          vr[k]);
    return passed(c, INNER.SetString(c->inner, vr, nvr, values));
}

EXPORT fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                             fmi2Real communicationStepSize,
                             fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    instance *c = component;
    char a[32], b[32];
    if (!allowed(c, "fmi2DoStep", IN(STEPPING))) return fmi2Error;
    if (!(isfinite(communicationStepSize) && communicationStepSize > 0))
        return refuse(c, "communicationStepSize = %s must be a positive finite time [s]",
                      shown(communicationStepSize, a));
    double t = currentCommunicationPoint, end = c->last_end;
    if (!isfinite(t) || fabs(t - end) > 1e-9 * fmax(1.0, fabs(end)))
        return refuse(c, "currentCommunicationPoint = %s s must be where the last step ended "
                         "(%s s): the FMU cannot go back or skip time", shown(t, a),
                      shown(end, b));
    fmi2Status status = INNER.DoStep(c->inner, t, communicationStepSize,
                                     noSetFMUStatePriorToCurrentPoint);
    if (status <= fmi2Warning) c->last_end = t + communicationStepSize;
    return passed(c, status);
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component component) {
    instance *c = component;
    if (!allowed(c, "fmi2CancelStep", IN(STEPPING))) return fmi2Error;
    return passed(c, INNER.CancelStep(c->inner));
}

#define STATUS_GETTER(T, out_type)                                                      \
    EXPORT fmi2Status fmi2Get##T##Status(fmi2Component component, const fmi2StatusKind s, \
                                         out_type *value) {                             \
        instance *c = component;                                                        \
        if (!allowed(c, "fmi2Get" #T "Status", READABLE)) return fmi2Error;             \
        return passed(c, INNER.Get##T##Status(c->inner, s, value));                    \
    }
STATUS_GETTER(, fmi2Status)
STATUS_GETTER(Real, fmi2Real)
STATUS_GETTER(Integer, fmi2Integer)
STATUS_GETTER(Boolean, fmi2Boolean)
STATUS_GETTER(String, fmi2String)

/* ---- what the FMU does not declare (canGetAndSetFMUstate, directional derivatives false) */
#define NOT_PROVIDED(call)                                                                  \
    instance *c = component;                                                                \
    if (!c) return fmi2Error;                                                               \
    return refuse(c, call " is not provided by this FMU (its capability flag is false)");

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *s) {
    (void)s;
    NOT_PROVIDED("fmi2GetFMUstate")
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate s) {
    (void)s;
    NOT_PROVIDED("fmi2SetFMUstate")
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *s) {
    (void)s;
    NOT_PROVIDED("fmi2FreeFMUstate")
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate s,
                                             size_t *n) {
    (void)s, (void)n;
    NOT_PROVIDED("fmi2SerializedFMUstateSize")
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate s,
                                        fmi2Byte bytes[], size_t n) {
    (void)s, (void)bytes, (void)n;
    NOT_PROVIDED("fmi2SerializeFMUstate")
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte bytes[],
                                          size_t n, fmi2FMUstate *s) {
    (void)s, (void)bytes, (void)n;
    NOT_PROVIDED("fmi2DeSerializeFMUstate")
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component component,
                                               const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz,
                                               const fmi2Real du[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    NOT_PROVIDED("fmi2GetDirectionalDerivative")
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component component,
                                              const fmi2ValueReference vr[], size_t nvr,
                                              const fmi2Integer order[],
                                              const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    NOT_PROVIDED("fmi2SetRealInputDerivatives")
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component component,
                                               const fmi2ValueReference vr[], size_t nvr,
                                               const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    NOT_PROVIDED("fmi2GetRealOutputDerivatives")
}
