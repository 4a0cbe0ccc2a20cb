/* Test helper for tests/test_native_fmu.py: the native FMU's number printing against Python's.
 *
 * Reads doubles (one a line, as C's %la hexadecimal so that every bit pattern travels exactly)
 * and writes, for each, the FMU's repr (aarwake_fmi2.c: Python's repr of a float, which the
 * warnings print times with) and aw_format_g at precisions 1 to 17 (aarwake_model.c: printf's
 * %.Pg), tab-separated; the test compares them with Python's repr and '%.*g'. It includes the
 * FMU's source so that its file-local repr is the one tested.
 */
#include "aarwake_fmi2.c"

int main(void) {
    char line[128], buf[64];
    while (fgets(line, sizeof line, stdin) != NULL) {
        double v = strtod(line, NULL);
        fputs(repr(v, buf, sizeof buf), stdout);
        for (int P = 1; P <= 17; P++) {
            putchar('\t');
            fputs(aw_format_g(v, P, buf, sizeof buf), stdout);
        }
        putchar('\n');
    }
    return 0;
}
