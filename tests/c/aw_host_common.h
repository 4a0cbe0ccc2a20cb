/* What the tests' plain C hosts (aw_contract_host.c for FMI 2.0, aw_fmi3_host.c for FMI 3.0) share:
 * reading the model description, the poses they step through, the resident memory. */
#ifndef AW_HOST_COMMON_H
#define AW_HOST_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N_IN 6

static void die(const char *what) {
    fprintf(stderr, "aarwake test host: %s\n", what);
    exit(1);
}

/* modelDescription.xml of the FMU folder dir, whole, in a static buffer */
static const char *read_model_description(const char *dir) {
    static char xml[1 << 17];
    char path[4200];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "rb");
    if (f == NULL) die("cannot open modelDescription.xml");
    xml[fread(xml, 1, sizeof xml - 1, f)] = '\0';
    fclose(f);
    return xml;
}

/* the value of attribute="..." after the first occurrence of key in xml, into out */
static void xml_attribute(const char *xml, const char *attribute, char *out, size_t size) {
    char key[96];
    snprintf(key, sizeof key, "%s=\"", attribute);
    const char *p = strstr(xml, key);
    if (p == NULL || strcspn(p + strlen(key), "\"") >= size) die("an attribute is missing from modelDescription.xml");
    p += strlen(key);
    memcpy(out, p, strcspn(p, "\""));
    out[strcspn(p, "\"")] = '\0';
}

static unsigned find_vr(const char *xml, const char *name) {
    char key[96];
    snprintf(key, sizeof key, "name=\"%s\" valueReference=\"", name);
    const char *p = strstr(xml, key);
    if (p == NULL) die("a variable is missing from modelDescription.xml");
    return (unsigned)strtoul(p + strlen(key), NULL, 10);
}

static void input_vrs(const char *xml, unsigned vr[N_IN]) {
    static const char *names[N_IN] = {"x", "y", "z", "phi", "theta", "psi"};
    for (int k = 0; k < N_IN; k++) vr[k] = find_vr(xml, names[k]);
}

/* one span behind, a little below: inside the grid */
static const double contact[N_IN] = {-44.55, 0.0, 3.0, 0.0, 0.0, 0.0};

static unsigned long long rng = 88172645463325252ull;
static double uniform(void) {
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

/* a random pose in and around the refuelling box: it leaves the grid and the trusted region often */
static void random_pose(double in[N_IN]) {
    in[0] = -150.0 + 140.0 * uniform();
    in[1] = -45.0 + 90.0 * uniform();
    in[2] = -20.0 + 40.0 * uniform();
    for (int k = 3; k < N_IN; k++) in[k] = -1.0 + 2.0 * uniform();
}

static long resident_kb(void) {
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f == NULL) return -1;
    if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = -1;
    fclose(f);
    return resident * 4; /* 4 KiB pages on the Linux machines these tests run on */
}

#endif
