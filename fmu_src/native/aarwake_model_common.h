/* aarwake native FMU: what the two models (aarwake_point_model.c, aarwake_loads_model.c) do alike.
 *
 * An instance's name, log, `table` parameter and table in use (the shared embedded copy or its
 * own), with the lifecycle both models give them: instantiation's allocations, reset, the table
 * taken at initialization and let go, the String getter and setter, and the messages both log in
 * the same words (a non-finite input, a failed initialization, a discarded step). Compiled into
 * each model's binary with that model's generated aarwake_native_variables.h (the messages'
 * first word is its AW_MODEL_IDENTIFIER); nothing here is exported (-fvisibility=hidden).
 */
#ifndef AARWAKE_MODEL_COMMON_H
#define AARWAKE_MODEL_COMMON_H

#include "aarwake_model.h"
#include "aarwake_model_api.h"

#include <stddef.h>

typedef struct {
    char *name;
    aw_log *log;
    char *table_parameter; /* "" = the embedded table */
    char *embedded_table;  /* resources/wake_table.awt */
    /* the table in use from initialize on: the shared embedded one (table_shared) or the
     * instance's own copy of its `table` parameter's file (own_table); NULL before */
    const aw_table *table;
    int table_shared;
    aw_table own_table;
    char grid_text[256]; /* the grid's box as the outside-the-grid warning prints it */
} aw_instance;

/* a malloc'd copy of text, NULL when out of memory */
char *aw_copy_string(const char *text);
/* "resources_dir/file", malloc'd, NULL when out of memory */
char *aw_resource_path(const char *resources_dir, const char *file);
/* the name, an empty `table` and the embedded table's path: 0, or 1 with the failure logged
 * (what was allocated is let go by aw_instance_free) */
int aw_instance_init(aw_instance *c, const char *instance_name, const char *resources_dir, aw_log *log);
void aw_instance_free(aw_instance *c);
/* the `table` parameter back to "" and the table let go: AW_OK, or AW_ERROR (logged) leaving the
 * instance as it was */
aw_status aw_instance_reset(aw_instance *c);
/* let go of the instance's table (the shared copy or its own) */
void aw_release_table(aw_instance *c);
/* the table of the `table` parameter (or the embedded one, shared) taken, its grid_text written:
 * AW_OK, or AW_ERROR with the initialization's failure logged */
aw_status aw_use_table(aw_instance *c);
/* logs "initialization failed: problem", lets go of the table, returns AW_ERROR */
aw_status aw_initialization_failed(aw_instance *c, const char *problem);
/* "at initialization" or "in the step from t = T s", for the log */
const char *aw_when_text(int at_init, double t, char *buf, size_t size);
/* 0 when the n inputs are finite, else 1 with "non-finite input NAME = V, ..." in why */
int aw_non_finite_inputs(const double in[], int n, const char *const names[], char *why, size_t size);
/* logs the step from t discarded for why, returns AW_DISCARD */
aw_status aw_discard_step(aw_instance *c, double t, const char *why);
/* the one String, `table` */
aw_status aw_get_table_parameter(aw_instance *c, size_t n, const char *value[]);
aw_status aw_set_table_parameter(aw_instance *c, size_t n, const char *const value[]);

#endif
