/* aarwake native FMU: the instance lifecycle and the messages the two models share
 * (aarwake_model_common.h). */
#include "aarwake_model_common.h"
#include "aarwake_native_variables.h"
#include "aarwake_table_cache.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define AW_NAME AW_MODEL_IDENTIFIER /* the messages' first word */

char *aw_copy_string(const char *text) {
    size_t n = strlen(text) + 1;
    char *c = malloc(n);
    if (c != NULL) memcpy(c, text, n);
    return c;
}

char *aw_resource_path(const char *resources_dir, const char *file) {
    char *path = malloc(strlen(resources_dir) + strlen(file) + 2);
    if (path != NULL) sprintf(path, "%s/%s", resources_dir, file);
    return path;
}

int aw_instance_init(aw_instance *c, const char *instance_name, const char *resources_dir, aw_log *log) {
    c->log = log;
    c->name = aw_copy_string(instance_name);
    c->table_parameter = aw_copy_string("");
    c->embedded_table = aw_resource_path(resources_dir, AW_EMBEDDED_TABLE);
    if (c->name == NULL || c->table_parameter == NULL || c->embedded_table == NULL) {
        aw_logf(log, AW_ERROR, AW_NAME " '%s': instantiation failed: out of memory", instance_name);
        return 1;
    }
    return 0;
}

void aw_instance_free(aw_instance *c) {
    aw_release_table(c);
    free(c->table_parameter);
    free(c->embedded_table);
    free(c->name);
}

aw_status aw_instance_reset(aw_instance *c) {
    char *empty = aw_copy_string(""); /* the one allocation first: out of memory leaves the instance as it was */
    if (empty == NULL) {
        aw_logf(c->log, AW_ERROR, AW_NAME " '%s': reset: out of memory", c->name);
        return AW_ERROR;
    }
    aw_release_table(c);
    free(c->table_parameter);
    c->table_parameter = empty;
    return AW_OK;
}

void aw_release_table(aw_instance *c) {
    if (c->table_shared) aw_shared_table_release(c->table);
    else aw_table_free(&c->own_table);
    c->table = NULL;
    c->table_shared = 0;
}

aw_status aw_initialization_failed(aw_instance *c, const char *problem) {
    aw_logf(c->log, AW_ERROR, AW_NAME " '%s': initialization failed: %s", c->name, problem);
    aw_release_table(c);
    return AW_ERROR;
}

aw_status aw_use_table(aw_instance *c) {
    char err[1536], why[1800];
    aw_release_table(c);
    if (c->table_parameter[0] == '\0') { /* the embedded table: one copy for all the instances using it */
        c->table = aw_shared_table_acquire(c->embedded_table, err, sizeof err);
        c->table_shared = c->table != NULL;
    } else if (aw_table_load(c->table_parameter, &c->own_table, err, sizeof err) == 0) {
        c->table = &c->own_table;
    }
    if (c->table == NULL) {
        snprintf(why, sizeof why, "cannot use the wake table: %s", err);
        return aw_initialization_failed(c, why);
    }
    const aw_table *g = c->table;
    /* the one part of the outside-the-grid warning that is the table's, written once here: an
     * excursion's warning then formats only its own numbers */
    snprintf(c->grid_text, sizeof c->grid_text, "x [%g, %g], y [%g, %g], z [%g, %g] m", g->axis[0][0],
             g->axis[0][g->n[0] - 1], g->axis[1][0], g->axis[1][g->n[1] - 1], g->axis[2][0], g->axis[2][g->n[2] - 1]);
    return AW_OK;
}

const char *aw_when_text(int at_init, double t, char *buf, size_t size) {
    if (at_init) snprintf(buf, size, "at initialization");
    else snprintf(buf, size, "in the step from t = %.6g s", t);
    return buf;
}

int aw_non_finite_inputs(const double in[], int n_inputs, const char *const names[], char *why, size_t size) {
    int n = 0;
    why[0] = '\0';
    for (int k = 0; k < n_inputs; k++) {
        if (!isfinite(in[k]))
            n += snprintf(why + n, size > (size_t)n ? size - n : 0, "%s%s = %g", n ? ", " : "non-finite input ",
                          names[k], in[k]);
    }
    return n != 0;
}

aw_status aw_discard_step(aw_instance *c, double t, const char *why) {
    char when[80];
    aw_logf(c->log, AW_DISCARD, AW_NAME " '%s' %s: %s; step discarded, outputs keep their last values, the "
            "simulation ends at t = %.6g s", c->name, aw_when_text(0, t, when, sizeof when), why, t);
    return AW_DISCARD;
}

aw_status aw_get_table_parameter(aw_instance *c, size_t n, const char *value[]) {
    for (size_t k = 0; k < n; k++) value[k] = c->table_parameter;
    return AW_OK;
}

aw_status aw_set_table_parameter(aw_instance *c, size_t n, const char *const value[]) {
    for (size_t k = 0; k < n; k++) {
        char *copy = aw_copy_string(value[k]);
        if (copy == NULL) {
            aw_logf(c->log, AW_ERROR, AW_NAME " '%s': setting 'table': out of memory", c->name);
            return AW_ERROR;
        }
        free(c->table_parameter);
        c->table_parameter = copy;
    }
    return AW_OK;
}
