/* aarwake native FMU: the FMI 2.0 co-simulation interface over aarwake_model.c.
 *
 * The state machine follows the Reference-FMUs: every call checks the instance's state and its
 * arguments; a caller's mistake (wrong state, unknown value reference, wrong type, null pointer)
 * is answered fmi2Error with a logged message and leaves the instance as it was; nothing here
 * returns fmi2Fatal. A table that cannot be used fails exitInitializationMode (fmi2Error, state
 * error: only getters, reset and free remain). Behaviour and messages match the pythonfmu slave
 * fmu_src/aarwake_wake_slave.py (docs/fmu.md). The variables come from the generated
 * aarwake_native_variables.h (aarwake/runtime/variables.py); the static assertions below make
 * a change of the declared outputs a compile error here instead of a silent misalignment.
 */
#include "fmi2Functions.h"
#include "aarwake_model.h"
#include "aarwake_naming.h"
#include "aarwake_native_variables.h"
#include "aarwake_table_cache.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* C99 has no _Static_assert: a negative array size is the compile error */
#define AW_STATIC_ASSERT(cond, name) typedef char aw_static_assert_##name[(cond) ? 1 : -1]

/* what this file and aw_single_point compute, against the declaration */
AW_STATIC_ASSERT(AW_N_INPUTS == 6, declared_inputs_are_not_x_y_z_phi_theta_psi);
AW_STATIC_ASSERT(AW_N_REAL_OUTPUTS == AW_COMPUTED_REAL_OUTPUTS, declared_real_outputs_differ_from_the_computed_ones);
AW_STATIC_ASSERT(AW_N_BOOLEAN_OUTPUTS == 2, declared_boolean_outputs_are_not_in_table_and_single_point_trusted);
AW_STATIC_ASSERT(AW_N_PARAMETERS == 3, declared_parameters_are_not_V_tanker_table_and_b_receiver);
AW_STATIC_ASSERT(AW_REAL_OUTPUT_INDEX_u_w == 0 && AW_REAL_OUTPUT_INDEX_v_w == 1 && AW_REAL_OUTPUT_INDEX_w_w == 2,
                 receiver_axes_velocity_is_not_declared_first);
AW_STATIC_ASSERT(AW_REAL_OUTPUT_INDEX_p_w == 3 && AW_REAL_OUTPUT_INDEX_p2_w == 4 && AW_REAL_OUTPUT_INDEX_q_w == 5
                 && AW_REAL_OUTPUT_INDEX_r_w == 6 && AW_REAL_OUTPUT_INDEX_r2_w == 7, rates_are_not_declared_in_the_computed_order);
AW_STATIC_ASSERT(AW_REAL_OUTPUT_INDEX_u_wT == 8 && AW_REAL_OUTPUT_INDEX_v_wT == 9 && AW_REAL_OUTPUT_INDEX_w_wT == 10,
                 tanker_axes_velocity_is_not_declared_last);
/* evaluate() writes the computed outputs as one block from u_w: they must be contiguous */
#define AW_AT(name) (AW_VR_##name == AW_VR_u_w + AW_REAL_OUTPUT_INDEX_##name)
AW_STATIC_ASSERT(AW_AT(v_w) && AW_AT(w_w) && AW_AT(p_w) && AW_AT(p2_w) && AW_AT(q_w) && AW_AT(r_w) && AW_AT(r2_w)
                 && AW_AT(u_wT) && AW_AT(v_wT) && AW_AT(w_wT), real_outputs_are_not_contiguous);
/* the landmark outputs, after the single point's, in aw_landmark_distances' order and one block */
AW_STATIC_ASSERT(AW_REAL_OUTPUT_INDEX_distance_tip_m == AW_POINT_REAL_OUTPUTS
                 && AW_REAL_OUTPUT_INDEX_distance_kink_m == AW_POINT_REAL_OUTPUTS + 1
                 && AW_REAL_OUTPUT_INDEX_distance_sheet_m == AW_POINT_REAL_OUTPUTS + 2
                 && AW_REAL_OUTPUT_INDEX_height_above_sheet_m == AW_POINT_REAL_OUTPUTS + 3,
                 landmark_outputs_are_not_declared_in_the_computed_order);
AW_STATIC_ASSERT(AW_VR_distance_kink_m == AW_VR_distance_tip_m + 1 && AW_VR_distance_sheet_m == AW_VR_distance_tip_m + 2
                 && AW_VR_height_above_sheet_m == AW_VR_distance_tip_m + 3, landmark_outputs_are_not_contiguous);
AW_STATIC_ASSERT(AW_VR_y == AW_VR_x + 1 && AW_VR_z == AW_VR_x + 2 && AW_VR_phi == AW_VR_x + 3
                 && AW_VR_theta == AW_VR_x + 4 && AW_VR_psi == AW_VR_x + 5, inputs_are_not_declared_in_order);

typedef enum {
    AW_INSTANTIATED = 1, AW_INITIALIZATION = 2, AW_STEP_COMPLETE = 4, AW_TERMINATED = 8, AW_ERROR = 16
} aw_state;

static const char *state_name(aw_state s) {
    switch (s) {
    case AW_INSTANTIATED: return "instantiated";
    case AW_INITIALIZATION: return "initialization mode";
    case AW_STEP_COMPLETE: return "step complete";
    case AW_TERMINATED: return "terminated";
    default: return "error";
    }
}

typedef struct {
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    aw_state state;
    double real[AW_N_VARIABLES];
    fmi2Boolean boolean[AW_N_VARIABLES];
    char *table_parameter;   /* "" = the embedded table */
    char *embedded_table;    /* resources/wake_table.awt */
    double embedded_V_ref;
    int V_tanker_set;
    /* the table in use from exitInitializationMode on: the shared embedded one (table_shared)
     * or the instance's own copy of its `table` parameter's file (own_table); NULL before */
    const aw_table *table;
    int table_shared;
    aw_table own_table;
    char grid_text[256];     /* the grid's box as the outside-the-grid warning prints it */
    aw_hint hint;
    int was_inside;
    int was_trusted;
    double time;
} aw_instance;

static const char variable_types[] = AW_VARIABLE_TYPES;          /* 'R', 'B', 'S' per value reference */
static const char variable_causalities[] = AW_VARIABLE_CAUSALITIES; /* 'i', 'o', 'p' */
static const char *const variable_names[AW_N_VARIABLES] = AW_VARIABLE_NAMES;

/* Log through the host's logger. The message goes as the format of a printf-like logger (FMI
 * 2.0 makes it one), so every '%' in it is doubled: a path with a '%' must not become a
 * conversion the logger would read arguments for. */
#define AW_MESSAGE_BYTES 2048
static void log_message(const aw_instance *s, fmi2Status status, const char *category, const char *message) {
    char escaped[2 * AW_MESSAGE_BYTES];
    if (s == NULL || s->logger == NULL) return;
    if (!s->logging_on && status == fmi2OK) return;
    if (strchr(message, '%') == NULL) { /* nothing to double (a warning's usual case): no copy */
        s->logger(s->env, s->name, status, category, message);
        return;
    }
    size_t o = 0;
    for (const char *p = message; *p && o + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[o++] = '%';
        escaped[o++] = *p;
    }
    escaped[o] = '\0';
    s->logger(s->env, s->name, status, category, escaped);
}

static void logf_status(const aw_instance *s, fmi2Status status, const char *category, const char *fmt, ...) {
    char message[AW_MESSAGE_BYTES];
    va_list ap;
    if (s == NULL || s->logger == NULL || (!s->logging_on && status == fmi2OK)) return;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    log_message(s, status, category, message);
}

static fmi2Status caller_error(const aw_instance *s, const char *function, const char *fmt, ...) {
    char message[1536];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    logf_status(s, fmi2Error, "logStatusError", "AARWakeNative '%s': %s: %s", s->name, function, message);
    return fmi2Error;
}

static int allowed(aw_instance *s, const char *function, int states) {
    if (s->state & states) return 1;
    caller_error(s, function, "not allowed in state %s (call sequence of FMI 2.0 co-simulation)", state_name(s->state));
    return 0;
}

#define CHECK(c, function, states)                                   \
    do {                                                             \
        if ((c) == NULL) return fmi2Error;                           \
        if (!allowed((aw_instance *)(c), function, states)) return fmi2Error; \
    } while (0)

static char *copy_string(const char *text) {
    size_t n = strlen(text) + 1;
    char *c = malloc(n);
    if (c != NULL) memcpy(c, text, n);
    return c;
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

static void set_starts(aw_instance *s) {
    static const double starts[AW_N_VARIABLES] = AW_REAL_STARTS;
    memcpy(s->real, starts, sizeof starts);
    s->real[AW_VR_V_tanker] = s->embedded_V_ref;
    memset(s->boolean, 0, sizeof s->boolean);
    s->V_tanker_set = 0;
    s->was_inside = 1;
    s->was_trusted = 1;
    memset(&s->hint, 0, sizeof s->hint);
    s->time = 0.0;
}

#ifdef AW_TEST_HOOKS
/* Not FMI, and only in a test build (cmake -DAARWAKE_TEST_HOOKS=ON): how many copies of the
 * embedded table this binary holds now and how many instances use them (aarwake_table_cache.h),
 * for the C host's share mode. A production binary does not export it. */
FMI2_Export void AARWakeNative_sharedTableCounts(int *copies, int *users);
void AARWakeNative_sharedTableCounts(int *copies, int *users) {
    int n = 0, u = 0;
    aw_shared_table_counts(&n, &u);
    if (copies != NULL) *copies = n;
    if (users != NULL) *users = u;
}
#endif

/* ------------------------------------------------------------------ common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    CHECK(c, "fmi2SetDebugLogging", AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_COMPLETE | AW_TERMINATED | AW_ERROR);
    aw_instance *s = c;
    if (nCategories > 0 && categories == NULL)
        return caller_error(s, "fmi2SetDebugLogging", "categories is NULL with nCategories = %lu", (unsigned long)nCategories);
    s->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    aw_instance probe; /* logs before an instance exists */
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName ? instanceName : "?");
    if (functions != NULL) { probe.logger = functions->logger; probe.env = functions->componentEnvironment; }
    probe.logging_on = 1;
    if (instanceName == NULL || instanceName[0] == '\0') {
        logf_status(&probe, fmi2Error, "logStatusError", "AARWakeNative: fmi2Instantiate: instanceName is empty or NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        logf_status(&probe, fmi2Error, "logStatusError", "AARWakeNative '%s': fmi2Instantiate: this FMU is for "
                    "co-simulation only (fmuType %d)", instanceName, (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, AW_GUID) != 0) {
        logf_status(&probe, fmi2Error, "logStatusError", "AARWakeNative '%s': fmi2Instantiate: GUID %s is not this "
                    "binary's %s (the model description and the binary come from different builds)", instanceName,
                    fmuGUID ? fmuGUID : "NULL", AW_GUID);
        return NULL;
    }
    char *resources = fmuResourceLocation ? path_of_uri(fmuResourceLocation) : NULL;
    if (resources == NULL) {
        logf_status(&probe, fmi2Error, "logStatusError", "AARWakeNative '%s': fmi2Instantiate: fmuResourceLocation %s "
                    "is not a file: URI (the embedded table is found through it)", instanceName,
                    fmuResourceLocation ? fmuResourceLocation : "NULL");
        return NULL;
    }
    aw_instance *s = calloc(1, sizeof *s);
    if (s == NULL) { free(resources); return NULL; }
    s->logger = probe.logger;
    s->env = probe.env;
    s->logging_on = loggingOn ? 1 : 0;
    s->name = copy_string(instanceName);
    s->table_parameter = copy_string("");
    s->embedded_table = malloc(strlen(resources) + sizeof "/" AW_EMBEDDED_TABLE);
    if (s->name == NULL || s->table_parameter == NULL || s->embedded_table == NULL) {
        free(resources);
        fmi2FreeInstance(s);
        return NULL;
    }
    sprintf(s->embedded_table, "%s/%s", resources, AW_EMBEDDED_TABLE);
    free(resources);
    char err[1024];
    double span;
    /* a broken embedded table fails instantiation, as in the pythonfmu FMU: the header is cheap */
    if (aw_table_peek(s->embedded_table, &s->embedded_V_ref, &span, err, sizeof err) != 0) {
        logf_status(s, fmi2Error, "logStatusError", "AARWakeNative '%s': instantiation failed: %s; the FMU itself is "
                    "damaged: rebuild it with 'python build_fmu.py --native'", s->name, err);
        fmi2FreeInstance(s);
        return NULL;
    }
    s->state = AW_INSTANTIATED;
    set_starts(s);
    return s;
}

/* let go of the instance's table (the shared copy or its own) */
static void release_table(aw_instance *s) {
    if (s->table_shared) aw_shared_table_release(s->table);
    else aw_table_free(&s->own_table);
    s->table = NULL;
    s->table_shared = 0;
}

void fmi2FreeInstance(fmi2Component c) {
    aw_instance *s = c;
    if (s == NULL) return;
    release_table(s);
    free(s->table_parameter);
    free(s->embedded_table);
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

/* "at initialization" or "in the step from t = T s", for the log */
static const char *when_text(int at_init, double t, char *buf, size_t size) {
    if (at_init) snprintf(buf, size, "at initialization");
    else snprintf(buf, size, "in the step from t = %.6g s", t);
    return buf;
}

/* Outputs from the current inputs. 0, or 1 with the reason in why (nothing written then).
 * at_init: called by exitInitializationMode, else by the step from t (both for the log only). */
static int evaluate(aw_instance *s, int at_init, double t, char *why, size_t size) {
    double *r = s->real;
    const double *in = r + AW_VR_x;
    int n = 0;
    why[0] = '\0';
    for (int k = 0; k < AW_N_INPUTS; k++) {
        if (!isfinite(in[k]))
            n += snprintf(why + n, size > (size_t)n ? size - n : 0, "%s%s = %g", n ? ", " : "non-finite input ",
                          variable_names[AW_VR_x + k], in[k]);
    }
    if (n) return 1;
    double out[AW_POINT_REAL_OUTPUTS], lm[AW_LANDMARK_REAL_OUTPUTS] = {0.0, 0.0, 0.0, 0.0};
    int inside = aw_single_point(s->table, &s->hint, in[0], in[1], in[2], in[3], in[4], in[5], r[AW_VR_V_tanker], out);
    for (int k = 0; k < AW_POINT_REAL_OUTPUTS; k++) {
        if (!isfinite(out[k])) {
            snprintf(why, size, "non-finite output %s = %g (is V_tanker = %.6g m/s sane?)", variable_names[AW_VR_u_w + k],
                     out[k], r[AW_VR_V_tanker]);
            return 1;
        }
    }
    memcpy(r + AW_VR_u_w, out, sizeof out);
    s->boolean[AW_VR_in_table] = inside ? fmi2True : fmi2False;
    /* the slave's _evaluate: distances 0 and not trusted for a table without landmarks */
    if (s->table->n_lm > 0) aw_landmark_distances(s->table, &s->hint, in[0], in[1], in[2], lm);
    memcpy(r + AW_VR_distance_tip_m, lm, sizeof lm);
    aw_reason reason = aw_untrusted_reason(s->table, in[0], lm, r[AW_VR_b_receiver], inside);
    s->boolean[AW_VR_single_point_trusted] = reason.code == AW_TRUSTED ? fmi2True : fmi2False;
    /* the warnings, one per excursion (not a hot path); made only when the host has a logger */
    int warn_trust = reason.code != AW_TRUSTED && s->was_trusted, warn_grid = !inside && s->was_inside;
    if ((warn_trust || warn_grid) && s->logger != NULL) {
        char when[80];
        when_text(at_init, t, when, sizeof when);
        if (warn_trust) {
            char text[512];
            aw_reason_text(s->table, reason, text, sizeof text);
            logf_status(s, fmi2Warning, "logStatusWarning", "AARWakeNative '%s' %s: receiver CG (%g, %g, %g) m: the "
                        "single-point model is not trusted here (%s; docs/accuracy.md); single_point_trusted is false "
                        "until it leaves (warned once per excursion)", s->name, when, in[0], in[1], in[2], text);
        }
        if (warn_grid)
            logf_status(s, fmi2Warning, "logStatusWarning", "AARWakeNative '%s' %s: receiver CG (%g, %g, %g) m is "
                        "outside the table's grid %s; outputs use the nearest point of the grid's box until it returns "
                        "(warned once per excursion)", s->name, when, in[0], in[1], in[2], s->grid_text);
    }
    s->was_trusted = reason.code == AW_TRUSTED;
    s->was_inside = inside;
    return 0;
}

/* the slave's speed_warning: V_tanker more than 10 percent from the table's V_ref */
static void speed_warning(aw_instance *s, double V) {
    const aw_table *t = s->table;
    double V_ref = t->V_ref_mps, ratio = V / V_ref;
    if (fabs(ratio - 1.0) <= 0.10) return;
    char text[1800];
    int n = snprintf(text, sizeof text, "AARWakeNative '%s' at initialization: V_tanker = %g m/s is %.3g times the "
                     "table's V_ref = %g m/s (more than 10 percent away; is it in m/s, not knots?)", s->name, V,
                     V / V_ref, V_ref);
    size_t o = n > 0 && (size_t)n < sizeof text ? (size_t)n : sizeof text - 1;
    if (isnan(t->mach) || isnan(t->CL)) {
        snprintf(text + o, sizeof text - o, ": the table's Mach no longer matches the speed; regenerate a table for "
                 "this speed");
    } else {
        double mach_now = t->mach * ratio, CL_now = t->CL / (ratio * ratio);
        n = snprintf(text + o, sizeof text - o, ": the table's Mach no longer matches. The table was made at M %g, "
                     "CL %g; at this speed and the table's altitude the tanker flies at M %.3f (CL %.3f at the same "
                     "weight), while the outputs keep the table's Mach and CL, scaled by V_tanker / V_ref. ",
                     t->mach, t->CL, mach_now, CL_now);
        o += n > 0 && (size_t)n < sizeof text - o ? (size_t)n : sizeof text - o - 1;
        if (mach_now < 0.95)
            snprintf(text + o, sizeof text - o, "For this speed regenerate a table (aarwake regenerate --set "
                     "flight.mach=%.3f --set flight.CL=%.3f) and give it as the 'table' parameter", mach_now, CL_now);
        else
            snprintf(text + o, sizeof text - o, "No table can be made there (the model needs M < 0.95): check the "
                     "value and its unit");
    }
    logf_status(s, fmi2Warning, "logStatusWarning", "%s", text);
}

static fmi2Status initialization_failed(aw_instance *s, const char *problem) {
    logf_status(s, fmi2Error, "logStatusError", "AARWakeNative '%s': initialization failed: %s", s->name, problem);
    release_table(s);
    s->state = AW_ERROR;
    return fmi2Error;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2ExitInitializationMode", AW_INITIALIZATION);
    aw_instance *s = c;
    char err[1024], why[1200];
    release_table(s);
    if (s->table_parameter[0] == '\0') { /* the embedded table: one copy for all the instances using it */
        s->table = aw_shared_table_acquire(s->embedded_table, err, sizeof err);
        s->table_shared = s->table != NULL;
    } else if (aw_table_load(s->table_parameter, &s->own_table, err, sizeof err) == 0) {
        s->table = &s->own_table;
    }
    if (s->table == NULL) {
        snprintf(why, sizeof why, "cannot use the wake table: %s", err);
        return initialization_failed(s, why);
    }
    const aw_table *g = s->table;
    /* the one part of the outside-the-grid warning that is the table's, written once here: an
     * excursion's warning then formats only its own numbers */
    snprintf(s->grid_text, sizeof s->grid_text, "x [%g, %g], y [%g, %g], z [%g, %g] m", g->axis[0][0],
             g->axis[0][g->n[0] - 1], g->axis[1][0], g->axis[1][g->n[1] - 1], g->axis[2][0], g->axis[2][g->n[2] - 1]);
    if (!s->V_tanker_set) s->real[AW_VR_V_tanker] = g->V_ref_mps;
    double V = s->real[AW_VR_V_tanker];
    if (!(isfinite(V) && V > 0.0)) {
        snprintf(why, sizeof why, "V_tanker must be a positive finite speed in m/s, got %.6g", V);
        return initialization_failed(s, why);
    }
    speed_warning(s, V);
    char name_warning[2048];
    if (aw_name_warning(s->name, s->table_parameter[0] ? s->table_parameter : s->embedded_table,
                        s->table_parameter[0] ? NULL : AW_EMBEDDED_TABLE_SOURCE, g->mach, g->CL, name_warning,
                        sizeof name_warning))
        logf_status(s, fmi2Warning, "logStatusWarning", "%s", name_warning);
    double b_R = s->real[AW_VR_b_receiver];
    if (!(isfinite(b_R) && b_R > 0.0)) {
        snprintf(why, sizeof why, "b_receiver must be the receiver's wing span, a positive finite length in m, got %.6g",
                 b_R);
        return initialization_failed(s, why);
    }
    if (g->n_lm == 0)
        logf_status(s, fmi2Warning, "logStatusWarning", "AARWakeNative '%s' at initialization: %s; the table has no "
                    "wake landmarks, so single_point_trusted is false everywhere and the distance outputs are 0",
                    s->name, g->no_landmarks_reason);
    if (evaluate(s, 1, 0.0, err, sizeof err) != 0) {
        snprintf(why, sizeof why, "%s (the initial inputs and outputs must be finite)", err);
        return initialization_failed(s, why);
    }
    s->state = AW_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(c, "fmi2Terminate", AW_STEP_COMPLETE);
    ((aw_instance *)c)->state = AW_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(c, "fmi2Reset", AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_COMPLETE | AW_TERMINATED | AW_ERROR);
    aw_instance *s = c;
    /* the one allocation first: out of memory leaves the instance as it was, its table kept */
    char *empty = copy_string("");
    if (empty == NULL) return caller_error(s, "fmi2Reset", "out of memory");
    release_table(s);
    free(s->table_parameter);
    s->table_parameter = empty;
    set_starts(s);
    s->state = AW_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------ getting and setting */
#define GET_STATES (AW_INITIALIZATION | AW_STEP_COMPLETE | AW_TERMINATED | AW_ERROR)
#define SET_STATES (AW_INSTANTIATED | AW_INITIALIZATION | AW_STEP_COMPLETE)

static fmi2Status check_refs(aw_instance *s, const char *function, const fmi2ValueReference vr[], size_t nvr,
                             const void *values, char type) {
    if (nvr == 0) return fmi2OK;
    if (vr == NULL || values == NULL)
        return caller_error(s, function, "%s is NULL with nvr = %lu", vr == NULL ? "vr" : "value", (unsigned long)nvr);
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= AW_N_VARIABLES)
            return caller_error(s, function, "value reference %u is unknown (this FMU has 0 to %d)", (unsigned)vr[k],
                                AW_N_VARIABLES - 1);
        if (variable_types[vr[k]] != type)
            return caller_error(s, function, "value reference %u ('%s') is not of this type", (unsigned)vr[k],
                                variable_names[vr[k]]);
    }
    return fmi2OK;
}

/* may the variable be set now? inputs always (in the setting states), parameters before
 * exitInitializationMode, outputs never */
static fmi2Status check_settable(aw_instance *s, const char *function, const fmi2ValueReference vr[], size_t nvr) {
    for (size_t k = 0; k < nvr; k++) {
        char causality = variable_causalities[vr[k]];
        if (causality == 'o')
            return caller_error(s, function, "'%s' is an output and cannot be set", variable_names[vr[k]]);
        if (causality == 'p' && s->state == AW_STEP_COMPLETE)
            return caller_error(s, function, "'%s' is a fixed parameter: set it before fmi2ExitInitializationMode",
                                variable_names[vr[k]]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK(c, "fmi2GetReal", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2GetReal", vr, nvr, value, 'R') != fmi2OK) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) value[k] = s->real[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK(c, "fmi2GetInteger", GET_STATES);
    return check_refs(c, "fmi2GetInteger", vr, nvr, value, 'I');
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    CHECK(c, "fmi2GetBoolean", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2GetBoolean", vr, nvr, value, 'B') != fmi2OK) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) value[k] = s->boolean[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    CHECK(c, "fmi2GetString", GET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2GetString", vr, nvr, value, 'S') != fmi2OK) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) value[k] = s->table_parameter; /* the one String */
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK(c, "fmi2SetReal", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2SetReal", vr, nvr, value, 'R') != fmi2OK) return fmi2Error;
    if (check_settable(s, "fmi2SetReal", vr, nvr) != fmi2OK) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        s->real[vr[k]] = value[k];
        if (vr[k] == AW_VR_V_tanker) s->V_tanker_set = 1;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    CHECK(c, "fmi2SetInteger", SET_STATES);
    return check_refs(c, "fmi2SetInteger", vr, nvr, value, 'I');
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK(c, "fmi2SetBoolean", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2SetBoolean", vr, nvr, value, 'B') != fmi2OK) return fmi2Error;
    return check_settable(s, "fmi2SetBoolean", vr, nvr); /* the one Boolean is an output */
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    CHECK(c, "fmi2SetString", SET_STATES);
    aw_instance *s = c;
    if (check_refs(s, "fmi2SetString", vr, nvr, value, 'S') != fmi2OK) return fmi2Error;
    if (check_settable(s, "fmi2SetString", vr, nvr) != fmi2OK) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (value[k] == NULL) return caller_error(s, "fmi2SetString", "value[%lu] is NULL", (unsigned long)k);
        char *copy = copy_string(value[k]);
        if (copy == NULL) return caller_error(s, "fmi2SetString", "out of memory");
        free(s->table_parameter);
        s->table_parameter = copy;
    }
    return fmi2OK;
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
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi2DoStep", AW_STEP_COMPLETE);
    aw_instance *s = c;
    char why[1024], when[80];
    if (!(isfinite(communicationStepSize) && communicationStepSize > 0.0)) {
        logf_status(s, fmi2Discard, "logStatusDiscard", "AARWakeNative '%s' %s: the communication step size must "
                    "be a finite number > 0 s, got %.6g; step discarded, outputs keep their last values", s->name,
                    when_text(0, currentCommunicationPoint, when, sizeof when), communicationStepSize);
        return fmi2Discard;
    }
    if (evaluate(s, 0, currentCommunicationPoint, why, sizeof why) != 0) {
        logf_status(s, fmi2Discard, "logStatusDiscard", "AARWakeNative '%s' %s: %s; step discarded, outputs keep "
                    "their last values", s->name, when_text(0, currentCommunicationPoint, when, sizeof when), why);
        return fmi2Discard;
    }
    s->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; return unsupported(c, "fmi2GetStatus", "doStep never runs asynchronously");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(c, "fmi2GetRealStatus", GET_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetRealStatus", "value is NULL");
    if (s != fmi2LastSuccessfulTime) return caller_error(c, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime is known");
    *value = ((aw_instance *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; return unsupported(c, "fmi2GetIntegerStatus", "no integer status");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(c, "fmi2GetBooleanStatus", GET_STATES);
    if (value == NULL) return caller_error(c, "fmi2GetBooleanStatus", "value is NULL");
    if (s != fmi2Terminated) return caller_error(c, "fmi2GetBooleanStatus", "only fmi2Terminated is known");
    *value = fmi2False; /* the FMU never asks to end the simulation */
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; return unsupported(c, "fmi2GetStringStatus", "doStep never runs asynchronously");
}
