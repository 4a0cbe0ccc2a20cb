/* aarwake native FMUs: the FMI 3.0 co-simulation interface, generic over a model (aarwake_model_api.h).
 *
 * The same model source as the FMI 2.0 glue (aarwake_fmi2.c), in FMI 3.0's terms: Float64,
 * Boolean and String variables with the declaration's value references, plus the independent
 * variable `time` (value reference AW_N_VARIABLES, get only); instantiationToken is the build's
 * GUID; the state machine is FMI 3.0 co-simulation without event mode (instantiated,
 * initialization mode, step mode, terminated; error after a failed initialization), and every
 * caller's mistake (wrong state, unknown value reference, wrong type, a NULL pointer, nValues
 * not the number of scalars) is fmi3Error with a logged message; nothing returns fmi3Fatal.
 *
 * The step contract: fmi3DoStep never returns early. A step size that is not finite and > 0, or
 * a step the model discards (a non-finite input), answers fmi3Discard with the reason logged,
 * *terminateSimulation true and *lastSuccessfulTime the end of the last good step, the outputs
 * those of that step; the importer is to call fmi3Terminate (FMI 3.0, 4.2.1). The instance has
 * then asked to end: fmi3DoStep and fmi3SetFloat64 answer fmi3Error; getters, fmi3Terminate,
 * fmi3Reset and fmi3FreeInstance work. A call that logged a warning returns fmi3Warning; the
 * log categories are the FMI 2.0 build's.
 */
#include "fmi3Functions.h"
#include "aarwake_glue.h"
#include "aarwake_model_api.h"
#include "aarwake_native_variables.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the model API's value references are unsigned int: FMI 3.0's are uint32_t, the same here */
typedef char aw_static_assert_value_reference_is_unsigned[sizeof(fmi3ValueReference) == sizeof(unsigned) ? 1 : -1];

/* the independent variable, after the declared ones */
#define AW_VR_TIME ((fmi3ValueReference)AW_N_VARIABLES)

typedef enum {
    AW_INSTANTIATED = 1, AW_INITIALIZATION = 2, AW_STEP_MODE = 4, AW_TERMINATED = 8, AW_ERROR_STATE = 16
} aw_state;
#define AW_ANY_STATE (AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_MODE | AW_TERMINATED | AW_ERROR_STATE)
#define GET_STATES (AW_INITIALIZATION | AW_STEP_MODE | AW_TERMINATED | AW_ERROR_STATE)
#define SET_STATES (AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_MODE)

static const char *state_name(aw_state s) {
    switch (s) {
    case AW_INSTANTIATED: return "Instantiated";
    case AW_INITIALIZATION: return "Initialization Mode";
    case AW_STEP_MODE: return "Step Mode";
    case AW_TERMINATED: return "Terminated";
    default: return "error (a failed initialization: only getters, fmi3Reset and fmi3FreeInstance)";
    }
}

typedef struct {
    char *name;
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
    aw_log log;
    aw_state state;
    double time;   /* the end of the last good step */
    int ended;     /* a step was discarded: the FMU asked to terminate */
    aw_model *model;
} aw_instance;

/* FMI 3.0's logger takes the message as it is (no format) */
static void sink(void *glue, aw_status status, const char *category, const char *message) {
    const aw_instance *s = glue;
    s->logger(s->env, (fmi3Status)status, category, message);
}

static fmi3Status caller_error(aw_instance *s, const char *function, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static fmi3Status caller_error(aw_instance *s, const char *function, const char *fmt, ...) {
    char message[1536];
    s->log.worst = AW_ERROR;
    if (!aw_log_enabled(&s->log, AW_ERROR)) return fmi3Error;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    aw_logf(&s->log, AW_ERROR, AW_MODEL_IDENTIFIER " '%s': %s: %s", s->name, function, message);
    return fmi3Error;
}

static int allowed(aw_instance *s, const char *function, int states) {
    if (s->state & states) return 1;
    caller_error(s, function, "not allowed in state %s (FMI 3.0 co-simulation without event mode)",
                 state_name(s->state));
    return 0;
}

#define CHECK(c, function, states)                                              \
    do {                                                                        \
        if ((c) == NULL) return fmi3Error;                                      \
        ((aw_instance *)(c))->log.worst = AW_OK;                                \
        if (!allowed((aw_instance *)(c), function, states)) return fmi3Error;   \
    } while (0)

static fmi3Status result(const aw_instance *s, aw_status status) {
    return (fmi3Status)(s->log.worst > status ? s->log.worst : status);
}

/* ------------------------------------------------------------------ common functions */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[]) {
    CHECK(c, "fmi3SetDebugLogging", AW_ANY_STATE);
    aw_instance *s = c;
    char why[AW_GLUE_WHY];
    if (aw_glue_categories(loggingOn, nCategories, categories, &s->log.enabled, why))
        return caller_error(s, "fmi3SetDebugLogging", "%s", why);
    return fmi3OK;
}

static void log_before_instance(fmi3String name, fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                const char *fmt, const char *a, const char *b) {
    char message[2048];
    if (logger == NULL) return;
    snprintf(message, sizeof message, fmt, name ? name : "?", a, b);
    logger(env, fmi3Error, "logStatusError", message);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    const char *fn = AW_MODEL_IDENTIFIER " '%s': fmi3InstantiateCoSimulation: %s%s";
    if (instanceName == NULL || instanceName[0] == '\0') {
        log_before_instance(instanceName, instanceEnvironment, logMessage, fn, "instanceName is empty or NULL", "");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, AW_GUID) != 0) {
        log_before_instance(instanceName, instanceEnvironment, logMessage, fn, "the instantiationToken is not this "
                            "binary's (the model description and the binary come from different builds): ",
                            instantiationToken ? instantiationToken : "NULL");
        return NULL;
    }
    if (eventModeUsed || nRequiredIntermediateVariables > 0) {
        log_before_instance(instanceName, instanceEnvironment, logMessage, fn, eventModeUsed ? "event mode is not "
                            "provided (hasEventMode is false)" : "intermediate variables are not provided "
                            "(providesIntermediateUpdate is false)", "");
        return NULL;
    }
    if (resourcePath == NULL || resourcePath[0] == '\0') {
        log_before_instance(instanceName, instanceEnvironment, logMessage, fn, "resourcePath is empty or NULL (the "
                            "model's resources are found through it)", "");
        return NULL;
    }
    char *resources = aw_glue_copy_string(resourcePath);
    aw_instance *s = calloc(1, sizeof *s);
    if (resources == NULL || s == NULL) { free(resources); free(s); return NULL; }
    size_t n = strlen(resources);
    while (n > 1 && (resources[n - 1] == '/' || resources[n - 1] == '\\')) resources[--n] = '\0';
    s->logger = logMessage;
    s->env = instanceEnvironment;
    s->log.sink = logMessage != NULL ? sink : NULL;
    s->log.glue = s;
    s->log.enabled = aw_glue_default_categories(loggingOn);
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

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage) {
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    log_before_instance(instanceName, instanceEnvironment, logMessage, AW_MODEL_IDENTIFIER " '%s': %s%s",
                        "fmi3InstantiateModelExchange: this FMU is for co-simulation only", "");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn; (void)clockUpdate;
    (void)lockPreemption; (void)unlockPreemption;
    log_before_instance(instanceName, instanceEnvironment, logMessage, AW_MODEL_IDENTIFIER " '%s': %s%s",
                        "fmi3InstantiateScheduledExecution: this FMU is for co-simulation only", "");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
    aw_instance *s = c;
    if (s == NULL) return;
    aw_model_free(s->model);
    free(s->name);
    free(s);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance;
    CHECK(c, "fmi3EnterInitializationMode", AW_INSTANTIATED);
    aw_instance *s = c;
    if (!isfinite(startTime) || (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime)))
        return caller_error(s, "fmi3EnterInitializationMode", "startTime %.6g s and stopTime %.6g s must be finite, "
                            "stop >= start", startTime, stopTime);
    s->time = startTime;
    s->state = AW_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    CHECK(c, "fmi3ExitInitializationMode", AW_INITIALIZATION);
    aw_instance *s = c;
    aw_status status = aw_model_initialize(s->model);
    if (status >= AW_ERROR) {
        s->state = AW_ERROR_STATE;
        return fmi3Error;
    }
    s->state = AW_STEP_MODE; /* co-simulation without event mode */
    return result(s, status);
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    CHECK(c, "fmi3Terminate", AW_STEP_MODE);
    ((aw_instance *)c)->state = AW_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    CHECK(c, "fmi3Reset", AW_ANY_STATE);
    aw_instance *s = c;
    if (aw_model_reset(s->model) != AW_OK) return fmi3Error; /* logged; the instance as it was */
    s->state = AW_INSTANTIATED;
    s->time = 0.0;
    s->ended = 0;
    return fmi3OK;
}

/* ------------------------------------------------------------------ getting and setting */
static fmi3Status check_refs(aw_instance *s, const char *function, const fmi3ValueReference vr[], size_t nvr,
                             const void *values, size_t nValues, char type) {
    char why[AW_GLUE_WHY];
    if (aw_glue_refs_problem(vr, nvr, values, type, why)) return caller_error(s, function, "%s", why);
    if (nValues != nvr) /* every variable is a scalar */
        return caller_error(s, function, "nValues = %lu, but the %lu variables are scalars", (unsigned long)nValues,
                            (unsigned long)nvr);
    return fmi3OK;
}

static fmi3Status check_settable(aw_instance *s, const char *function, const fmi3ValueReference vr[], size_t nvr) {
    char why[AW_GLUE_WHY];
    if (s->ended)
        return caller_error(s, function, "the FMU asked to terminate (a discarded step at t = %.6g s): call "
                            "fmi3Terminate, or fmi3Reset to start again", s->time);
    if (aw_glue_settable_problem(vr, nvr, s->state != AW_STEP_MODE, "fmi3ExitInitializationMode", why))
        return caller_error(s, function, "%s", why);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    CHECK(c, "fmi3GetFloat64", GET_STATES);
    aw_instance *s = c;
    char why[AW_GLUE_WHY];
    if ((nvr > 0 && (vr == NULL || values == NULL)) || nValues != nvr)
        return check_refs(s, "fmi3GetFloat64", vr, nvr, values, nValues, 'R');
    for (size_t k = 0; k < nvr; k++)
        if (vr[k] != AW_VR_TIME && aw_glue_refs_problem(&vr[k], 1, values, 'R', why))
            return caller_error(s, "fmi3GetFloat64", "%s", why);
    aw_status status = AW_OK;
    /* the model's references in runs between the time variable's, so that it gets its batches whole */
    for (size_t k = 0; k < nvr && status < AW_ERROR;) {
        if (vr[k] == AW_VR_TIME) {
            values[k++] = s->time;
            continue;
        }
        size_t n = 1;
        while (k + n < nvr && vr[k + n] != AW_VR_TIME) n++;
        status = aw_model_get_real(s->model, vr + k, n, values + k);
        k += n;
    }
    return result(s, status);
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    CHECK(c, "fmi3SetFloat64", SET_STATES);
    aw_instance *s = c;
    for (size_t k = 0; k < nvr && vr != NULL; k++)
        if (vr[k] == AW_VR_TIME) return caller_error(s, "fmi3SetFloat64", "'time' is the independent variable and cannot be set");
    if (check_refs(s, "fmi3SetFloat64", vr, nvr, values, nValues, 'R') != fmi3OK) return fmi3Error;
    if (check_settable(s, "fmi3SetFloat64", vr, nvr) != fmi3OK) return fmi3Error;
    return nvr ? result(s, aw_model_set_real(s->model, vr, nvr, values)) : fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues) {
    CHECK(c, "fmi3GetBoolean", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi3GetBoolean", vr, nvr, values, nValues, 'B') != fmi3OK) return fmi3Error;
    aw_status status = AW_OK;
    for (size_t k = 0; k < nvr && status < AW_ERROR; k++) { /* fmi3Boolean is a bool: one at a time */
        int v = 0;
        status = aw_model_get_boolean(s->model, &vr[k], 1, &v);
        values[k] = v ? fmi3True : fmi3False;
    }
    return result(s, status);
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues) {
    CHECK(c, "fmi3SetBoolean", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi3SetBoolean", vr, nvr, values, nValues, 'B') != fmi3OK) return fmi3Error;
    if (check_settable(s, "fmi3SetBoolean", vr, nvr) != fmi3OK) return fmi3Error;
    aw_status status = AW_OK;
    for (size_t k = 0; k < nvr && status < AW_ERROR; k++) {
        int v = values[k] ? 1 : 0;
        status = aw_model_set_boolean(s->model, &vr[k], 1, &v);
    }
    return result(s, status);
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t nValues) {
    CHECK(c, "fmi3GetString", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi3GetString", vr, nvr, values, nValues, 'S') != fmi3OK) return fmi3Error;
    return nvr ? result(s, aw_model_get_string(s->model, vr, nvr, values)) : fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues) {
    CHECK(c, "fmi3SetString", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi3SetString", vr, nvr, values, nValues, 'S') != fmi3OK) return fmi3Error;
    if (check_settable(s, "fmi3SetString", vr, nvr) != fmi3OK) return fmi3Error;
    for (size_t k = 0; k < nvr; k++)
        if (values[k] == NULL) return caller_error(s, "fmi3SetString", "values[%lu] is NULL", (unsigned long)k);
    return nvr ? result(s, aw_model_set_string(s->model, vr, nvr, values)) : fmi3OK;
}

/* the types this FMU has no variable of: only an empty call is right */
#define AW_NO_VARIABLES_OF(Type, T)                                                                           \
    fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nValues) { \
        CHECK(c, "fmi3Get" #Type, GET_STATES);                                                                \
        return check_refs(c, "fmi3Get" #Type, vr, nvr, values, nValues, '-');                                 \
    }                                                                                                         \
    fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const T values[],     \
                             size_t nValues) {                                                                \
        CHECK(c, "fmi3Set" #Type, SET_STATES);                                                                \
        return check_refs(c, "fmi3Set" #Type, vr, nvr, values, nValues, '-');                                 \
    }
AW_NO_VARIABLES_OF(Float32, fmi3Float32)
AW_NO_VARIABLES_OF(Int8, fmi3Int8)
AW_NO_VARIABLES_OF(UInt8, fmi3UInt8)
AW_NO_VARIABLES_OF(Int16, fmi3Int16)
AW_NO_VARIABLES_OF(UInt16, fmi3UInt16)
AW_NO_VARIABLES_OF(Int32, fmi3Int32)
AW_NO_VARIABLES_OF(UInt32, fmi3UInt32)
AW_NO_VARIABLES_OF(Int64, fmi3Int64)
AW_NO_VARIABLES_OF(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)valueSizes;
    CHECK(c, "fmi3GetBinary", GET_STATES);
    return check_refs(c, "fmi3GetBinary", vr, nvr, values, nValues, '-');
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueSizes;
    CHECK(c, "fmi3SetBinary", SET_STATES);
    return check_refs(c, "fmi3SetBinary", vr, nvr, values, nValues, '-');
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    CHECK(c, "fmi3GetClock", GET_STATES);
    return check_refs(c, "fmi3GetClock", vr, nvr, values, nvr, '-');
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    CHECK(c, "fmi3SetClock", SET_STATES);
    return check_refs(c, "fmi3SetClock", vr, nvr, values, nvr, '-');
}

/* ------------------------------------------------------------------ stepping */
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi3DoStep", AW_STEP_MODE);
    aw_instance *s = c;
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL || lastSuccessfulTime == NULL)
        return caller_error(s, "fmi3DoStep", "eventHandlingNeeded, terminateSimulation, earlyReturn and "
                            "lastSuccessfulTime must not be NULL");
    if (s->ended)
        return caller_error(s, "fmi3DoStep", "the FMU asked to terminate (a discarded step at t = %.6g s): call "
                            "fmi3Terminate, or fmi3Reset to start again", s->time);
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False; /* never: the step is computed whole or discarded whole */
    aw_status status;
    if (!(isfinite(communicationStepSize) && communicationStepSize > 0.0) || !isfinite(currentCommunicationPoint)) {
        aw_logf(&s->log, AW_DISCARD, AW_MODEL_IDENTIFIER " '%s' in the step from t = %.6g s: the communication step "
                "size must be a finite number > 0 s and the time finite, got %.6g s; step discarded, outputs keep "
                "their last values, the simulation ends at t = %.6g s", s->name, currentCommunicationPoint,
                communicationStepSize, s->time);
        status = AW_DISCARD;
    } else {
        status = aw_model_do_step(s->model, currentCommunicationPoint, communicationStepSize);
    }
    if (status >= AW_DISCARD) { /* the run ends at the last good step (the reason is logged) */
        s->ended = 1;
        *terminateSimulation = fmi3True;
        *lastSuccessfulTime = s->time;
        return fmi3Discard;
    }
    s->time = currentCommunicationPoint + communicationStepSize;
    *terminateSimulation = fmi3False;
    *lastSuccessfulTime = s->time;
    return result(s, status);
}

/* for aarwake_fmi3_unsupported.c: a call of a function this FMU does not provide, fmi3Error with a message */
fmi3Status aw_fmi3_unsupported(fmi3Instance c, const char *function, const char *why);
fmi3Status aw_fmi3_unsupported(fmi3Instance c, const char *function, const char *why) {
    if (c == NULL) return fmi3Error;
    ((aw_instance *)c)->log.worst = AW_OK;
    return caller_error(c, function, "not supported by this FMU (%s)", why);
}
