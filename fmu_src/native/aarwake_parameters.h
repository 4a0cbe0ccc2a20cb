/* aarwake native FMUs: the rule of a parameter the FMU may take from the table in use.
 *
 * aarwake/runtime/variables.py's value_in_use, the second implementation: V_tanker and rho start
 * at 0 (FROM_TABLE: "take it from the table"), and the value in use is reported beside them as a
 * calculated parameter (V_tanker_used, rho_used), so that a host writing every start value back
 * changes nothing. A static inline function in this header, not a source file of its own: each
 * model includes it, and the build's source list (docs/native_build.md) stays as it is.
 */
#ifndef AARWAKE_PARAMETERS_H
#define AARWAKE_PARAMETERS_H

#include <math.h>
#include <stddef.h>
#include <stdio.h>

/* variables.py's FROM_TABLE: the start of a parameter whose value is the table's unless the host sets another */
#define AW_FROM_TABLE 0.0

/* The value in use of the parameter `name` set to `value`: table_value where value is AW_FROM_TABLE, else
 * value if it is positive and finite. 0 with *in_use set; 1 with the reason (naming the parameter, the
 * value and the fix, value_in_use's words) in err and *in_use untouched. */
static inline int aw_value_in_use(const char *name, double value, double table_value, double *in_use, char *err,
                                  size_t size) {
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

#endif
