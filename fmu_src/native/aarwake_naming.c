/* aarwake native FMU: the table-naming rule's check (naming.py's name_disagreement), see aarwake_naming.h. */
#include "aarwake_naming.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* naming.py's _CONDITION, r"_m(\d{4})_cl(\d{4})(?:\.npz|\.awt)?$" ignoring case: the condition at
 * the name's end, before one of the table suffixes or none */
static int condition_in_name(const char *name, int *mach_digits, int *CL_digits) {
    static const char *const suffixes[3] = {"", ".npz", ".awt"};
    size_t n = strlen(name);
    for (int k = 0; k < 3; k++) {
        size_t sl = strlen(suffixes[k]);
        if (n < 13 + sl) continue;
        const char *s = name + n - sl, *c = s - 13;
        int ok = 1;
        for (size_t i = 0; i < sl; i++) ok &= (s[i] | 0x20) == suffixes[k][i];
        ok &= c[0] == '_' && (c[1] | 0x20) == 'm' && c[6] == '_' && (c[7] | 0x20) == 'c' && (c[8] | 0x20) == 'l';
        int m = 0, l = 0;
        for (int i = 0; i < 4; i++) {
            ok &= c[2 + i] >= '0' && c[2 + i] <= '9' && c[9 + i] >= '0' && c[9 + i] <= '9';
            m = 10 * m + (c[2 + i] - '0');
            l = 10 * l + (c[9 + i] - '0');
        }
        if (ok) {
            *mach_digits = m;
            *CL_digits = l;
            return 1;
        }
    }
    return 0;
}

int aw_name_disagreement(const char *file_name, double mach, double CL, char *buf, size_t size) {
    int m, l;
    buf[0] = '\0';
    if (!condition_in_name(file_name, &m, &l) || !isfinite(mach) || !isfinite(CL)) return 0;
    double stated_mach = m / 1000.0, stated_CL = l / 1000.0;
    /* Python's round(): to nearest, ties to even, as nearbyint in the default rounding mode */
    if (nearbyint(1000.0 * mach) == nearbyint(1000.0 * stated_mach) && nearbyint(1000.0 * CL) == nearbyint(1000.0 * stated_CL))
        return 0;
    snprintf(buf, size, "its file name %s says M %.3f, CL %.3f, but the table was made at M %.4g, CL %.4g (its meta): "
             "the name is wrong, the numbers are the meta's; rename the file or regenerate it", file_name, stated_mach,
             stated_CL, mach, CL);
    return 1;
}

int aw_name_warning(const char *instance, const char *path, const char *embedded_source, double mach, double CL,
                    char *buf, size_t size) {
    char problem[1024];
    const char *name = embedded_source;
    if (name == NULL) { /* Path(path).name */
        name = path;
        for (const char *p = path; *p; p++)
#ifdef _WIN32
            if (*p == '/' || *p == '\\') name = p + 1;
#else
            if (*p == '/') name = p + 1;
#endif
    }
    if (!aw_name_disagreement(name, mach, CL, problem, sizeof problem)) return 0;
    snprintf(buf, size, "AARWakeNative '%s' at initialization: the wake table %s: %s", instance, path, problem);
    return 1;
}
