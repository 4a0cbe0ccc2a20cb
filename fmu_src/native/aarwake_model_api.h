/* aarwake native FMUs: what a model implements for the generic FMI glue (the Reference-FMUs split).
 *
 * One model (aarwake_point_model.c: the single-point wake; aarwake_loads_model.c: the receiver's
 * loads) is compiled with one glue (aarwake_fmi2.c for FMI 2.0, aarwake_fmi3.c for FMI 3.0) into
 * one binary. The glue owns the FMI state machine, the arguments' checks, the time, the log
 * categories and the status functions; the model owns its variables' values and computes. The
 * model's variables are the generated aarwake_native_variables.h (aarwake/runtime/variables.py):
 * the glue reads AW_N_VARIABLES, AW_VARIABLE_TYPES, AW_VARIABLE_CAUSALITIES, AW_VARIABLE_NAMES,
 * AW_GUID and AW_MODEL_IDENTIFIER from it, the model its AW_VR_* value references.
 *
 * What the glue guarantees before it calls the model (so a model checks none of it):
 *   - every value reference is < AW_N_VARIABLES and of the function's type ('R', 'B', 'S');
 *   - a set is of an input (any state but terminated, error and stepFailed) or of a parameter
 *     (before exitInitializationMode only); never of an output or a calculated parameter;
 *   - array arguments are not NULL when n > 0; a string to set is not NULL;
 *   - aw_model_do_step's t is finite and h is finite and > 0;
 *   - the calls come in the order of the state machine: instantiate, set*, initialize (once,
 *     and again only after reset), then do_step / get* / set* of inputs, reset at any time, free.
 * What the model guarantees:
 *   - no call blocks or returns early a partial result; nothing is allocated in do_step;
 *   - AW_DISCARD from do_step (a non-finite input or a result it cannot give) leaves every
 *     output at its last good value and has logged the reason; the glue then ends the run
 *     (FMI's stepFailed with terminated true): the model is not stepped again before a reset;
 *   - AW_ERROR from initialize (a table or parameter it cannot use) has logged the reason naming
 *     the file or the parameter; the glue then only gets, resets and frees;
 *   - a warning is logged through aw_logf, which is also how the glue learns that the call
 *     returns Warning; a model formats nothing the host did not ask for (aw_logf checks first).
 * Instances share nothing they write: the model keeps all of an instance's state in its aw_model.
 */
#ifndef AARWAKE_MODEL_API_H
#define AARWAKE_MODEL_API_H

#include <stddef.h>

/* in the order of severity, as FMI's fmi2Status / fmi3Status (the glue maps them one to one) */
typedef enum { AW_OK = 0, AW_WARNING = 1, AW_DISCARD = 2, AW_ERROR = 3, AW_FATAL = 4 } aw_status;

/* The log of one instance: the glue fills it in, the model logs through aw_logf. */
typedef void aw_log_sink(void *glue, aw_status status, const char *category, const char *message);
typedef struct {
    aw_log_sink *sink;       /* the glue's: hands a message to the host's logger */
    void *glue;              /* the glue's instance, given back to sink */
    unsigned enabled;        /* bit (1u << status): the statuses whose messages the host wants */
    aw_status worst;         /* the most severe status logged (sent or not) since the glue cleared it */
} aw_log;

/* the log category of a status, as the model descriptions declare them: logStatusWarning, ... */
const char *aw_log_category(aw_status status);
/* does the host want messages of this status? (check before making an expensive message) */
int aw_log_enabled(const aw_log *log, aw_status status);
/* Log a printf-formatted message of this status: worst is raised in any case (a warning is
 * returned as fmi2Warning even if the host silenced its message), the text is formatted and sent
 * only if the host enabled the status. log may be NULL (nothing happens). */
void aw_logf(aw_log *log, aw_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

typedef struct aw_model aw_model; /* the model's, opaque to the glue */

/* A new instance with every variable at its start. resources_dir: the FMU's resources folder
 * (no trailing separator). NULL if it cannot be made (the reason logged as an error); log stays
 * the glue's and lives until aw_model_free. */
aw_model *aw_model_instantiate(const char *instance_name, const char *resources_dir, aw_log *log);
void aw_model_free(aw_model *m);
/* every variable back to its start, tables released, as after instantiate; AW_ERROR (logged)
 * leaves the instance as it was */
aw_status aw_model_reset(aw_model *m);
/* exitInitializationMode: the parameters are taken, tables loaded, the outputs computed from the
 * inputs. AW_OK or AW_WARNING; AW_ERROR with the reason logged. */
aw_status aw_model_initialize(aw_model *m);
/* the step from t to t + h: the outputs from the inputs now. AW_OK, AW_WARNING, or AW_DISCARD
 * with the reason logged and every output kept (see above). */
aw_status aw_model_do_step(aw_model *m, double t, double h);

/* getters and setters of n variables at once (the glue checked vr and the causality) */
aw_status aw_model_get_real(aw_model *m, const unsigned vr[], size_t n, double value[]);
aw_status aw_model_set_real(aw_model *m, const unsigned vr[], size_t n, const double value[]);
aw_status aw_model_get_boolean(aw_model *m, const unsigned vr[], size_t n, int value[]);
aw_status aw_model_set_boolean(aw_model *m, const unsigned vr[], size_t n, const int value[]);
/* the strings stay valid until the next set or reset of that variable */
aw_status aw_model_get_string(aw_model *m, const unsigned vr[], size_t n, const char *value[]);
aw_status aw_model_set_string(aw_model *m, const unsigned vr[], size_t n, const char *const value[]);

#endif
