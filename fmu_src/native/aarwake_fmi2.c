/* aarwake native FMUs: the FMI 2.0 co-simulation interface, generic over a model (aarwake_model_api.h).
 *
 * The state machine follows FMI 2.0 co-simulation and the Reference-FMUs: every call checks the
 * instance's state and its arguments; a caller's mistake (wrong state, unknown value reference,
 * wrong type, null pointer) is answered fmi2Error with a logged message and leaves the instance as
 * it was; nothing here returns fmi2Fatal. A model that cannot initialize (a table it cannot use)
 * fails exitInitializationMode (fmi2Error, state error: only getters, reset and free remain).
 *
 * The step contract (docs/native_build.md): a step size that is not finite and > 0, or a step the
 * model discards (a non-finite input), answers fmi2Discard with the reason logged; the slave is
 * then in FMI 2.0's stepFailed state with fmi2GetBooleanStatus(fmi2Terminated) true and
 * fmi2GetRealStatus(fmi2LastSuccessfulTime) the end of the last good step, its outputs those of
 * that step: every master ends the run cleanly there (FMI 2.0, 4.2.3: with terminated true the
 * master stops). fmi2DoStep and fmi2SetReal are not allowed in stepFailed (fmi2Error); getters,
 * fmi2Terminate, fmi2Reset and fmi2FreeInstance are.
 *
 * Logging: the categories of the model description (logStatusWarning, logStatusDiscard,
 * logStatusError) are honoured by fmi2SetDebugLogging; a call that logged a warning returns
 * fmi2Warning whether or not the host reads it.
 */
#include "fmi2Functions.h"
#include "aarwake_glue.h"
#include "aarwake_model_api.h"
#include "aarwake_native_variables.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum {
    AW_INSTANTIATED = 1, AW_INITIALIZATION = 2, AW_STEP_COMPLETE = 4, AW_STEP_FAILED = 8, AW_TERMINATED = 16,
    AW_ERROR_STATE = 32
} aw_state;
#define AW_ANY_STATE (AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_COMPLETE | AW_STEP_FAILED | AW_TERMINATED | AW_ERROR_STATE)

static const char *state_name(aw_state s) {
    switch (s) {
    case AW_INSTANTIATED: return "instantiated";
    case AW_INITIALIZATION: return "initialization mode";
    case AW_STEP_COMPLETE: return "step complete";
    case AW_STEP_FAILED: return "step failed (a step was discarded: the simulation has ended; fmi2Reset starts again)";
    case AW_TERMINATED: return "terminated";
    default: return "error";
    }
}

typedef struct {
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    aw_log log;
    aw_state state;
    double time;       /* the end of the last good step (fmi2LastSuccessfulTime) */
    int terminated;    /* fmi2Terminated: a step was discarded, the simulation cannot go on */
    aw_model *model;
} aw_instance;

/* The log sink: hand the message to the host's logger as the format of a printf-like logger
 * (FMI 2.0 makes it one), so every '%' in it is doubled: a path with a '%' must not become a
 * conversion the logger would read arguments for. */
static void sink(void *glue, aw_status status, const char *category, const char *message) {
    const aw_instance *s = glue;
    char escaped[4096];
    if (strchr(message, '%') == NULL) { /* nothing to double (a warning's usual case): no copy */
        s->logger(s->env, s->name, (fmi2Status)status, category, message);
        return;
    }
    size_t o = 0;
    for (const char *p = message; *p && o + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[o++] = '%';
        escaped[o++] = *p;
    }
    escaped[o] = '\0';
    s->logger(s->env, s->name, (fmi2Status)status, category, escaped);
}

static fmi2Status caller_error(aw_instance *s, const char *function, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static fmi2Status caller_error(aw_instance *s, const char *function, const char *fmt, ...) {
    char message[1536];
    s->log.worst = AW_ERROR;
    if (!aw_log_enabled(&s->log, AW_ERROR)) return fmi2Error;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    aw_logf(&s->log, AW_ERROR, AW_MODEL_IDENTIFIER " '%s': %s: %s", s->name, function, message);
    return fmi2Error;
}

static int allowed(aw_instance *s, const char *function, int states) {
    if (s->state & states) return 1;
    caller_error(s, function, "not allowed in state %s (call sequence of FMI 2.0 co-simulation)", state_name(s->state));
    return 0;
}

/* the start of every function with an instance: a NULL one is an error (no one to log it to),
 * the log's worst status cleared so that the call returns what it logged */
#define CHECK(c, function, states)                                   \
    do {                                                             \
        if ((c) == NULL) return fmi2Error;                           \
        ((aw_instance *)(c))->log.worst = AW_OK;                     \
        if (!allowed((aw_instance *)(c), function, states)) return fmi2Error; \
    } while (0)

/* what the call returns: its own status or, if worse, the worst it logged (a warning) */
static fmi2Status result(const aw_instance *s, aw_status status) {
    return (fmi2Status)(s->log.worst > status ? s->log.worst : status);
}

/* ------------------------------------------------------------------ common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* FMI 2.0, 2.1.5: loggingOn false switches logging off; true with no categories switches all on;
 * true with categories switches on those only (each must be one the model description declares) */
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    CHECK(c, "fmi2SetDebugLogging", AW_ANY_STATE);
    aw_instance *s = c;
    char why[AW_GLUE_WHY];
    if (aw_glue_categories(loggingOn, nCategories, categories, &s->log.enabled, why))
        return caller_error(s, "fmi2SetDebugLogging", "%s", why);
    return fmi2OK;
}

static int hexval(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* the file path of a file: URI (file:///p, file://localhost/p, file:/p), percent-decoded,
 * without a trailing slash; NULL if it is not a file URI */
static char *path_of_uri(const char *uri) {
    const char *p;
    if (strncmp(uri, "file://localhost/", 17) == 0) p = uri + 16;
    else if (strncmp(uri, "file:///", 8) == 0) p = uri + 7;
    else if (strncmp(uri, "file:/", 6) == 0) p = uri + 5;
    else return NULL;
#ifdef _WIN32
    if (p[0] == '/' && p[1] && p[2] == ':') p++; /* /C:/... -> C:/... */
#endif
    char *out = malloc(strlen(p) + 1);
    if (out == NULL) return NULL;
    size_t o = 0;
    for (; *p; p++) {
        int hi, lo;
        if (*p == '%' && (hi = hexval(p[1])) >= 0 && (lo = hexval(p[2])) >= 0) {
            out[o++] = (char)(hi * 16 + lo);
            p += 2;
        } else {
            out[o++] = *p;
        }
    }
    while (o > 1 && out[o - 1] == '/') o--;
    out[o] = '\0';
    return out;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    aw_instance probe; /* logs before an instance exists */
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName ? instanceName : "?");
    if (functions != NULL && functions->logger != NULL) {
        probe.logger = functions->logger;
        probe.env = functions->componentEnvironment;
        probe.log.sink = sink;
    }
    probe.log.glue = &probe;
    probe.log.enabled = aw_glue_default_categories(loggingOn);
    if (instanceName == NULL || instanceName[0] == '\0') {
        aw_logf(&probe.log, AW_ERROR, AW_MODEL_IDENTIFIER ": fmi2Instantiate: instanceName is empty or NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        aw_logf(&probe.log, AW_ERROR, AW_MODEL_IDENTIFIER " '%s': fmi2Instantiate: this FMU is for co-simulation only "
                "(fmuType %d)", instanceName, (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, AW_GUID) != 0) {
        aw_logf(&probe.log, AW_ERROR, AW_MODEL_IDENTIFIER " '%s': fmi2Instantiate: GUID %s is not this binary's %s (the "
                "model description and the binary come from different builds)", instanceName,
                fmuGUID ? fmuGUID : "NULL", AW_GUID);
        return NULL;
    }
    char *resources = fmuResourceLocation ? path_of_uri(fmuResourceLocation) : NULL;
    if (resources == NULL) {
        aw_logf(&probe.log, AW_ERROR, AW_MODEL_IDENTIFIER " '%s': fmi2Instantiate: fmuResourceLocation %s is not a "
                "file: URI (the model's resources are found through it)", instanceName,
                fmuResourceLocation ? fmuResourceLocation : "NULL");
        return NULL;
    }
    aw_instance *s = calloc(1, sizeof *s);
    if (s == NULL) { free(resources); return NULL; }
    *s = probe;
    s->log.glue = s;
    s->name = aw_glue_copy_string(instanceName);
    if (s->name != NULL) s->model = aw_model_instantiate(instanceName, resources, &s->log);
    free(resources);
    if (s->model == NULL) { /* the model logged why */
        free(s->name);
        free(s);
        return NULL;
    }
    s->state = AW_INSTANTIATED;
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    aw_instance *s = c;
    if (s == NULL) return;
    aw_model_free(s->model);
    free(s->name);
    free(s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance;
    CHECK(c, "fmi2SetupExperiment", AW_INSTANTIATED);
    aw_instance *s = c;
    if (!isfinite(startTime) || (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime)))
        return caller_error(s, "fmi2SetupExperiment", "startTime %.6g s and stopTime %.6g s must be finite, stop >= start",
                            startTime, stopTime);
    s->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2EnterInitializationMode", AW_INSTANTIATED);
    ((aw_instance *)c)->state = AW_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2ExitInitializationMode", AW_INITIALIZATION);
    aw_instance *s = c;
    aw_status status = aw_model_initialize(s->model);
    if (status >= AW_ERROR) {
        s->state = AW_ERROR_STATE;
        return fmi2Error;
    }
    s->state = AW_STEP_COMPLETE;
    return result(s, status);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(c, "fmi2Terminate", AW_STEP_COMPLETE | AW_STEP_FAILED);
    ((aw_instance *)c)->state = AW_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(c, "fmi2Reset", AW_ANY_STATE);
    aw_instance *s = c;
    if (aw_model_reset(s->model) != AW_OK) return fmi2Error; /* logged; the instance as it was */
    s->state = AW_INSTANTIATED;
    s->time = 0.0;
    s->terminated = 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ getting and setting */
#define GET_STATES (AW_INITIALIZATION | AW_STEP_COMPLETE | AW_STEP_FAILED | AW_TERMINATED | AW_ERROR_STATE)
#define SET_STATES (AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_COMPLETE)

static fmi2Status check_refs(aw_instance *s, const char *function, const fmi2ValueReference vr[], size_t nvr,
                             const void *values, char type) {
    char why[AW_GLUE_WHY];
    return aw_glue_refs_problem(vr, nvr, values, type, why) ? caller_error(s, function, "%s", why) : fmi2OK;
}

static fmi2Status check_settable(aw_instance *s, const char *function, const fmi2ValueReference vr[], size_t nvr) {
    char why[AW_GLUE_WHY];
    if (aw_glue_settable_problem(vr, nvr, s->state != AW_STEP_COMPLETE, "fmi2ExitInitializationMode", why))
        return caller_error(s, function, "%s", why);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK(c, "fmi2GetReal", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2GetReal", vr, nvr, value, 'R') != fmi2OK) return fmi2Error;
    return nvr ? result(s, aw_model_get_real(s->model, vr, nvr, value)) : fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK(c, "fmi2GetInteger", GET_STATES);
    return check_refs(c, "fmi2GetInteger", vr, nvr, value, 'I'); /* no Integer: only nvr = 0 is right */
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    CHECK(c, "fmi2GetBoolean", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2GetBoolean", vr, nvr, value, 'B') != fmi2OK) return fmi2Error;
    aw_status status = AW_OK;
    for (size_t k = 0; k < nvr && status < AW_ERROR; k++) { /* fmi2Boolean is an int: one at a time, no cast of arrays */
        int v = 0;
        status = aw_model_get_boolean(s->model, &vr[k], 1, &v);
        value[k] = v ? fmi2True : fmi2False;
    }
    return result(s, status);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    CHECK(c, "fmi2GetString", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2GetString", vr, nvr, value, 'S') != fmi2OK) return fmi2Error;
    return nvr ? result(s, aw_model_get_string(s->model, vr, nvr, value)) : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK(c, "fmi2SetReal", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2SetReal", vr, nvr, value, 'R') != fmi2OK) return fmi2Error;
    if (check_settable(s, "fmi2SetReal", vr, nvr) != fmi2OK) return fmi2Error;
    return nvr ? result(s, aw_model_set_real(s->model, vr, nvr, value)) : fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    CHECK(c, "fmi2SetInteger", SET_STATES);
    return check_refs(c, "fmi2SetInteger", vr, nvr, value, 'I');
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK(c, "fmi2SetBoolean", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2SetBoolean", vr, nvr, value, 'B') != fmi2OK) return fmi2Error;
    if (check_settable(s, "fmi2SetBoolean", vr, nvr) != fmi2OK) return fmi2Error;
    aw_status status = AW_OK;
    for (size_t k = 0; k < nvr && status < AW_ERROR; k++) {
        int v = value[k] != fmi2False;
        status = aw_model_set_boolean(s->model, &vr[k], 1, &v);
    }
    return result(s, status);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    CHECK(c, "fmi2SetString", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2SetString", vr, nvr, value, 'S') != fmi2OK) return fmi2Error;
    if (check_settable(s, "fmi2SetString", vr, nvr) != fmi2OK) return fmi2Error;
    for (size_t k = 0; k < nvr; k++)
        if (value[k] == NULL) return caller_error(s, "fmi2SetString", "value[%lu] is NULL", (unsigned long)k);
    return nvr ? result(s, aw_model_set_string(s->model, vr, nvr, value)) : fmi2OK;
}

/* ------------------------------------------------------------------ what this FMU does not do */
static fmi2Status unsupported(fmi2Component c, const char *function, const char *why) {
    if (c == NULL) return fmi2Error;
    return caller_error(c, function, "not supported by this FMU (%s)", why);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate; return unsupported(c, "fmi2GetFMUstate", "canGetAndSetFMUstate is false");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate; return unsupported(c, "fmi2SetFMUstate", "canGetAndSetFMUstate is false");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate; return unsupported(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate is false");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate; (void)size; return unsupported(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate is false");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    (void)FMUstate; (void)serializedState; (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate is false");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    (void)serializedState; (void)size; (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate is false");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}
fmi2Status fmi2CancelStep(fmi2Component c) {
    return unsupported(c, "fmi2CancelStep", "doStep never runs asynchronously");
}

/* ------------------------------------------------------------------ stepping */
/* the step is over: the simulation cannot go on (see the file's head) */
static fmi2Status step_failed(aw_instance *s) {
    s->state = AW_STEP_FAILED;
    s->terminated = 1;
    return fmi2Discard;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi2DoStep", AW_STEP_COMPLETE);
    aw_instance *s = c;
    if (!(isfinite(communicationStepSize) && communicationStepSize > 0.0) || !isfinite(currentCommunicationPoint)) {
        aw_logf(&s->log, AW_DISCARD, AW_MODEL_IDENTIFIER " '%s' in the step from t = %.6g s: the communication step "
                "size must be a finite number > 0 s and the time finite, got %.6g s; step discarded, outputs keep "
                "their last values, the simulation ends at t = %.6g s", s->name, currentCommunicationPoint,
                communicationStepSize, s->time);
        return step_failed(s);
    }
    aw_status status = aw_model_do_step(s->model, currentCommunicationPoint, communicationStepSize);
    if (status >= AW_DISCARD) return step_failed(s); /* the model logged why */
    s->time = currentCommunicationPoint + communicationStepSize;
    return result(s, status);
}

/* The status functions (FMI 2.0, 4.2.3): allowed once stepping began; a kind this FMU cannot
 * answer is fmi2Discard (it never runs asynchronously, so nothing is ever pending) */
#define STATUS_STATES (AW_STEP_COMPLETE | AW_STEP_FAILED | AW_TERMINATED)

static fmi2Status no_such_status(aw_instance *s, const char *function, fmi2StatusKind kind) {
    aw_logf(&s->log, AW_DISCARD, AW_MODEL_IDENTIFIER " '%s': %s: status kind %d is not one this function answers "
            "here (fmi2DoStep never runs asynchronously: nothing is pending)", s->name, function, (int)kind);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value) {
    CHECK(c, "fmi2GetStatus", STATUS_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetStatus", "value is NULL");
    return no_such_status(c, "fmi2GetStatus", kind); /* fmi2DoStepStatus is for a pending step only */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    CHECK(c, "fmi2GetRealStatus", STATUS_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetRealStatus", "value is NULL");
    if (kind != fmi2LastSuccessfulTime) return no_such_status(c, "fmi2GetRealStatus", kind);
    *value = ((aw_instance *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value) {
    CHECK(c, "fmi2GetIntegerStatus", STATUS_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetIntegerStatus", "value is NULL");
    return no_such_status(c, "fmi2GetIntegerStatus", kind); /* FMI 2.0 defines no Integer status */
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value) {
    CHECK(c, "fmi2GetBooleanStatus", STATUS_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetBooleanStatus", "value is NULL");
    if (kind != fmi2Terminated) return no_such_status(c, "fmi2GetBooleanStatus", kind);
    *value = ((aw_instance *)c)->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String *value) {
    CHECK(c, "fmi2GetStringStatus", STATUS_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetStringStatus", "value is NULL");
    return no_such_status(c, "fmi2GetStringStatus", kind); /* fmi2PendingStatus: nothing is ever pending */
}
