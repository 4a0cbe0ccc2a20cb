/* A test harness for the native FMU's table code (tests/test_native_naming.py compiles it with the
 * FMU's sources/): no FMI, the C functions themselves.
 *
 *     aw_table_harness peek TABLE        V_ref and span from the table's header alone, or the reason
 *     aw_table_harness name FILE MACH CL the table-naming warning of a file name, or nothing
 *     aw_table_harness crc FILE CUT      aw_crc32 of the file's bytes, whole and continued after CUT bytes
 *     aw_table_harness log               aw_logf with warnings silenced formats nothing (an argument that
 *                                        would crash the formatting is given) yet records the warning
 */
#include "aarwake_file.h"
#include "aarwake_model.h"
#include "aarwake_model_api.h"
#include "aarwake_naming.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int sent;
static void count_sink(void *glue, aw_status status, const char *category, const char *message) {
    (void)glue;
    sent++;
    printf("sent %d %s %s\n", (int)status, category, message);
}

int main(int argc, char **argv) {
    char err[2048];
    if (argc == 3 && strcmp(argv[1], "peek") == 0) {
        double V_ref, span;
        if (aw_table_peek(argv[2], &V_ref, &span, err, sizeof err) != 0) { printf("%s\n", err); return 2; }
        printf("%.17g %.17g\n", V_ref, span);
        return 0;
    }
    if (argc == 5 && strcmp(argv[1], "name") == 0) {
        char text[2048];
        if (aw_name_disagreement(argv[2], strtod(argv[3], NULL), strtod(argv[4], NULL), text, sizeof text))
            printf("%s\n", text);
        return 0;
    }
    if (argc == 4 && strcmp(argv[1], "crc") == 0) {
        FILE *f = fopen(argv[2], "rb");
        static unsigned char data[1 << 20];
        size_t n = f ? fread(data, 1, sizeof data, f) : 0, cut = (size_t)strtoul(argv[3], NULL, 10);
        if (f) fclose(f);
        if (cut > n) cut = n;
        printf("%lu %lu\n", (unsigned long)aw_crc32(0, data, n),
               (unsigned long)aw_crc32(aw_crc32(0, data, cut), data + cut, n - cut));
        return 0;
    }
    if (argc == 2 && strcmp(argv[1], "log") == 0) {
        aw_log log = {count_sink, NULL, 1u << AW_ERROR, AW_OK};
        const char *unformattable = (const char *)(uintptr_t)1; /* formatting it as %s would crash */
        aw_logf(&log, AW_WARNING, "%s", unformattable);
        printf("silenced: sent %d, worst %d\n", sent, (int)log.worst);
        log.enabled |= 1u << AW_WARNING;
        aw_logf(&log, AW_WARNING, "%s %d", "a warning", 7);
        printf("enabled: sent %d, worst %d\n", sent, (int)log.worst);
        return 0;
    }
    fprintf(stderr, "usage: aw_table_harness peek TABLE | name FILE MACH CL | crc FILE CUT | log\n");
    return 1;
}
