/* aarwake native FMUs: what the FMI 2.0 and FMI 3.0 glues (aarwake_fmi2.c, aarwake_fmi3.c) share.
 *
 * The checks of a caller's arguments against the generated declaration
 * (aarwake_native_variables.h) and the log categories of fmiNSetDebugLogging, as functions of
 * plain C types so that each glue calls them with its own standard's types. Each returns 0 when
 * all is well, else 1 with the problem in words in why (for the glue's fmiNError message).
 */
#ifndef AARWAKE_GLUE_H
#define AARWAKE_GLUE_H

#include <stddef.h>

#define AW_GLUE_WHY 512

/* vr[0..nvr) known and of the type ('R', 'B', 'S'; any other letter: no variable has it);
 * vr and values not NULL when nvr > 0 */
int aw_glue_refs_problem(const unsigned vr[], size_t nvr, const void *values, char type, char why[AW_GLUE_WHY]);

/* may each vr be set now? inputs yes; parameters only if parameters_settable (before the end of
 * initialization); outputs, calculated parameters, locals never. exit_init: the name of the
 * standard's exitInitializationMode, for the message. */
int aw_glue_settable_problem(const unsigned vr[], size_t nvr, int parameters_settable, const char *exit_init,
                             char why[AW_GLUE_WHY]);

/* The log statuses a SetDebugLogging call enables (FMI 2.0 2.1.5, FMI 3.0 2.3.1): loggingOn false
 * none; true with no categories all; true with categories those (each one of the model
 * description's: logStatusWarning, logStatusDiscard, logStatusError). */
int aw_glue_categories(int logging_on, size_t n, const char *const categories[], unsigned *enabled,
                       char why[AW_GLUE_WHY]);

/* the statuses logged before SetDebugLogging (all but OK: there are no OK messages unless asked) */
unsigned aw_glue_default_categories(int logging_on);

char *aw_glue_copy_string(const char *text);

#endif
