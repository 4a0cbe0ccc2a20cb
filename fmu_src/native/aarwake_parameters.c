/* aarwake native FMUs: the value in use of a parameter taken from the table (aarwake_parameters.h). */
#include "aarwake_parameters.h"

#include <math.h>
#include <stdio.h>

int aw_value_in_use(const char *name, double value, double table_value, double *in_use, char *err, size_t size) {
    if (value == AW_FROM_TABLE) {
        *in_use = table_value;
        return 0;
    }
    if (isfinite(value) && value > 0.0) {
        *in_use = value;
        return 0;
    }
    /* %.15g: every digit the host is likely to have typed, and a stray 1e-300 is not shown as 0 */
    snprintf(err, size, "%s must be %g (the start: the table's value) or a positive finite number, got %.15g", name,
             AW_FROM_TABLE, value);
    return 1;
}
