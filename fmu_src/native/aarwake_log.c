/* aarwake native FMUs: the instance's log (aarwake_model_api.h), shared by the model and the glue.
 *
 * The check comes before the formatting: a host that enabled only logStatusError pays one test
 * per warning, no snprintf. The status is recorded whether or not the message is sent, because
 * what a call returns (fmi2Warning) must not depend on what the host chose to read.
 */
#include "aarwake_model_api.h"

#include <stdarg.h>
#include <stdio.h>

#define AW_MESSAGE_BYTES 2048

const char *aw_log_category(aw_status status) {
    switch (status) {
    case AW_OK: return "logEvents";
    case AW_WARNING: return "logStatusWarning";
    case AW_DISCARD: return "logStatusDiscard";
    case AW_ERROR: return "logStatusError";
    default: return "logStatusFatal";
    }
}

int aw_log_enabled(const aw_log *log, aw_status status) {
    return log != NULL && log->sink != NULL && (log->enabled & (1u << status)) != 0;
}

void aw_logf(aw_log *log, aw_status status, const char *fmt, ...) {
    char message[AW_MESSAGE_BYTES];
    va_list ap;
    if (log == NULL) return;
    if (status > log->worst) log->worst = status;
    if (!aw_log_enabled(log, status)) return;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    log->sink(log->glue, status, aw_log_category(status), message);
}
