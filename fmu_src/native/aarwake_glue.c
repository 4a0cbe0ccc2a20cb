/* aarwake native FMUs: the glues' shared checks (aarwake_glue.h). */
#include "aarwake_glue.h"
#include "aarwake_model_api.h"
#include "aarwake_native_variables.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char variable_types[] = AW_VARIABLE_TYPES;          /* 'R', 'B', 'S' per value reference */
static const char variable_causalities[] = AW_VARIABLE_CAUSALITIES; /* 'i', 'o', 'p', 'c' (calculated) */
static const char *const variable_names[AW_N_VARIABLES] = AW_VARIABLE_NAMES;

int aw_glue_refs_problem(const unsigned vr[], size_t nvr, const void *values, char type, char why[AW_GLUE_WHY]) {
    if (nvr == 0) return 0;
    if (vr == NULL || values == NULL) {
        snprintf(why, AW_GLUE_WHY, "%s is NULL with %lu value references", vr == NULL ? "the value reference array"
                 : "the value array", (unsigned long)nvr);
        return 1;
    }
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= AW_N_VARIABLES) {
            snprintf(why, AW_GLUE_WHY, "value reference %u is unknown (this FMU has 0 to %d)", vr[k], AW_N_VARIABLES - 1);
            return 1;
        }
        if (variable_types[vr[k]] != type) {
            snprintf(why, AW_GLUE_WHY, "value reference %u ('%s') is not of this type", vr[k], variable_names[vr[k]]);
            return 1;
        }
    }
    return 0;
}

int aw_glue_settable_problem(const unsigned vr[], size_t nvr, int parameters_settable, const char *exit_init,
                             char why[AW_GLUE_WHY]) {
    for (size_t k = 0; k < nvr; k++) {
        char causality = variable_causalities[vr[k]];
        if (causality != 'i' && causality != 'p') {
            snprintf(why, AW_GLUE_WHY, "'%s' is %s and cannot be set", variable_names[vr[k]],
                     causality == 'o' ? "an output" : "a calculated parameter");
            return 1;
        }
        if (causality == 'p' && !parameters_settable) {
            snprintf(why, AW_GLUE_WHY, "'%s' is a fixed parameter: set it before %s", variable_names[vr[k]], exit_init);
            return 1;
        }
    }
    return 0;
}

unsigned aw_glue_default_categories(int logging_on) {
    unsigned enabled = (1u << AW_WARNING) | (1u << AW_DISCARD) | (1u << AW_ERROR) | (1u << AW_FATAL);
    return logging_on ? enabled | (1u << AW_OK) : enabled;
}

int aw_glue_categories(int logging_on, size_t n, const char *const categories[], unsigned *enabled,
                       char why[AW_GLUE_WHY]) {
    if (n > 0 && categories == NULL) {
        snprintf(why, AW_GLUE_WHY, "categories is NULL with nCategories = %lu", (unsigned long)n);
        return 1;
    }
    unsigned on = logging_on && n == 0 ? aw_glue_default_categories(1) : 0;
    for (size_t k = 0; logging_on && k < n; k++) {
        aw_status status = AW_WARNING;
        while (status <= AW_ERROR && (categories[k] == NULL || strcmp(categories[k], aw_log_category(status)) != 0))
            status = (aw_status)(status + 1);
        if (status > AW_ERROR) {
            snprintf(why, AW_GLUE_WHY, "log category %s is not one of this FMU's (logStatusWarning, logStatusDiscard, "
                     "logStatusError)", categories[k] ? categories[k] : "NULL");
            return 1;
        }
        on |= 1u << status;
    }
    *enabled = on;
    return 0;
}

char *aw_glue_copy_string(const char *text) {
    size_t n = strlen(text) + 1;
    char *c = malloc(n);
    if (c != NULL) memcpy(c, text, n);
    return c;
}
