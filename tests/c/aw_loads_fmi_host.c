/* A plain C host of the native loads FMU (AARWakeLoadsNative) through FMI 2.0 alone: dlopen, no Python
 * (tests/test_native_loads.py runs it, under valgrind too; benchmarks/bench_native_loads.py times it).
 *
 *     aw_loads_fmi_host FMU_DIR run N     two instances, N steps of 0.01 s along a smooth path; prints each
 *                                         instance's last x y z phi theta psi p q r, then its 15 loads,
 *                                         in_table and distance_tip_m (%.17g), one line an instance
 *     aw_loads_fmi_host FMU_DIR bench N   the median of 11 instantiation + initialization times (ms), alone
 *                                         (the embedded table loaded each time) and beside an instance
 *                                         holding it (shared), and of N full cycles (9 inputs set,
 *                                         fmi2DoStep, 15 Reals and in_table got; us), smooth path
 * Exit status 0 when every call answered as expected, 1 otherwise (the message says which).
 */
#define _POSIX_C_SOURCE 200809L
#include "fmi2Functions.h"

#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define N_IN 9
#define N_OUT 15

static struct {
    void *lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2DoStepTYPE *do_step;
} api;

static char guid[128], resources[4096];
static fmi2ValueReference vr_in[N_IN], vr_out[N_OUT], vr_in_table, vr_tip;
static const char *in_names[N_IN] = {"x", "y", "z", "phi", "theta", "psi", "p", "q", "r"};
static const char *out_names[N_OUT] = {"dF_x", "dF_y", "dF_z", "dM_x", "dM_y", "dM_z", "dC_X", "dC_Y",
                                       "dC_Z", "dC_l", "dC_m", "dC_n", "dC_l_wing", "dC_l_tail", "dC_l_fin"};

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)name; (void)category;
    if (status > fmi2Warning) fprintf(stderr, "[%d] %s\n", (int)status, message);
}

static const fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};

static void die(const char *what) {
    fprintf(stderr, "aw_loads_fmi_host: %s\n", what);
    exit(1);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static fmi2ValueReference find_vr(const char *xml, const char *name) {
    char key[96];
    snprintf(key, sizeof key, "name=\"%s\" valueReference=\"", name);
    const char *p = strstr(xml, key);
    if (p == NULL) die("a variable is missing from modelDescription.xml");
    return (fmi2ValueReference)strtoul(p + strlen(key), NULL, 10);
}

static void *sym(const char *name) {
    void *f = dlsym(api.lib, name);
    if (f == NULL) die("an FMI function is missing from the binary");
    return f;
}

static void load(const char *dir) {
    static char xml[1 << 17];
    char path[4200];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "rb");
    if (f == NULL) die("cannot open modelDescription.xml");
    xml[fread(xml, 1, sizeof xml - 1, f)] = '\0';
    fclose(f);
    const char *g = strstr(xml, "guid=\"");
    if (g == NULL || strcspn(g + 6, "\"") >= sizeof guid) die("no guid in modelDescription.xml");
    memcpy(guid, g + 6, strcspn(g + 6, "\""));
    for (int k = 0; k < N_IN; k++) vr_in[k] = find_vr(xml, in_names[k]);
    for (int k = 0; k < N_OUT; k++) vr_out[k] = find_vr(xml, out_names[k]);
    vr_in_table = find_vr(xml, "in_table");
    vr_tip = find_vr(xml, "distance_tip_m");
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    snprintf(path, sizeof path, "%s/binaries/linux64/AARWakeLoadsNative.so", dir);
    api.lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (api.lib == NULL) die(dlerror());
    api.instantiate = sym("fmi2Instantiate");
    api.free_instance = sym("fmi2FreeInstance");
    api.setup = sym("fmi2SetupExperiment");
    api.enter_init = sym("fmi2EnterInitializationMode");
    api.exit_init = sym("fmi2ExitInitializationMode");
    api.terminate = sym("fmi2Terminate");
    api.set_real = sym("fmi2SetReal");
    api.get_real = sym("fmi2GetReal");
    api.get_boolean = sym("fmi2GetBoolean");
    api.do_step = sym("fmi2DoStep");
}

/* a smooth path through the refuelling box at time s (tanker axes, m and rad; body rates, rad/s) */
static void pose(double s, int which, double in[N_IN]) {
    in[0] = -44.55 + 3.0 * sin(0.31 * s) - 3.0 * which;
    in[1] = 4.0 * sin(0.23 * s);
    in[2] = 4.0 + 2.0 * sin(0.17 * s + 1.0);
    in[3] = 0.05 * sin(0.5 * s);
    in[4] = 0.03 * sin(0.4 * s);
    in[5] = 0.02 * sin(0.3 * s);
    in[6] = 0.025 * cos(0.5 * s);
    in[7] = 0.012 * cos(0.4 * s);
    in[8] = 0.006 * cos(0.3 * s);
}

static fmi2Component started(const char *name, int which) {
    double in[N_IN];
    fmi2Component c = api.instantiate(name, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (c == NULL) die("fmi2Instantiate failed");
    pose(0.0, which, in);
    if (api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || api.enter_init(c) != fmi2OK
        || api.set_real(c, vr_in, N_IN, in) != fmi2OK || api.exit_init(c) > fmi2Warning)
        die("initialization failed");
    return c;
}

static void cycle(fmi2Component c, double t, int which, double out[N_OUT], fmi2Boolean *inside) {
    double in[N_IN];
    pose(t + 0.01, which, in);
    if (api.set_real(c, vr_in, N_IN, in) != fmi2OK || api.do_step(c, t, 0.01, fmi2True) > fmi2Warning
        || api.get_real(c, vr_out, N_OUT, out) != fmi2OK || api.get_boolean(c, &vr_in_table, 1, inside) != fmi2OK)
        die("a step's call failed");
}

int main(int argc, char **argv) {
    if (argc != 4) die("usage: aw_loads_fmi_host FMU_DIR run|bench N");
    load(argv[1]);
    int n = atoi(argv[3]);
    double out[N_OUT];
    fmi2Boolean inside = fmi2False;
    if (strcmp(argv[2], "run") == 0) {
        fmi2Component c[2] = {started("a", 0), started("b", 1)};
        for (int k = 0; k < n; k++)
            for (int i = 0; i < 2; i++) cycle(c[i], 0.01 * k, i, out, &inside);
        for (int i = 0; i < 2; i++) {
            double in[N_IN], tip;
            cycle(c[i], 0.01 * n, i, out, &inside);
            pose(0.01 * (n + 1), i, in);
            if (api.get_real(c[i], &vr_tip, 1, &tip) != fmi2OK) die("fmi2GetReal failed");
            for (int k = 0; k < N_IN; k++) printf("%.17g ", in[k]);
            for (int k = 0; k < N_OUT; k++) printf("%.17g ", out[k]);
            printf("%d %.17g\n", (int)inside, tip);
            if (api.terminate(c[i]) != fmi2OK) die("fmi2Terminate failed");
            api.free_instance(c[i]);
        }
    } else if (strcmp(argv[2], "bench") == 0) {
        double init[2][11], *times = malloc(sizeof(double) * (size_t)n);
        for (int shared = 0; shared < 2; shared++) {
            fmi2Component holder = shared ? started("holder", 0) : NULL;
            for (int k = 0; k < 11; k++) {
                double a = now_s();
                fmi2Component c = started("init", 0);
                init[shared][k] = now_s() - a;
                api.free_instance(c);
            }
            if (holder != NULL) api.free_instance(holder);
            qsort(init[shared], 11, sizeof **init, compare);
        }
        fmi2Component c = started("bench", 0);
        for (int k = 0; k < n; k++) {
            double a = now_s();
            cycle(c, 0.01 * k, 0, out, &inside);
            times[k] = now_s() - a;
        }
        api.free_instance(c);
        qsort(times, (size_t)n, sizeof *times, compare);
        printf("init %.2f ms shared %.2f ms cycle %.3f us\n", 1e3 * init[0][5], 1e3 * init[1][5], 1e6 * times[n / 2]);
        free(times);
    } else {
        die("unknown mode");
    }
    dlclose(api.lib);
    return 0;
}
