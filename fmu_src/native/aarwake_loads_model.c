/* aarwake native FMU AARWakeLoadsNative: the receiver-loads model behind the generic FMI glue.
 *
 * Implements aarwake_model_api.h over aarwake_loads_model_lattice.c (the lattice and the step),
 * aarwake_model.c (the table and the landmark distances) and aarwake_model_common.c (the instance's
 * lifecycle, as the single point's). Behaviour and messages match the
 * pythonfmu slave fmu_src/aarwake_loads_slave.py (docs/fmu.md): a broken embedded table or
 * lattice resource fails instantiation naming the file; at initialization the table in use
 * (embedded and shared, or the `table` parameter's own copy) must be of the lattice's Mach
 * number, V_tanker 0 (the start) means its V_ref and rho 0 its density, the values in use being the
 * calculated parameters V_tanker_used and rho_used; a non-finite input discards the
 * step with the reason; a lattice point outside the grid is clamped, in_table false, warned once
 * per excursion; the landmark distances of the CG are computed when first read after a step.
 */
#include "aarwake_loads_model_lattice.h"
#include "aarwake_model.h"
#include "aarwake_model_common.h"
#include "aarwake_model_api.h"
#include "aarwake_native_variables.h"
#include "aarwake_parameters.h"
#include "aarwake_table_cache.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* C99 has no _Static_assert: a negative array size is the compile error */
#define AW_STATIC_ASSERT(cond, name) typedef char aw_static_assert_##name[(cond) ? 1 : -1]

/* what this file and aw_loads_step compute, against the declaration */
AW_STATIC_ASSERT(AW_N_INPUTS == 9, declared_inputs_are_not_the_pose_and_the_rates);
AW_STATIC_ASSERT(AW_N_REAL_OUTPUTS == AW_LOADS_REAL_OUTPUTS + AW_LANDMARK_REAL_OUTPUTS, declared_real_outputs_differ);
AW_STATIC_ASSERT(AW_N_BOOLEAN_OUTPUTS == 1, declared_boolean_outputs_are_not_in_table);
AW_STATIC_ASSERT(AW_N_PARAMETERS == 3, declared_parameters_are_not_V_tanker_rho_and_table);
AW_STATIC_ASSERT(AW_N_CALCULATED_PARAMETERS == 2, declared_calculated_parameters_are_not_V_tanker_used_and_rho_used);
AW_STATIC_ASSERT(AW_VR_y == AW_VR_x + 1 && AW_VR_z == AW_VR_x + 2 && AW_VR_phi == AW_VR_x + 3 && AW_VR_theta == AW_VR_x + 4
                 && AW_VR_psi == AW_VR_x + 5 && AW_VR_p == AW_VR_x + 6 && AW_VR_q == AW_VR_x + 7 && AW_VR_r == AW_VR_x + 8,
                 inputs_are_not_declared_in_order);
/* evaluate() writes aw_loads_step's outputs as one block from dF_x, in loads.py's LOADS_OUTPUTS order */
#define AW_AT(name, k) (AW_VR_##name == AW_VR_dF_x + (k))
AW_STATIC_ASSERT(AW_AT(dF_y, 1) && AW_AT(dF_z, 2) && AW_AT(dM_x, 3) && AW_AT(dM_y, 4) && AW_AT(dM_z, 5) && AW_AT(dC_X, 6)
                 && AW_AT(dC_Y, 7) && AW_AT(dC_Z, 8) && AW_AT(dC_l, 9) && AW_AT(dC_m, 10) && AW_AT(dC_n, 11)
                 && AW_AT(dC_l_wing, 12) && AW_AT(dC_l_tail, 13) && AW_AT(dC_l_fin, 14),
                 loads_outputs_are_not_declared_in_the_computed_order);
AW_STATIC_ASSERT(AW_VR_distance_kink_m == AW_VR_distance_tip_m + 1 && AW_VR_distance_sheet_m == AW_VR_distance_tip_m + 2
                 && AW_VR_height_above_sheet_m == AW_VR_distance_tip_m + 3, landmark_outputs_are_not_contiguous);

#define AW_NAME AW_MODEL_IDENTIFIER /* the messages' first word */
#define AW_EMBEDDED_LATTICE "receiver_lattice.awl"
#define AW_REBUILD "rebuild it with 'python build_fmu.py --native --receiver FILE'"

struct aw_model {
    aw_instance c; /* the name, the log, the `table` parameter and the table in use */
    double real[AW_N_VARIABLES];
    int boolean[AW_N_VARIABLES];
    aw_lattice lattice;    /* resources/receiver_lattice.awl, read at instantiation */
    aw_loads_work work;    /* the step's kept cells and scratch, allocated at instantiation */
    aw_hint hint;          /* the landmark distances' station */
    int was_inside;
    int distances_pending; /* the CG of the last evaluation awaits its distances (computed when read) */
};

static const char *const variable_names[AW_N_VARIABLES] = AW_VARIABLE_NAMES;

static void set_starts(aw_model *s) {
    static const double starts[AW_N_VARIABLES] = AW_REAL_STARTS;
    memcpy(s->real, starts, sizeof starts);
    memset(s->boolean, 0, sizeof s->boolean);
    s->was_inside = 1;
    s->distances_pending = 0;
    memset(&s->hint, 0, sizeof s->hint);
    if (s->work.block != NULL) aw_loads_work_forget(&s->work);
}

aw_model *aw_model_instantiate(const char *instance_name, const char *resources_dir, aw_log *log) {
    aw_model *s = calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    if (aw_instance_init(&s->c, instance_name, resources_dir, log) != 0) {
        aw_model_free(s);
        return NULL;
    }
    char *lattice_path = aw_resource_path(resources_dir, AW_EMBEDDED_LATTICE), err[1536];
    double V_ref, span;
    if (lattice_path == NULL) {
        aw_logf(log, AW_ERROR, AW_NAME " '%s': instantiation failed: out of memory", instance_name);
        aw_model_free(s);
        return NULL;
    }
    /* a broken embedded table or lattice fails instantiation, as in the pythonfmu FMU */
    int failed = aw_table_peek(s->c.embedded_table, &V_ref, &span, err, sizeof err) != 0
                 || aw_lattice_load(lattice_path, &s->lattice, err, sizeof err) != 0;
    free(lattice_path);
    if (failed) {
        aw_logf(log, AW_ERROR, AW_NAME " '%s': instantiation failed: %s; the FMU itself is damaged: " AW_REBUILD,
                s->c.name, err);
        aw_model_free(s);
        return NULL;
    }
    if (aw_loads_work_init(&s->work, &s->lattice) != 0) {
        aw_logf(log, AW_ERROR, AW_NAME " '%s': instantiation failed: out of memory", s->c.name);
        aw_model_free(s);
        return NULL;
    }
    set_starts(s);
    return s;
}

void aw_model_free(aw_model *s) {
    if (s == NULL) return;
    aw_instance_free(&s->c);
    aw_loads_work_free(&s->work);
    aw_lattice_free(&s->lattice);
    free(s);
}

aw_status aw_model_reset(aw_model *s) {
    if (aw_instance_reset(&s->c) != AW_OK) return AW_ERROR; /* out of memory: the instance as it was */
    set_starts(s);
    return AW_OK;
}

/* Outputs from the current inputs. 0, or 1 with the reason in why (nothing written then). */
static int evaluate(aw_model *s, int at_init, double t, char *why, size_t size) {
    double *r = s->real;
    const double *in = r + AW_VR_x;
    if (aw_non_finite_inputs(in, AW_N_INPUTS, variable_names + AW_VR_x, why, size)) return 1;
    double out[AW_LOADS_REAL_OUTPUTS];
    int inside = aw_loads_step(&s->lattice, s->c.table, &s->work, in, in[3], in[4], in[5], in + 6, r[AW_VR_V_tanker_used],
                               r[AW_VR_rho_used], out);
    for (int k = 0; k < AW_LOADS_REAL_OUTPUTS; k++) {
        if (!isfinite(out[k])) {
            snprintf(why, size, "non-finite output %s = %g", variable_names[AW_VR_dF_x + k], out[k]);
            return 1;
        }
    }
    memcpy(r + AW_VR_dF_x, out, sizeof out);
    s->boolean[AW_VR_in_table] = inside;
    s->distances_pending = 1;
    if (!inside && s->was_inside) {
        char when[80];
        aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s' %s: part of the receiver at CG (%g, %g, %g) m lies outside the "
                "table's grid %s; those points use the nearest point of the grid's box until it returns (warned once "
                "per excursion)", s->c.name, aw_when_text(at_init, t, when, sizeof when), in[0], in[1], in[2], s->c.grid_text);
    }
    s->was_inside = inside;
    return 0;
}

aw_status aw_model_initialize(aw_model *s) {
    char err[1536], why[1800];
    if (aw_use_table(&s->c) != AW_OK) return AW_ERROR;
    const char *path = s->c.table_parameter[0] ? s->c.table_parameter : s->c.embedded_table;
    const aw_table *g = s->c.table;
    if (isnan(g->mach)) {
        snprintf(why, sizeof why, "wake table %s: meta has no number 'mach' (the lattice needs the table's Mach number)",
                 path);
        return aw_initialization_failed(&s->c, why);
    }
    if (fabs(g->mach - s->lattice.mach) > 1e-9) {
        snprintf(why, sizeof why, "wake table %s is at Mach %g, the receiver lattice was built at Mach %g (its "
                 "Prandtl-Glauert factor is built in); rebuild the FMU with --table for this table", path, g->mach,
                 s->lattice.mach);
        return aw_initialization_failed(&s->c, why);
    }
    /* V_tanker and rho keep what the host set (start 0: the table's); V_tanker_used and rho_used are in use */
    if (s->real[AW_VR_rho] == AW_FROM_TABLE && isnan(g->rho_kgpm3)) {
        snprintf(why, sizeof why, "wake table %s: meta has no 'rho_kgpm3'; set the parameter rho (kg/m3)", path);
        return aw_initialization_failed(&s->c, why);
    }
    double V, rho;
    if (aw_value_in_use("V_tanker", s->real[AW_VR_V_tanker], g->V_ref_mps, &V, why, sizeof why) != 0
        || aw_value_in_use("rho", s->real[AW_VR_rho], g->rho_kgpm3, &rho, why, sizeof why) != 0)
        return aw_initialization_failed(&s->c, why);
    s->real[AW_VR_V_tanker_used] = V;
    s->real[AW_VR_rho_used] = rho;
    if (fabs(V / g->V_ref_mps - 1.0) > 0.01)
        aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s': V_tanker = %g m/s is not the table's V_ref %g m/s; the lattice "
                "keeps the table's Mach number %g", s->c.name, V, g->V_ref_mps, g->mach);
    if (g->n_lm == 0)
        aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s' at initialization: %s; the table has no wake landmarks, so the "
                "distance outputs are 0", s->c.name, g->no_landmarks_reason);
    if (aw_loads_work_table(&s->work, g) != 0) /* cells of another table are no use; its bin maps */
        aw_logf(s->c.log, AW_WARNING, AW_NAME " '%s' at initialization: out of memory for the table's bin maps; the "
                "cells are searched by bisection (slower, the same numbers)", s->c.name);
    s->was_inside = 1;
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

/* ------------------------------------------------------------------ getting and setting */
aw_status aw_model_get_real(aw_model *s, const unsigned vr[], size_t n, double value[]) {
    if (s->distances_pending && s->c.table != NULL) {
        for (size_t k = 0; k < n; k++) {
            if (vr[k] >= AW_VR_distance_tip_m && vr[k] < AW_VR_distance_tip_m + AW_LANDMARK_REAL_OUTPUTS) {
                /* the slave's _settle_distances: those of the last evaluated CG, 0 without landmarks */
                double lm[AW_LANDMARK_REAL_OUTPUTS] = {0.0, 0.0, 0.0, 0.0};
                const double *cg = s->real + AW_VR_x;
                if (s->c.table->n_lm > 0) aw_landmark_distances(s->c.table, &s->hint, cg[0], cg[1], cg[2], lm);
                memcpy(s->real + AW_VR_distance_tip_m, lm, sizeof lm);
                s->distances_pending = 0;
                break;
            }
        }
    }
    for (size_t k = 0; k < n; k++) value[k] = s->real[vr[k]];
    return AW_OK;
}

aw_status aw_model_set_real(aw_model *s, const unsigned vr[], size_t n, const double value[]) {
    for (size_t k = 0; k < n; k++) {
        /* an input set after the step changes the CG the pending distances are of: settle them first */
        if (s->distances_pending && vr[k] <= AW_VR_z && s->real[vr[k]] != value[k]) {
            unsigned lm = AW_VR_distance_tip_m;
            double ignored;
            aw_model_get_real(s, &lm, 1, &ignored);
        }
        s->real[vr[k]] = value[k];
    }
    return AW_OK;
}

aw_status aw_model_get_boolean(aw_model *s, const unsigned vr[], size_t n, int value[]) {
    for (size_t k = 0; k < n; k++) value[k] = s->boolean[vr[k]];
    return AW_OK;
}

aw_status aw_model_set_boolean(aw_model *s, const unsigned vr[], size_t n, const int value[]) {
    (void)s; (void)vr; (void)n; (void)value; /* the Boolean is an output: the glue never calls it */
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
