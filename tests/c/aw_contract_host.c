/* A plain C host of the tests (tests/test_native_contract.py): the native FMU's step contract, its
 * log categories and its memory, through FMI 2.0 alone (dlopen, no Python).
 *
 *     aw_contract_host FMU_DIR loop          fmusim's loop: 0.01 s steps to 1 s, the inputs NaN from
 *                                            t = 0.5 s; a step answered fmi2Discard is retried while
 *                                            fmi2Terminated is false, at most 1000 times. Prints how
 *                                            it ended.
 *     aw_contract_host FMU_DIR silent N      only logStatusError enabled, N steps at random poses in
 *                                            and around the grid: prints the messages logged (must be
 *                                            0) and the calls that returned fmi2Warning (must not be)
 *     aw_contract_host FMU_DIR soak N        every category enabled (the logger counts, prints nothing),
 *                                            N random steps: prints the warnings and the resident
 *                                            memory's growth after the first N / 10 steps
 *     aw_contract_host FMU_DIR warnings      each warning case once: prints "CASE STATUS" lines
 *     aw_contract_host FMU_DIR status        the status functions in each state: "STATE FUNCTION STATUS"
 */
#define _POSIX_C_SOURCE 200809L
#include "fmi2Functions.h"

#include "aw_host_common.h"

#include <dlfcn.h>
#include <math.h>

static struct {
    void *lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2SetDebugLoggingTYPE *set_debug_logging;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetStatusTYPE *get_status;
    fmi2GetRealStatusTYPE *get_real_status;
    fmi2GetIntegerStatusTYPE *get_integer_status;
    fmi2GetBooleanStatusTYPE *get_boolean_status;
    fmi2GetStringStatusTYPE *get_string_status;
} api;

static char guid[128], resources[4096];
static fmi2ValueReference vr_in[N_IN], vr_V_tanker, vr_u_w;
static long n_logged[5];
static int echo_log = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)name;
    if (status >= 0 && status < 5) n_logged[status]++;
    if (echo_log) fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static const fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};

static void *sym(const char *name) {
    void *f = dlsym(api.lib, name);
    if (f == NULL) die("an FMI function is missing from the binary");
    return f;
}

static void load(const char *dir) {
    char path[4200];
    const char *xml = read_model_description(dir);
    xml_attribute(xml, "guid", guid, sizeof guid);
    input_vrs(xml, vr_in);
    vr_V_tanker = find_vr(xml, "V_tanker");
    vr_u_w = find_vr(xml, "u_w");
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    snprintf(path, sizeof path, "%s/binaries/linux64/AARWakeNative.so", dir);
    api.lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (api.lib == NULL) die(dlerror());
    api.instantiate = sym("fmi2Instantiate");
    api.free_instance = sym("fmi2FreeInstance");
    api.setup = sym("fmi2SetupExperiment");
    api.enter_init = sym("fmi2EnterInitializationMode");
    api.exit_init = sym("fmi2ExitInitializationMode");
    api.terminate = sym("fmi2Terminate");
    api.reset = sym("fmi2Reset");
    api.set_debug_logging = sym("fmi2SetDebugLogging");
    api.set_real = sym("fmi2SetReal");
    api.get_real = sym("fmi2GetReal");
    api.do_step = sym("fmi2DoStep");
    api.get_status = sym("fmi2GetStatus");
    api.get_real_status = sym("fmi2GetRealStatus");
    api.get_integer_status = sym("fmi2GetIntegerStatus");
    api.get_boolean_status = sym("fmi2GetBooleanStatus");
    api.get_string_status = sym("fmi2GetStringStatus");
}

static fmi2Component instance(const char *name) {
    fmi2Component c = api.instantiate(name, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (c == NULL) die("fmi2Instantiate failed");
    return c;
}

static fmi2Status initialized(fmi2Component c, const double in[N_IN]) {
    if (api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK) die("fmi2SetupExperiment failed");
    if (api.enter_init(c) != fmi2OK) die("fmi2EnterInitializationMode failed");
    if (api.set_real(c, vr_in, N_IN, in) != fmi2OK) die("fmi2SetReal failed");
    return api.exit_init(c);
}

static int loop(void) {
    fmi2Component c = instance("loop");
    if (initialized(c, contact) > fmi2Warning) die("initialization failed");
    double t = 0.0, h = 0.01, in[N_IN];
    long tries = 0, steps = 0;
    fmi2Boolean terminated = fmi2False;
    fmi2Status status = fmi2OK;
    while (t < 1.0 - 1e-9 && !terminated) {
        memcpy(in, contact, sizeof in);
        in[1] = t >= 0.5 - 1e-9 ? NAN : 2.0 * t;
        if (api.set_real(c, vr_in, N_IN, in) > fmi2Warning) break; /* fmusim stops at an error */
        status = api.do_step(c, t, h, fmi2True);
        if (status == fmi2Discard) { /* fmusim: ask whether to go on; retry the step while not terminated */
            if (api.get_boolean_status(c, fmi2Terminated, &terminated) > fmi2Warning) break;
            if (!terminated && ++tries < 1000) continue;
            break;
        }
        if (status > fmi2Warning) break;
        t += h;
        steps++;
    }
    double last = -1.0;
    fmi2Status last_status = api.get_real_status(c, fmi2LastSuccessfulTime, &last);
    printf("loop: %ld steps, %ld retries, last status %d, terminated %d, last successful time %.6f (status %d), "
           "discards logged %ld\n", steps, tries, (int)status, (int)terminated, last, (int)last_status,
           n_logged[fmi2Discard]);
    fmi2Status ended = api.terminate(c);
    api.free_instance(c);
    printf("terminate %d\n", (int)ended);
    return 0;
}

static int random_steps(long n, int only_errors) {
    fmi2Component c = instance(only_errors ? "silent" : "soak");
    if (only_errors) {
        const fmi2String errors_only[1] = {"logStatusError"};
        if (api.set_debug_logging(c, fmi2True, 1, errors_only) != fmi2OK) die("fmi2SetDebugLogging failed");
    }
    if (initialized(c, contact) > fmi2Warning) die("initialization failed");
    double in[N_IN], out;
    long warned = 0, rss_start = 0, logged_before = 0;
    for (long i = 0; i < n; i++) {
        if (i == n / 10) {
            rss_start = resident_kb();
            logged_before = n_logged[fmi2Warning];
        }
        random_pose(in);
        api.set_real(c, vr_in, N_IN, in);
        fmi2Status s = api.do_step(c, 1e-3 * (double)i, 1e-3, fmi2True);
        if (s == fmi2Warning) warned++;
        else if (s != fmi2OK) die("a random step was not fmi2OK or fmi2Warning");
        api.get_real(c, &vr_u_w, 1, &out);
    }
    long rss_end = resident_kb();
    long logged = n_logged[0] + n_logged[1] + n_logged[2] + n_logged[3] + n_logged[4];
    printf("%s: %ld steps, %ld returned fmi2Warning, %ld messages logged (%ld warnings in the measured part), "
           "resident memory %ld kB -> %ld kB (growth %ld kB)\n", only_errors ? "silent" : "soak", n, warned, logged,
           n_logged[fmi2Warning] - logged_before, rss_start, rss_end, rss_end - rss_start);
    api.terminate(c);
    api.free_instance(c);
    return 0;
}

/* each case that warns: the call that warned returns fmi2Warning (printed as "case status") */
static int warnings(void) {
    double in[N_IN];
    fmi2Component c = instance("warnings");
    printf("init_inside %d\n", (int)initialized(c, contact));
    memcpy(in, contact, sizeof in);
    in[0] = -1e6; /* off the grid: the grid warning and the trust warning */
    api.set_real(c, vr_in, N_IN, in);
    printf("step_outside %d\n", (int)api.do_step(c, 0.0, 0.01, fmi2True));
    printf("step_still_outside %d\n", (int)api.do_step(c, 0.01, 0.01, fmi2True)); /* once per excursion */
    api.set_real(c, vr_in, N_IN, contact);
    printf("step_back_inside %d\n", (int)api.do_step(c, 0.02, 0.01, fmi2True));
    api.free_instance(c);
    c = instance("speed");
    const double knots = 350.0;
    if (api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || api.enter_init(c) != fmi2OK) die("setup");
    api.set_real(c, &vr_V_tanker, 1, &knots);
    printf("init_speed %d\n", (int)api.exit_init(c)); /* V_tanker far from the table's V_ref */
    api.free_instance(c);
    c = instance("outside at init");
    memcpy(in, contact, sizeof in);
    in[0] = 1e6;
    printf("init_outside %d\n", (int)initialized(c, in));
    api.free_instance(c);
    /* the same with the warnings silenced: still fmi2Warning, nothing logged */
    long before = n_logged[fmi2Warning];
    c = instance("silenced");
    const fmi2String errors_only[1] = {"logStatusError"};
    api.set_debug_logging(c, fmi2True, 1, errors_only);
    printf("init_outside_silenced %d\n", (int)initialized(c, in));
    printf("silenced_logged %ld\n", n_logged[fmi2Warning] - before);
    const fmi2String unknown[1] = {"logEverything"};
    printf("unknown_category %d\n", (int)api.set_debug_logging(c, fmi2True, 1, unknown));
    api.free_instance(c);
    return 0;
}

static void print_statuses(fmi2Component c, const char *state) {
    fmi2Status st;
    fmi2Real r;
    fmi2Integer i;
    fmi2Boolean b;
    fmi2String s;
    printf("%s GetStatus %d\n", state, (int)api.get_status(c, fmi2DoStepStatus, &st));
    printf("%s GetRealStatus %d\n", state, (int)api.get_real_status(c, fmi2LastSuccessfulTime, &r));
    printf("%s GetRealStatus_other %d\n", state, (int)api.get_real_status(c, fmi2DoStepStatus, &r));
    printf("%s GetIntegerStatus %d\n", state, (int)api.get_integer_status(c, fmi2DoStepStatus, &i));
    printf("%s GetBooleanStatus %d\n", state, (int)api.get_boolean_status(c, fmi2Terminated, &b));
    printf("%s GetBooleanStatus_other %d\n", state, (int)api.get_boolean_status(c, fmi2PendingStatus, &b));
    printf("%s GetStringStatus %d\n", state, (int)api.get_string_status(c, fmi2PendingStatus, &s));
    printf("%s GetBooleanStatus_null %d\n", state, (int)api.get_boolean_status(c, fmi2Terminated, NULL));
}

/* the status functions in every state of FMI 2.0 co-simulation this FMU can be in */
static int statuses(void) {
    double in[N_IN];
    fmi2Component c = instance("status");
    print_statuses(c, "instantiated");
    if (api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || api.enter_init(c) != fmi2OK) die("setup");
    print_statuses(c, "initialization");
    api.set_real(c, vr_in, N_IN, contact);
    if (api.exit_init(c) > fmi2Warning) die("exitInitializationMode failed");
    print_statuses(c, "stepComplete");
    memcpy(in, contact, sizeof in);
    in[2] = NAN;
    api.set_real(c, vr_in, N_IN, in);
    if (api.do_step(c, 0.0, 0.01, fmi2True) != fmi2Discard) die("a NaN input was not discarded");
    print_statuses(c, "stepFailed");
    if (api.terminate(c) != fmi2OK) die("fmi2Terminate failed in stepFailed");
    print_statuses(c, "terminated");
    api.free_instance(c);
    print_statuses(NULL, "null");
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 3) die("usage: aw_contract_host FMU_DIR loop | silent N | soak N | warnings | status");
    load(argv[1]);
    echo_log = getenv("AW_ECHO_LOG") != NULL;
    int status = 1;
    if (strcmp(argv[2], "loop") == 0) status = loop();
    else if (strcmp(argv[2], "silent") == 0 && argc == 4) status = random_steps(atol(argv[3]), 1);
    else if (strcmp(argv[2], "soak") == 0 && argc == 4) status = random_steps(atol(argv[3]), 0);
    else if (strcmp(argv[2], "warnings") == 0) status = warnings();
    else if (strcmp(argv[2], "status") == 0) status = statuses();
    else die("unknown mode");
    dlclose(api.lib);
    return status;
}
