/* aarwake native FMU AARWakeNative: the single-point wake model behind the generic FMI glue.
 *
 * Implements aarwake_model_api.h over aarwake_model.c (the table, Etkin's single point, the
 * landmarks and the region rule) and aarwake_model_common.c (the instance's lifecycle, as the loads
 * model's). Behaviour and messages match the pythonfmu slave
 * fmu_src/aarwake_wake_slave.py (docs/fmu.md). The variables come from the generated
 * aarwake_native_variables.h (aarwake/runtime/variables.py); the static assertions below make a
 * change of the declared outputs a compile error here instead of a silent misalignment.
 */
#include "aarwake_model_api.h"
#include "aarwake_model.h"
#include "aarwake_model_common.h"
#include "aarwake_naming.h"
#include "aarwake_parameters.h"
#include "aarwake_native_variables.h"
#include "aarwake_table_cache.h"

#include <math.h>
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
AW_STATIC_ASSERT(AW_N_CALCULATED_PARAMETERS == 1, declared_calculated_parameters_are_not_V_tanker_used);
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

#define AW_NAME AW_MODEL_IDENTIFIER /* the messages' first word */

struct aw_model {
    aw_instance c; /* the name, the log, the `table` parameter and the table in use */
    double real[AW_N_VARIABLES];
    int boolean[AW_N_VARIABLES];
    aw_hint hint;
    int was_inside;
    int was_trusted;
};

static const char *const variable_names[AW_N_VARIABLES] = AW_VARIABLE_NAMES;

static void set_starts(aw_model *s) {
    static const double starts[AW_N_VARIABLES] = AW_REAL_STARTS;
    memcpy(s->real, starts, sizeof starts);
    memset(s->boolean, 0, sizeof s->boolean);
    s->was_inside = 1;
    s->was_trusted = 1;
    memset(&s->hint, 0, sizeof s->hint);
}

aw_model *aw_model_instantiate(const char *instance_name, const char *resources_dir, aw_log *log) {
    aw_model *s = calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    if (aw_instance_init(&s->c, instance_name, resources_dir, log) != 0) {
        aw_model_free(s);
        return NULL;
    }
    char err[1024];
    double V_ref, span;
    /* a broken embedded table fails instantiation, as in the pythonfmu FMU: the header is cheap */
    if (aw_table_peek(s->c.embedded_table, &V_ref, &span, err, sizeof err) != 0) {
        aw_logf(log, AW_ERROR, AW_NAME " '%s': instantiation failed: %s; the FMU itself is damaged: rebuild it with "
                "'python build_fmu.py --native'", s->c.name, err);
        aw_model_free(s);
        return NULL;
    }
    set_starts(s);
    return s;
}

void aw_model_free(aw_model *s) {
    if (s == NULL) return;
    aw_instance_free(&s->c);
    free(s);
}

aw_status aw_model_reset(aw_model *s) {
    if (aw_instance_reset(&s->c) != AW_OK) return AW_ERROR; /* out of memory: the instance as it was */
    set_starts(s);
    return AW_OK;
}

/* Outputs from the current inputs. 0, or 1 with the reason in why (nothing written then).
 * at_init: called by initialize, else by the step from t (both for the log only). */
static int evaluate(aw_model *s, int at_init, double t, char *why, size_t size) {
    double *r = s->real;
    const double *in = r + AW_VR_x;
    if (aw_non_finite_inputs(in, AW_N_INPUTS, variable_names + AW_VR_x, why, size)) return 1;
    double out[AW_POINT_REAL_OUTPUTS], lm[AW_LANDMARK_REAL_OUTPUTS] = {0.0, 0.0, 0.0, 0.0};
    int inside = aw_single_point(s->c.table, &s->hint, in[0], in[1], in[2], in[3], in[4], in[5], r[AW_VR_V_tanker_used],
                                out);
    for (int k = 0; k < AW_POINT_REAL_OUTPUTS; k++) {
        if (!isfinite(out[k])) {
            snprintf(why, size, "non-finite output %s = %g (is V_tanker_used = %.6g m/s sane?)",
                     variable_names[AW_VR_u_w + k], out[k], r[AW_VR_V_tanker_used]);
            return 1;
        }
    }
    memcpy(r + AW_VR_u_w, out, sizeof out);
    s->boolean[AW_VR_in_table] = inside;
    /* the slave's _evaluate: distances 0 and not trusted for a table without landmarks */
    if (s->c.table->n_lm > 0) aw_landmark_distances(s->c.table, &s->hint, in[0], in[1], in[2], lm);
    memcpy(r + AW_VR_distance_tip_m, lm, sizeof lm);
    aw_reason reason = aw_untrusted_reason(s->c.table, in[0], lm, r[AW_VR_b_receiver], inside);
    s->boolean[AW_VR_single_point_trusted] = reason.code == AW_TRUSTED;
    /* the warnings, one per excursion (not a hot path): recorded always (the call returns
     * Warning), made only when the host wants them */
    int warn_trust = reason.code != AW_TRUSTED && s->was_trusted, warn_grid = !inside && s->was_inside;
    if (warn_trust || warn_grid) {
        int made = aw_log_enabled(s->c.log, AW_WARNING);
        char when[80], text[512];
        if (made) aw_when_text(at_init, t, when, sizeof when);
        if (warn_trust) {
            if (made) aw_reason_text(s->c.table, reason, text, sizeof text);
            aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s' %s: receiver CG (%g, %g, %g) m: the single-point model is not "
                    "trusted here (%s; docs/accuracy.md); single_point_trusted is false until it leaves (warned once "
                    "per excursion)", s->c.name, made ? when : "", in[0], in[1], in[2], made ? text : "");
        }
        if (warn_grid)
            aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s' %s: receiver CG (%g, %g, %g) m is outside the table's grid %s; "
                    "outputs use the nearest point of the grid's box until it returns (warned once per excursion)",
                    s->c.name, made ? when : "", in[0], in[1], in[2], s->c.grid_text);
    }
    s->was_trusted = reason.code == AW_TRUSTED;
    s->was_inside = inside;
    return 0;
}

/* the slave's speed_warning: V_tanker more than 10 percent from the table's V_ref */
static void speed_warning(aw_model *s, double V) {
    const aw_table *t = s->c.table;
    double V_ref = t->V_ref_mps, ratio = V / V_ref;
    if (fabs(ratio - 1.0) <= 0.10) return;
    if (!aw_log_enabled(s->c.log, AW_WARNING)) {
        aw_logf(s->c.log, AW_WARNING, "%s", ""); /* recorded, not made */
        return;
    }
    char text[1800];
    int n = snprintf(text, sizeof text, AW_NAME " '%s' at initialization: V_tanker = %g m/s is %.3g times the table's "
                     "V_ref = %g m/s (more than 10 percent away; is it in m/s, not knots?)", s->c.name, V, V / V_ref,
                     V_ref);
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
    aw_logf(s->c.log, AW_WARNING, "%s", text);
}

aw_status aw_model_initialize(aw_model *s) {
    char err[1024], why[1200];
    if (aw_use_table(&s->c) != AW_OK) return AW_ERROR;
    const aw_table *g = s->c.table;
    /* V_tanker keeps what the host set (its start 0: the table's V_ref); V_tanker_used is the value in use */
    double V;
    if (aw_value_in_use("V_tanker", s->real[AW_VR_V_tanker], g->V_ref_mps, &V, err, sizeof err) != 0) {
        snprintf(why, sizeof why, "%s (a speed in m/s)", err);
        return aw_initialization_failed(&s->c, why);
    }
    s->real[AW_VR_V_tanker_used] = V;
    speed_warning(s, V);
    char name_warning[2048];
    if (aw_name_warning(s->c.name, s->c.table_parameter[0] ? s->c.table_parameter : s->c.embedded_table,
                        s->c.table_parameter[0] ? NULL : AW_EMBEDDED_TABLE_SOURCE, g->mach, g->CL, name_warning,
                        sizeof name_warning))
        aw_logf(s->c.log, AW_WARNING, "%s", name_warning);
    double b_R = s->real[AW_VR_b_receiver];
    if (!(isfinite(b_R) && b_R > 0.0)) {
        snprintf(why, sizeof why, "b_receiver must be the receiver's wing span, a positive finite length in m, got %.6g",
                 b_R);
        return aw_initialization_failed(&s->c, why);
    }
    if (g->n_lm == 0)
        aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s' at initialization: %s; the table has no wake landmarks, so "
                "single_point_trusted is false everywhere and the distance outputs are 0", s->c.name,
                g->no_landmarks_reason);
    if (evaluate(s, 1, 0.0, err, sizeof err) != 0) {
        snprintf(why, sizeof why, "%s (the initial inputs and outputs must be finite)", err);
        return aw_initialization_failed(&s->c, why);
    }
    return AW_OK;
}

aw_status aw_model_do_step(aw_model *s, double t, double h) {
    char why[1024];
    (void)h; /* the wake is steady: the outputs are those of the inputs at the step's end */
    return evaluate(s, 0, t, why, sizeof why) != 0 ? aw_discard_step(&s->c, t, why) : AW_OK;
}

#ifdef AW_TEST_HOOKS
/* Not FMI, and only in a test build (cmake -DAARWAKE_TEST_HOOKS=ON): how many copies of the
 * embedded table this binary holds now and how many instances use them (aarwake_table_cache.h),
 * for the C host's share mode. A production binary does not export it. */
#if defined(_WIN32)
#define AW_HOOK_EXPORT __declspec(dllexport)
#else
#define AW_HOOK_EXPORT __attribute__((visibility("default")))
#endif
AW_HOOK_EXPORT void AARWakeNative_sharedTableCounts(int *copies, int *users);
void AARWakeNative_sharedTableCounts(int *copies, int *users) {
    int n = 0, u = 0;
    aw_shared_table_counts(&n, &u);
    if (copies != NULL) *copies = n;
    if (users != NULL) *users = u;
}
#endif

/* ------------------------------------------------------------------ getting and setting */
aw_status aw_model_get_real(aw_model *s, const unsigned vr[], size_t n, double value[]) {
    for (size_t k = 0; k < n; k++) value[k] = s->real[vr[k]];
    return AW_OK;
}

aw_status aw_model_set_real(aw_model *s, const unsigned vr[], size_t n, const double value[]) {
    for (size_t k = 0; k < n; k++) s->real[vr[k]] = value[k];
    return AW_OK;
}

aw_status aw_model_get_boolean(aw_model *s, const unsigned vr[], size_t n, int value[]) {
    for (size_t k = 0; k < n; k++) value[k] = s->boolean[vr[k]];
    return AW_OK;
}

aw_status aw_model_set_boolean(aw_model *s, const unsigned vr[], size_t n, const int value[]) {
    (void)s; (void)vr; (void)n; (void)value; /* the Booleans are outputs: the glue never calls it */
    return AW_OK;
}

aw_status aw_model_get_string(aw_model *s, const unsigned vr[], size_t n, const char *value[]) {
    (void)vr; /* the one String */
    return aw_get_table_parameter(&s->c, n, value);
}

aw_status aw_model_set_string(aw_model *s, const unsigned vr[], size_t n, const char *const value[]) {
    (void)vr;
    return aw_set_table_parameter(&s->c, n, value);
}
