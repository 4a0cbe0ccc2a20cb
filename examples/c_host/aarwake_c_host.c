/* A plain C host for the native AARWake FMUs: dlopen, FMI 2.0 co-simulation calls, no Python.
 *
 * What docs/native_build.md shows and tests/test_native_fmu.py runs. Build (Linux):
 *     cc -std=c99 -O2 -I FMU/sources -o aarwake_c_host aarwake_c_host.c -ldl -lpthread -lm
 * Run with the folder of an unzipped AARWakeLoadsNative.fmu (the receiver-loads FMU, docs/fmu_loads_native.md):
 *     aarwake_c_host FMU_DIR loads N        N steps of 0.01 s along a smooth trajectory with body rates, print
 *                                           in_table and the 15 loads (dF, dM in N and N m, body axes, about the CG)
 * Run with the folder of an unzipped AARWakeNative.fmu (the single-point FMU):
 *     aarwake_c_host FMU_DIR run N          N steps along a smooth trajectory, print the last outputs
 *     aarwake_c_host FMU_DIR bench N        median cost per cycle over N cycles (smooth and random) and init time
 *     aarwake_c_host FMU_DIR stdin          one line "x y z phi theta psi" in -> one line out: status, in_table,
 *                                           single_point_trusted, the 15 Real outputs
 *     aarwake_c_host FMU_DIR threads K N    K threads at once, each 3 times: create an instance (the even ones
 *                                           on the shared embedded table, the odd ones on their own copy of
 *                                           its file), N steps, free it: outputs bit-identical to one alone
 *     aarwake_c_host FMU_DIR share K [DIR2] K instances alive at once on the embedded table hold one copy
 *                                           of it (the counts of a test build, cmake -DAARWAKE_TEST_HOOKS=ON,
 *                                           and the resident memory), one given
 *                                           the table's file as its parameter its own; all freed: none.
 *                                           With DIR2 (an FMU folder with another table), one more instance
 *                                           of this binary whose resources are DIR2's: a second copy, its
 *                                           outputs those of DIR2's table
 *     aarwake_c_host FMU_DIR abuse BADTABLE bad calls, bad inputs, a bad table: every answer as documented
 * It exits with status 0 when all went as expected, 1 otherwise (the message says what).
 */
#define _POSIX_C_SOURCE 200809L
#include "fmi2Functions.h"

#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define N_IN 6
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
    fmi2SetStringTYPE *set_string;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2ResetTYPE *reset;
    fmi2GetBooleanStatusTYPE *get_boolean_status;
    fmi2GetRealStatusTYPE *get_real_status;
} api;

static char guid[128], resources[4096], embedded_table[4096], model_identifier[128];
static fmi2ValueReference vr_in[N_IN], vr_out[N_OUT], vr_flags[2], vr_table, vr_b_receiver; /* in_table, single_point_trusted */
static const char *in_names[N_IN] = {"x", "y", "z", "phi", "theta", "psi"};
static const char *out_names[N_OUT] = {"u_w", "v_w", "w_w", "p_w", "p2_w", "q_w", "r_w", "r2_w", "u_wT", "v_wT", "w_wT",
                                       "distance_tip_m", "distance_kink_m", "distance_sheet_m", "height_above_sheet_m"};
static int quiet_log = 0;
static int n_logged[5];
static pthread_mutex_t log_lock = PTHREAD_MUTEX_INITIALIZER;

/* called by instances on several threads at once (threads mode): the counts and the lines under a lock */
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)category;
    pthread_mutex_lock(&log_lock);
    if (status >= 0 && status < 5) n_logged[status]++;
    if (!quiet_log) {
        va_list ap;
        va_start(ap, message);
        fprintf(stderr, "[%s %d] ", name, (int)status);
        vfprintf(stderr, message, ap);
        fputc('\n', stderr);
        va_end(ap);
    }
    pthread_mutex_unlock(&log_lock);
}

static const fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};

static int die(const char *what) {
    fprintf(stderr, "aarwake_c_host: %s\n", what);
    exit(1);
}

/* the valueReference of a variable, from modelDescription.xml (name="..." valueReference="...") */
static fmi2ValueReference find_vr(const char *xml, const char *name) {
    char key[96];
    snprintf(key, sizeof key, "name=\"%s\" valueReference=\"", name);
    const char *p = strstr(xml, key);
    if (p == NULL) { fprintf(stderr, "variable %s\n", name); die("a variable is missing from modelDescription.xml"); }
    return (fmi2ValueReference)strtoul(p + strlen(key), NULL, 10);
}

static void *sym(const char *name) {
    void *f = dlsym(api.lib, name);
    if (f == NULL) { fprintf(stderr, "%s: ", name); die("symbol missing from the FMU's binary"); }
    return f;
}

/* the receiver-loads FMU's inputs (the pose and the body rates) and outputs (the increments of force,
 * moment and their coefficients), as its modelDescription.xml lists them */
#define N_LOADS_IN 9
#define N_LOADS_OUT 15
static fmi2ValueReference vr_loads_in[N_LOADS_IN], vr_loads_out[N_LOADS_OUT];
static const char *loads_in_names[N_LOADS_IN] = {"x", "y", "z", "phi", "theta", "psi", "p", "q", "r"};
static const char *loads_out_names[N_LOADS_OUT] = {"dF_x", "dF_y", "dF_z", "dM_x", "dM_y", "dM_z", "dC_X", "dC_Y",
                                                   "dC_Z", "dC_l", "dC_m", "dC_n", "dC_l_wing", "dC_l_tail", "dC_l_fin"};

static void find_loads_vrs(const char *xml) {
    for (int k = 0; k < N_LOADS_IN; k++) vr_loads_in[k] = find_vr(xml, loads_in_names[k]);
    for (int k = 0; k < N_LOADS_OUT; k++) vr_loads_out[k] = find_vr(xml, loads_out_names[k]);
}

static void load(const char *dir) {
    char path[4096];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "rb");
    if (f == NULL) die("cannot open modelDescription.xml");
    static char xml[1 << 17];
    size_t n = fread(xml, 1, sizeof xml - 1, f);
    xml[n] = '\0';
    fclose(f);
    const char *g = strstr(xml, "guid=\"");
    if (g == NULL) die("no guid in modelDescription.xml");
    g += 6;
    size_t len = strcspn(g, "\"");
    if (len >= sizeof guid) die("guid too long");
    memcpy(guid, g, len);
    const char *m = strstr(xml, "modelIdentifier=\"");
    if (m == NULL) die("no modelIdentifier in modelDescription.xml");
    m += 17;
    len = strcspn(m, "\"");
    if (len >= sizeof model_identifier) die("modelIdentifier too long");
    memcpy(model_identifier, m, len);
    if (strcmp(model_identifier, "AARWakeLoadsNative") == 0) {
        find_loads_vrs(xml);
    } else {
        for (int k = 0; k < N_IN; k++) vr_in[k] = find_vr(xml, in_names[k]);
        for (int k = 0; k < N_OUT; k++) vr_out[k] = find_vr(xml, out_names[k]);
        vr_flags[1] = find_vr(xml, "single_point_trusted");
        vr_b_receiver = find_vr(xml, "b_receiver");
    }
    vr_flags[0] = find_vr(xml, "in_table");
    vr_table = find_vr(xml, "table");
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    snprintf(embedded_table, sizeof embedded_table, "%s/resources/wake_table.awt", dir);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model_identifier);
    api.lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (api.lib == NULL) { fprintf(stderr, "%s\n", dlerror()); die("dlopen failed"); }
    api.instantiate = sym("fmi2Instantiate");
    api.free_instance = sym("fmi2FreeInstance");
    api.setup = sym("fmi2SetupExperiment");
    api.enter_init = sym("fmi2EnterInitializationMode");
    api.exit_init = sym("fmi2ExitInitializationMode");
    api.terminate = sym("fmi2Terminate");
    api.set_real = sym("fmi2SetReal");
    api.get_real = sym("fmi2GetReal");
    api.get_boolean = sym("fmi2GetBoolean");
    api.set_string = sym("fmi2SetString");
    api.do_step = sym("fmi2DoStep");
    api.get_state = sym("fmi2GetFMUstate");
    api.reset = sym("fmi2Reset");
    api.get_boolean_status = sym("fmi2GetBooleanStatus");
    api.get_real_status = sym("fmi2GetRealStatus");
}

/* instantiated with the resources at resources_uri, set up, in initialization mode, the table parameter set */
static fmi2Component start_at(const char *name, const char *table, const char *resources_uri) {
    fmi2Component c = api.instantiate(name, fmi2CoSimulation, guid, resources_uri, &callbacks, fmi2False, fmi2False);
    if (c == NULL) die("fmi2Instantiate failed");
    if (api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK) die("fmi2SetupExperiment failed");
    if (api.enter_init(c) != fmi2OK) die("fmi2EnterInitializationMode failed");
    if (table != NULL && api.set_string(c, &vr_table, 1, &table) != fmi2OK) die("fmi2SetString failed");
    return c;
}

static fmi2Component start(const char *name, const char *table) { return start_at(name, table, resources); }

/* a smooth pass across the wake one span behind, attitude varying */
static void trajectory(long i, double in[N_IN]) {
    double t = 1e-3 * (double)i;
    in[0] = -44.55 + 5.0 * sin(0.05 * t);
    in[1] = 15.0 * sin(0.2 * t);
    in[2] = 3.0 + 2.0 * cos(0.13 * t);
    in[3] = 0.3 * sin(0.7 * t);
    in[4] = 0.05 * sin(0.3 * t);
    in[5] = 0.1 * cos(0.4 * t);
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* inside: in_table, then single_point_trusted */
static fmi2Status cycle(fmi2Component c, const double in[N_IN], double t, double out[N_OUT], fmi2Boolean inside[2]) {
    api.set_real(c, vr_in, N_IN, in);
    fmi2Status s = api.do_step(c, t, 1e-3, fmi2True);
    api.get_real(c, vr_out, N_OUT, out);
    api.get_boolean(c, vr_flags, 2, inside);
    return s;
}

static int run(long n) {
    double in[N_IN], out[N_OUT];
    fmi2Boolean inside[2] = {fmi2False, fmi2False};
    fmi2Component c = start("run", NULL);
    trajectory(0, in);
    api.set_real(c, vr_in, N_IN, in);
    if (api.exit_init(c) > fmi2Warning) die("fmi2ExitInitializationMode failed");
    for (long i = 0; i < n; i++) {
        trajectory(i, in);
        if (cycle(c, in, 1e-3 * i, out, inside) > fmi2Warning) die("fmi2DoStep failed"); /* a warning: an excursion */
    }
    printf("after %ld steps: in_table %d single_point_trusted %d", n, (int)inside[0], (int)inside[1]);
    for (int k = 0; k < N_OUT; k++) printf(" %s %.6g", out_names[k], out[k]);
    printf("\n");
    api.terminate(c);
    api.free_instance(c);
    return 0;
}

/* the loads FMU: N steps of 0.01 s along the smooth trajectory, the body rates those of its attitude's
 * wobble (rad/s); a warning (the receiver leaving the grid) is no failure */
static int run_loads(long n) {
    double in[N_LOADS_IN], out[N_LOADS_OUT];
    fmi2Boolean inside = fmi2False;
    fmi2Component c = start("loads", NULL);
    for (long i = 0; i <= n; i++) {
        trajectory(10 * i, in); /* the pose: 10 ms a step */
        double t = 1e-2 * (double)i;
        in[6] = 0.21 * cos(0.7 * t);
        in[7] = 0.015 * cos(0.3 * t);
        in[8] = -0.04 * sin(0.4 * t);
        api.set_real(c, vr_loads_in, N_LOADS_IN, in);
        if (i == 0) {
            if (api.exit_init(c) > fmi2Warning) die("fmi2ExitInitializationMode failed");
            continue;
        }
        if (api.do_step(c, t - 1e-2, 1e-2, fmi2True) > fmi2Warning) die("fmi2DoStep failed");
        if (api.get_real(c, vr_loads_out, N_LOADS_OUT, out) > fmi2Warning) die("fmi2GetReal failed");
        if (api.get_boolean(c, vr_flags, 1, &inside) > fmi2Warning) die("fmi2GetBoolean failed");
    }
    printf("after %ld steps: in_table %d", n, (int)inside);
    for (int k = 0; k < N_LOADS_OUT; k++) printf(" %s %.6g", loads_out_names[k], out[k]);
    printf("\n");
    api.terminate(c);
    api.free_instance(c);
    return 0;
}

/* median cost of one cycle (set 6 inputs, doStep, get 15 Reals, in_table and single_point_trusted): cycles in
 * batches of 100, each batch timed, the median over the batches divided by 100; *warnings: those logged
 * per cycle (each one made and handed to the logger is part of the cost) */
static double bench_cycles(fmi2Component c, long n, int random_points, double *warnings) {
    enum { BATCH = 100 };
    long batches = n / BATCH;
    double *per = malloc(sizeof(double) * (size_t)batches), out[N_OUT];
    double (*inputs)[N_IN] = malloc(sizeof(double[N_IN]) * BATCH * 64);
    fmi2Boolean inside[2];
    unsigned long long state = 88172645463325252ull;
    if (per == NULL || inputs == NULL) die("out of memory");
    /* the inputs are made before timing: the host's own arithmetic is not the FMU's cost */
    for (long i = 0; i < BATCH * 64; i++) {
        if (random_points) {
            double u[N_IN];
            for (int k = 0; k < N_IN; k++) {
                state ^= state << 13; state ^= state >> 7; state ^= state << 17;
                u[k] = (double)(state >> 11) / 9007199254740992.0;
            }
            inputs[i][0] = -90.0 + 70.0 * u[0];
            inputs[i][1] = -35.0 + 70.0 * u[1];
            inputs[i][2] = -12.0 + 24.0 * u[2];
            for (int k = 3; k < N_IN; k++) inputs[i][k] = -3.14159 + 6.28318 * u[k];
        } else {
            trajectory(i, inputs[i]);
        }
    }
    long i = 0;
    int logged = n_logged[fmi2Warning];
    for (long b = 0; b < batches; b++) {
        double t0 = now();
        for (int k = 0; k < BATCH; k++, i++)
            cycle(c, inputs[i % (BATCH * 64)], 1e-3 * i, out, inside);
        per[b] = (now() - t0) / BATCH;
    }
    *warnings = (double)(n_logged[fmi2Warning] - logged) / (double)(batches * BATCH);
    qsort(per, (size_t)batches, sizeof(double), cmp_double);
    double median = per[batches / 2];
    free(per);
    free(inputs);
    return median;
}

static int bench(long n) {
    double in[N_IN], init_s[21];
    quiet_log = 1; /* random points leave the grid: one warning per excursion */
    for (int r = 0; r < 21; r++) {
        double t0 = now();
        fmi2Component c = start("init", NULL);
        trajectory(0, in);
        api.set_real(c, vr_in, N_IN, in);
        if (api.exit_init(c) > fmi2Warning) die("fmi2ExitInitializationMode failed");
        init_s[r] = now() - t0;
        api.terminate(c);
        api.free_instance(c);
    }
    qsort(init_s, 21, sizeof(double), cmp_double);
    fmi2Component c = start("bench", NULL);
    trajectory(0, in);
    api.set_real(c, vr_in, N_IN, in);
    if (api.exit_init(c) > fmi2Warning) die("fmi2ExitInitializationMode failed");
    double warned_smooth, warned_random;
    double smooth = bench_cycles(c, n, 0, &warned_smooth), random = bench_cycles(c, n, 1, &warned_random);
    printf("instantiate + initialize: median %.2f ms of 21\n", 1e3 * init_s[10]);
    printf("cycle, smooth trajectory: median %.3f us over %ld cycles (%.4f warnings a cycle)\n", 1e6 * smooth, n,
           warned_smooth);
    printf("cycle, random points: median %.3f us over %ld cycles (%.3f warnings a cycle)\n", 1e6 * random, n,
           warned_random);
    api.terminate(c);
    api.free_instance(c);
    return 0;
}

static int from_stdin(void) {
    double in[N_IN], out[N_OUT];
    fmi2Boolean inside[2];
    long i = 0;
    fmi2Component c = start("stdin", NULL);
    quiet_log = 1;
    if (api.exit_init(c) > fmi2Warning) die("fmi2ExitInitializationMode failed");
    while (scanf("%lf %lf %lf %lf %lf %lf", &in[0], &in[1], &in[2], &in[3], &in[4], &in[5]) == N_IN) {
        fmi2Status s = cycle(c, in, 1e-3 * i++, out, inside);
        printf("%d %d %d", (int)s, (int)inside[0], (int)inside[1]);
        for (int k = 0; k < N_OUT; k++) printf(" %.17g", out[k]);
        printf("\n");
    }
    api.terminate(c);
    api.free_instance(c);
    return 0;
}

#define ROUNDS 3
typedef struct { long n; char name[32]; const char *table; unsigned long long bits[ROUNDS]; } job;

/* ROUNDS times: an instance made, initialised, stepped n times along a trajectory, freed; bits[r]
 * hashes every output of every step of round r */
static void *run_job(void *arg) {
    job *j = arg;
    double in[N_IN], out[N_OUT];
    fmi2Boolean inside[2];
    for (int r = 0; r < ROUNDS; r++) {
        fmi2Component c = start(j->name, j->table);
        if (api.exit_init(c) > fmi2Warning) die("fmi2ExitInitializationMode failed");
        j->bits[r] = 0;
        for (long i = 0; i < j->n; i++) {
            trajectory(37 * i, in);
            cycle(c, in, 1e-3 * i, out, inside);
            for (int k = 0; k < N_OUT; k++) {
                unsigned long long b;
                memcpy(&b, &out[k], sizeof b);
                j->bits[r] = j->bits[r] * 1099511628211ull ^ b; /* order-sensitive: every output of every step */
            }
        }
        api.terminate(c);
        api.free_instance(c);
    }
    return NULL;
}

static int threads(int k, long n) {
    job alone = {n, "alone", NULL, {0}};
    job *jobs = calloc((size_t)k, sizeof(job));
    pthread_t *tid = calloc((size_t)k, sizeof(pthread_t));
    if (jobs == NULL || tid == NULL) die("out of memory");
    quiet_log = 1;
    run_job(&alone);
    /* the threads' instances are made, stepped and freed while the others' are: the shared
     * table is taken and let go of from several threads at once */
    for (int i = 0; i < k; i++) {
        jobs[i].n = n;
        jobs[i].table = i % 2 ? embedded_table : NULL;
        snprintf(jobs[i].name, sizeof jobs[i].name, "thread%d", i);
        if (pthread_create(&tid[i], NULL, run_job, &jobs[i]) != 0) die("pthread_create failed");
    }
    int same = 1;
    for (int i = 0; i < k; i++) {
        pthread_join(tid[i], NULL);
        for (int r = 0; r < ROUNDS; r++) same &= jobs[i].bits[r] == alone.bits[0];
    }
    same &= alone.bits[1] == alone.bits[0] && alone.bits[2] == alone.bits[0];
    free(jobs);
    free(tid);
    printf("%d threads x %d instances x %ld steps: %s\n", k, ROUNDS, n,
           same ? "identical to one instance alone" : "DIFFERENT");
    return same ? 0 : 1;
}

/* the process's resident memory, bytes (Linux), -1 where unknown */
static double resident_bytes(void) {
    long pages = -1, resident = -1;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f == NULL) return -1.0;
    int got = fscanf(f, "%ld %ld", &pages, &resident);
    fclose(f);
    return got == 2 ? (double)resident * 4096.0 : -1.0;
}

typedef void shared_counts_fn(int *copies, int *users);

/* k instances at once on the embedded table: one copy between them; one with its own table; with
 * other_dir, an instance on that folder's embedded table: a copy of its own, its outputs that table's */
static int share(int k, const char *other_dir) {
    shared_counts_fn *counts = (shared_counts_fn *)dlsym(api.lib, "AARWakeNative_sharedTableCounts");
    if (counts == NULL)
        die("share mode needs a test build of the binary, which exports AARWakeNative_sharedTableCounts: "
            "cmake -S FMU/sources -B build -DAARWAKE_TEST_HOOKS=ON (docs/native_build.md)");
    fmi2Component *c = calloc((size_t)k, sizeof *c);
    double in[N_IN], out[N_OUT], out_own[N_OUT];
    fmi2Boolean inside[2];
    int copies[4], users[4], failures = 0, differ = 0;
    if (c == NULL) die("out of memory");
    quiet_log = 1;
    counts(&copies[0], &users[0]);
    double before = resident_bytes();
    for (int i = 0; i < k; i++) {
        char name[32];
        snprintf(name, sizeof name, "shared%d", i);
        c[i] = start(name, NULL);
        if (api.exit_init(c[i]) > fmi2Warning) die("fmi2ExitInitializationMode failed");
    }
    double grown = resident_bytes() - before;
    counts(&copies[1], &users[1]);
    fmi2Component own = start("own", embedded_table);
    if (api.exit_init(own) > fmi2Warning) die("fmi2ExitInitializationMode failed (own table)");
    counts(&copies[2], &users[2]);
    int other_copies = 0, other_users = 0, other_same = 0, other_differs = 0;
    if (other_dir != NULL) {
        char uri[4200], file[4200];
        snprintf(uri, sizeof uri, "file://%s/resources", other_dir);
        snprintf(file, sizeof file, "%s/resources/wake_table.awt", other_dir);
        fmi2Component other = start_at("other", NULL, uri), other_own = start("other own", file);
        if (api.exit_init(other) > fmi2Warning || api.exit_init(other_own) > fmi2Warning) die("the other folder's table failed");
        counts(&other_copies, &other_users);
        for (long i = 0; i < 1000; i++) {
            double a[N_OUT], b[N_OUT];
            trajectory(i, in);
            cycle(other, in, 1e-3 * i, a, inside);
            cycle(other_own, in, 1e-3 * i, b, inside);
            cycle(c[0], in, 1e-3 * i, out, inside);
            other_same += memcmp(a, b, sizeof a) == 0;
            other_differs += memcmp(a, out, sizeof a) != 0;
        }
        api.free_instance(other);
        api.free_instance(other_own);
        printf("other folder: %d copies, %d users; of 1000 steps %d equal its table's own copy's, %d differ from "
               "this folder's\n", other_copies, other_users, other_same, other_differs);
        if (other_same != 1000 || other_differs == 0) failures++;
    }
    for (long i = 0; i < 1000; i++) {
        trajectory(i, in);
        cycle(own, in, 1e-3 * i, out_own, inside);
        for (int j = 0; j < k; j++) {
            cycle(c[j], in, 1e-3 * i, out, inside);
            differ += memcmp(out, out_own, sizeof out) != 0;
        }
    }
    api.free_instance(own);
    for (int i = 0; i < k; i++) {
        if (i == k / 2) counts(&copies[3], &users[3]); /* half freed: still the one copy */
        api.free_instance(c[i]);
    }
    int copies_after, users_after;
    counts(&copies_after, &users_after);
    printf("share %d: before: %d copies, %d users; %d instances initialised: %d copies, %d users, resident memory "
           "grew %.1f MB; with one on its own table: %d copies, %d users; half freed: %d copies, %d users; all freed: "
           "%d copies, %d users; %d steps that differ from the own table's\n", k, copies[0], users[0], k, copies[1],
           users[1], grown / 1e6, copies[2], users[2], copies[3], users[3], copies_after, users_after, differ);
    free(c);
    return failures || differ ? 1 : 0;
}

#define EXPECT(call, status, what) \
    do { fmi2Status got_ = (call); if (got_ != (status)) { fprintf(stderr, "%s: got status %d\n", what, (int)got_); failures++; } } while (0)

/* bad calls and bad inputs: every one answered with the documented status, nothing crashes */
static int abuse(const char *bad_table) {
    int failures = 0;
    double in[N_IN], out[N_OUT], nan_in[N_IN];
    fmi2Boolean inside[2];
    fmi2ValueReference bad_vr = 9999;
    fmi2FMUstate state = NULL;
    quiet_log = 1;
    if (api.instantiate("bad guid", fmi2CoSimulation, "not-the-guid", resources, &callbacks, fmi2False, fmi2False) != NULL)
        { fprintf(stderr, "a wrong GUID was accepted\n"); failures++; }
    if (api.instantiate("bad uri", fmi2CoSimulation, guid, "http://example.org/x", &callbacks, fmi2False, fmi2False) != NULL)
        { fprintf(stderr, "a non-file URI was accepted\n"); failures++; }
    if (api.instantiate("me", fmi2ModelExchange, guid, resources, &callbacks, fmi2False, fmi2False) != NULL)
        { fprintf(stderr, "model exchange was accepted\n"); failures++; }
    fmi2Component c = api.instantiate("abuse", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2True);
    if (c == NULL) die("fmi2Instantiate failed");
    EXPECT(api.do_step(c, 0.0, 0.1, fmi2True), fmi2Error, "doStep before initialization");
    EXPECT(api.get_real(c, vr_out, N_OUT, out), fmi2Error, "getReal in instantiated");
    EXPECT(api.exit_init(c), fmi2Error, "exitInitializationMode before enter");
    EXPECT(api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK, "setupExperiment");
    EXPECT(api.enter_init(c), fmi2OK, "enterInitializationMode");
    EXPECT(api.set_real(c, &bad_vr, 1, in), fmi2Error, "setReal of an unknown vr");
    EXPECT(api.set_real(c, vr_in, N_IN, NULL), fmi2Error, "setReal with NULL values");
    EXPECT(api.set_real(c, NULL, 1, in), fmi2Error, "setReal with NULL vr");
    EXPECT(api.set_real(c, vr_out, 1, in), fmi2Error, "setReal of an output");
    EXPECT(api.set_real(c, &vr_table, 1, in), fmi2Error, "setReal of the String");
    EXPECT(api.get_state(c, &state), fmi2Error, "getFMUstate");
    trajectory(0, in);
    EXPECT(api.set_real(c, vr_in, N_IN, in), fmi2OK, "setReal of the inputs");
    EXPECT(api.exit_init(c), fmi2OK, "exitInitializationMode");
    for (long i = 0; i < 100000; i++) {
        trajectory(i, in);
        if (cycle(c, in, 1e-3 * i, out, inside) > fmi2Warning) { fprintf(stderr, "step %ld failed\n", i); failures++; break; }
    }
    in[0] = -1e6; /* far outside the grid: clamped, finite, and the call that warned returns fmi2Warning */
    EXPECT(cycle(c, in, 100.0, out, inside), fmi2Warning, "doStep outside the grid");
    for (int k = 0; k < N_OUT; k++) if (!isfinite(out[k])) { fprintf(stderr, "non-finite output outside\n"); failures++; }
    if (inside[0] || inside[1]) { fprintf(stderr, "in_table or single_point_trusted true outside the grid\n"); failures++; }
    EXPECT(api.set_string(c, &vr_table, 1, &bad_table), fmi2Error, "setString of the fixed table after initialization");
    /* a non-finite input: fmi2Discard, the outputs kept, the run over (stepFailed, terminated) */
    memcpy(nan_in, in, sizeof in);
    nan_in[1] = NAN;
    nan_in[4] = INFINITY;
    double before[N_OUT], after[N_OUT], last_time = -1.0;
    fmi2Boolean terminated = fmi2False;
    api.get_real(c, vr_out, N_OUT, before);
    EXPECT(cycle(c, nan_in, 100.001, after, inside), fmi2Discard, "doStep with NaN and inf inputs");
    if (memcmp(before, after, sizeof before) != 0) { fprintf(stderr, "outputs changed after a discarded step\n"); failures++; }
    EXPECT(api.get_boolean_status(c, fmi2Terminated, &terminated), fmi2OK, "getBooleanStatus(fmi2Terminated)");
    EXPECT(api.get_real_status(c, fmi2LastSuccessfulTime, &last_time), fmi2OK, "getRealStatus(fmi2LastSuccessfulTime)");
    if (!terminated || last_time != 100.0 + 1e-3) { fprintf(stderr, "after the discard: terminated %d, last time %g\n", (int)terminated, last_time); failures++; }
    EXPECT(api.do_step(c, 100.001, 1e-3, fmi2True), fmi2Error, "doStep after a discarded step");
    EXPECT(api.set_real(c, vr_in, N_IN, in), fmi2Error, "setReal after a discarded step");
    EXPECT(api.terminate(c), fmi2OK, "terminate");
    EXPECT(api.do_step(c, 100.0, 0.1, fmi2True), fmi2Error, "doStep after terminate");
    /* a step size that is not finite and > 0: the same, each on the instance reset and initialised again */
    const double bad_h[3] = {0.0, NAN, -1.0};
    for (int k = 0; k < 3; k++) {
        EXPECT(api.reset(c), fmi2OK, "reset");
        EXPECT(api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK, "setupExperiment after reset");
        EXPECT(api.enter_init(c), fmi2OK, "enterInitializationMode after reset");
        trajectory(0, in);
        EXPECT(api.set_real(c, vr_in, N_IN, in), fmi2OK, "setReal after reset");
        EXPECT(api.exit_init(c), fmi2OK, "exitInitializationMode after reset");
        EXPECT(api.do_step(c, 0.0, bad_h[k], fmi2True), fmi2Discard, "doStep with a step size 0, NaN or < 0");
        terminated = fmi2False;
        api.get_boolean_status(c, fmi2Terminated, &terminated);
        if (!terminated) { fprintf(stderr, "not terminated after a bad step size\n"); failures++; }
    }
    api.free_instance(c);
    api.free_instance(NULL);

    /* a bad table: exitInitializationMode fails with fmi2Error, another instance is unaffected */
    fmi2Component good = start("good", NULL);
    fmi2Component bad = start("bad table", bad_table);
    EXPECT(api.exit_init(bad), fmi2Error, "exitInitializationMode with a bad table");
    EXPECT(api.do_step(bad, 0.0, 0.1, fmi2True), fmi2Error, "doStep after a failed initialization");
    EXPECT(api.exit_init(good), fmi2OK, "exitInitializationMode of the good instance");
    trajectory(5, in);
    EXPECT(cycle(good, in, 0.0, out, inside), fmi2OK, "doStep of the good instance");
    api.free_instance(bad);
    /* a receiver span that is not a positive finite length: exitInitializationMode fails with fmi2Error */
    const double spans[2] = {-13.91, NAN};
    for (int k = 0; k < 2; k++) {
        fmi2Component span = start("bad span", NULL);
        EXPECT(api.set_real(span, &vr_b_receiver, 1, &spans[k]), fmi2OK, "setReal of b_receiver");
        EXPECT(api.exit_init(span), fmi2Error, "exitInitializationMode with a bad b_receiver");
        api.free_instance(span);
    }
    api.terminate(good);
    api.free_instance(good);
    printf("abuse: %d unexpected answers; logged: %d warnings, %d discards, %d errors, %d fatal\n", failures,
           n_logged[fmi2Warning], n_logged[fmi2Discard], n_logged[fmi2Error], n_logged[fmi2Fatal]);
    return failures || n_logged[fmi2Fatal] ? 1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 3)
        die("usage: aarwake_c_host FMU_DIR loads N (AARWakeLoadsNative) | run N | bench N | stdin | threads K N | "
            "share K [DIR2] | abuse BADTABLE (AARWakeNative)");
    load(argv[1]);
    int loads = strcmp(model_identifier, "AARWakeLoadsNative") == 0, status;
    if (loads != (strcmp(argv[2], "loads") == 0))
        die(loads ? "this is the loads FMU (AARWakeLoadsNative): its mode is 'loads N'"
                  : "mode 'loads N' is the loads FMU's (AARWakeLoadsNative); this FMU is another");
    if (loads && argc == 4) status = run_loads(atol(argv[3]));
    else if (strcmp(argv[2], "run") == 0 && argc == 4) status = run(atol(argv[3]));
    else if (strcmp(argv[2], "bench") == 0 && argc == 4) status = bench(atol(argv[3]));
    else if (strcmp(argv[2], "stdin") == 0) status = from_stdin();
    else if (strcmp(argv[2], "threads") == 0 && argc == 5) status = threads(atoi(argv[3]), atol(argv[4]));
    else if (strcmp(argv[2], "share") == 0 && (argc == 4 || argc == 5)) status = share(atoi(argv[3]), argc == 5 ? argv[4] : NULL);
    else if (strcmp(argv[2], "abuse") == 0 && argc == 4) status = abuse(argv[3]);
    else die("unknown mode");
    dlclose(api.lib);
    return status;
}
