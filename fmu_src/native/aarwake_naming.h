/* aarwake native FMU: a wake table's file name against the flight condition its meta states.
 *
 * The second implementation of aarwake/runtime/naming.py (the rule <stem>_m<1000 M>_cl<1000 CL>,
 * four digits each, and name_disagreement's sentence), held to it by tests/test_native_naming.py.
 */
#ifndef AARWAKE_NAMING_H
#define AARWAKE_NAMING_H

#include <stddef.h>

/* naming.py's name_disagreement: 1 and the sentence in buf if the name file_name (no folder)
 * states a Mach and CL other than mach and CL (to three decimals), else 0 (also when the name
 * states none, or mach or CL is not finite: a table that did not state them). */
int aw_name_disagreement(const char *file_name, double mach, double CL, char *buf, size_t size);

/* The slave's _name_warning at initialization: for the table at path (its file name), or for
 * the embedded table (embedded_source: the name of the table the FMU was built from). 1 and the
 * whole warning in buf, or 0. */
int aw_name_warning(const char *instance, const char *path, const char *embedded_source, double mach, double CL,
                    char *buf, size_t size);

#endif
