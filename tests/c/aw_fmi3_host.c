/* A plain C host of the tests (tests/test_native_fmi3.py): the native FMU's FMI 3.0 build through
 * FMI 3.0 alone (dlopen, no Python).
 *
 *     aw_fmi3_host FMU_DIR loop       0.01 s steps to 1 s, the inputs NaN from t = 0.5 s, as an importer
 *                                     that retries a discarded step while terminateSimulation is false
 *                                     (at most 1000 times): prints how it ended
 *     aw_fmi3_host FMU_DIR abuse N    calls in wrong states and with bad arguments (each must answer
 *                                     fmi3Error), then N random steps; prints the unexpected answers
 *     aw_fmi3_host FMU_DIR soak N     N random steps logging their warnings: the resident memory's growth
 */
#define _POSIX_C_SOURCE 200809L
#include "fmi3Functions.h"
#include "aw_host_common.h"

#include <dlfcn.h>
#include <math.h>

static struct {
    void *lib;
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3InstantiateModelExchangeTYPE *instantiate_me;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3EnterInitializationModeTYPE *enter_init;
    fmi3ExitInitializationModeTYPE *exit_init;
    fmi3TerminateTYPE *terminate;
    fmi3ResetTYPE *reset;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetFloat64TYPE *get_float64;
    fmi3GetBooleanTYPE *get_boolean;
    fmi3SetStringTYPE *set_string;
    fmi3GetInt32TYPE *get_int32;
    fmi3DoStepTYPE *do_step;
    fmi3EnterEventModeTYPE *enter_event_mode;
    fmi3GetFMUStateTYPE *get_state;
} api;

static char token[128], resources[4200];
static fmi3ValueReference vr_in[N_IN], vr_u_w, vr_in_table, vr_table, vr_V_tanker;
static long n_logged[5];

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env; (void)category; (void)message;
    if (status <= fmi3Fatal) n_logged[status]++;
}

static void *sym(const char *name) {
    void *f = dlsym(api.lib, name);
    if (f == NULL) die("an FMI 3.0 function is missing from the binary");
    return f;
}

static void load(const char *dir) {
    char path[4300];
    const char *xml = read_model_description(dir);
    xml_attribute(xml, "instantiationToken", token, sizeof token);
    unsigned in[N_IN];
    input_vrs(xml, in);
    for (int k = 0; k < N_IN; k++) vr_in[k] = in[k];
    vr_u_w = find_vr(xml, "u_w");
    vr_in_table = find_vr(xml, "in_table");
    vr_table = find_vr(xml, "table");
    vr_V_tanker = find_vr(xml, "V_tanker");
    snprintf(resources, sizeof resources, "%s/resources/", dir);
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/AARWakeNative.so", dir);
    api.lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (api.lib == NULL) die(dlerror());
    api.instantiate = sym("fmi3InstantiateCoSimulation");
    api.instantiate_me = sym("fmi3InstantiateModelExchange");
    api.free_instance = sym("fmi3FreeInstance");
    api.enter_init = sym("fmi3EnterInitializationMode");
    api.exit_init = sym("fmi3ExitInitializationMode");
    api.terminate = sym("fmi3Terminate");
    api.reset = sym("fmi3Reset");
    api.set_float64 = sym("fmi3SetFloat64");
    api.get_float64 = sym("fmi3GetFloat64");
    api.get_boolean = sym("fmi3GetBoolean");
    api.set_string = sym("fmi3SetString");
    api.get_int32 = sym("fmi3GetInt32");
    api.do_step = sym("fmi3DoStep");
    api.enter_event_mode = sym("fmi3EnterEventMode");
    api.get_state = sym("fmi3GetFMUState");
}

static fmi3Instance instance(const char *name, const char *with_token) {
    return api.instantiate(name, with_token, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL,
                           logger, NULL);
}

static fmi3Status initialized(fmi3Instance c, const double in[N_IN]) {
    if (api.enter_init(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) != fmi3OK) die("fmi3EnterInitializationMode failed");
    if (api.set_float64(c, vr_in, N_IN, in, N_IN) != fmi3OK) die("fmi3SetFloat64 failed");
    return api.exit_init(c);
}

typedef struct { fmi3Boolean event, terminate, early; fmi3Float64 last; } step_out;

static fmi3Status step(fmi3Instance c, double t, double h, step_out *o) {
    return api.do_step(c, t, h, fmi3True, &o->event, &o->terminate, &o->early, &o->last);
}

static int loop(void) {
    fmi3Instance c = instance("loop", token);
    if (c == NULL || initialized(c, contact) > fmi3Warning) die("initialization failed");
    double t = 0.0, h = 0.01, in[N_IN];
    long tries = 0, steps = 0;
    step_out o = {fmi3False, fmi3False, fmi3False, -1.0};
    fmi3Status status = fmi3OK;
    while (t < 1.0 - 1e-9) {
        memcpy(in, contact, sizeof in);
        in[1] = t >= 0.5 - 1e-9 ? NAN : 2.0 * t;
        if (api.set_float64(c, vr_in, N_IN, in, N_IN) > fmi3Warning) break;
        status = step(c, t, h, &o);
        if (status == fmi3Discard && !o.terminate && ++tries < 1000) continue; /* retry while not terminated */
        if (status > fmi3Warning || o.terminate) break;
        t += h;
        steps++;
    }
    printf("loop: %ld steps, %ld retries, last status %d, terminateSimulation %d, earlyReturn %d, "
           "lastSuccessfulTime %.6f, discards logged %ld\n", steps, tries, (int)status, (int)o.terminate,
           (int)o.early, o.last, n_logged[fmi3Discard]);
    printf("terminate %d\n", (int)api.terminate(c));
    api.free_instance(c);
    return 0;
}

#define EXPECT(call, status, what) \
    do { fmi3Status got_ = (call); if (got_ != (status)) { fprintf(stderr, "%s: got status %d\n", what, (int)got_); failures++; } } while (0)

static int abuse(long n) {
    int failures = 0;
    double in[N_IN], out[N_IN];
    fmi3ValueReference bad = 9999;
    fmi3Int32 i32;
    fmi3FMUState state = NULL;
    step_out o;
    if (instance("bad token", "not-the-token") != NULL) { fprintf(stderr, "a wrong token was accepted\n"); failures++; }
    if (api.instantiate_me("me", token, resources, fmi3False, fmi3False, NULL, logger) != NULL)
        { fprintf(stderr, "model exchange was accepted\n"); failures++; }
    fmi3Instance c = instance("abuse", token);
    if (c == NULL) die("fmi3InstantiateCoSimulation failed");
    EXPECT(step(c, 0.0, 0.01, &o), fmi3Error, "doStep before initialization");
    EXPECT(api.get_float64(c, &vr_u_w, 1, out, 1), fmi3Error, "getFloat64 in Instantiated");
    EXPECT(api.exit_init(c), fmi3Error, "exitInitializationMode before enter");
    EXPECT(api.enter_init(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK, "enterInitializationMode");
    EXPECT(api.set_float64(c, &bad, 1, in, 1), fmi3Error, "setFloat64 of an unknown vr");
    EXPECT(api.set_float64(c, vr_in, N_IN, NULL, N_IN), fmi3Error, "setFloat64 with NULL values");
    EXPECT(api.set_float64(c, vr_in, N_IN, contact, N_IN - 1), fmi3Error, "setFloat64 with nValues != nvr");
    EXPECT(api.set_float64(c, &vr_u_w, 1, in, 1), fmi3Error, "setFloat64 of an output");
    EXPECT(api.set_float64(c, &vr_table, 1, in, 1), fmi3Error, "setFloat64 of the String");
    EXPECT(api.get_int32(c, vr_in, 1, &i32, 1), fmi3Error, "getInt32 of a Float64");
    EXPECT(api.get_state(c, &state), fmi3Error, "getFMUState");
    EXPECT(api.enter_event_mode(c), fmi3Error, "enterEventMode");
    EXPECT(api.set_float64(c, vr_in, N_IN, contact, N_IN), fmi3OK, "setFloat64 of the inputs");
    fmi3Status init = api.exit_init(c);
    if (init > fmi3Warning) { fprintf(stderr, "exitInitializationMode: %d\n", (int)init); failures++; }
    EXPECT(api.do_step(c, 0.0, 0.01, fmi3True, NULL, &o.terminate, &o.early, &o.last), fmi3Error, "doStep with NULL");
    EXPECT(api.set_float64(c, &vr_V_tanker, 1, in, 1), fmi3Error, "setFloat64 of a fixed parameter after init");
    const char *table = "x.awt";
    EXPECT(api.set_string(c, &vr_table, 1, &table, 1), fmi3Error, "setString of the table after init");
    for (long i = 0; i < n; i++) {
        random_pose(in);
        api.set_float64(c, vr_in, N_IN, in, N_IN);
        if (step(c, 0.01 * (double)i, 0.01, &o) > fmi3Warning) { fprintf(stderr, "step %ld failed\n", i); failures++; break; }
        fmi3Boolean inside;
        api.get_float64(c, &vr_u_w, 1, out, 1);
        api.get_boolean(c, &vr_in_table, 1, &inside, 1);
        if (!isfinite(out[0])) { fprintf(stderr, "a non-finite output\n"); failures++; break; }
    }
    in[0] = NAN;
    api.set_float64(c, vr_in, N_IN, in, N_IN);
    EXPECT(step(c, 0.01 * (double)n, 0.01, &o), fmi3Discard, "doStep with a NaN input");
    if (!o.terminate || o.last != 0.01 * (double)(n - 1) + 0.01) { fprintf(stderr, "discard without the contract\n"); failures++; }
    EXPECT(step(c, 0.01 * (double)n, 0.01, &o), fmi3Error, "doStep after the discard");
    EXPECT(api.terminate(c), fmi3OK, "terminate");
    EXPECT(api.terminate(c), fmi3Error, "terminate twice");
    EXPECT(api.reset(c), fmi3OK, "reset");
    api.free_instance(c);
    api.free_instance(NULL);
    printf("abuse: %d unexpected answers; logged %ld warnings, %ld discards, %ld errors, %ld fatal\n", failures,
           n_logged[fmi3Warning], n_logged[fmi3Discard], n_logged[fmi3Error], n_logged[fmi3Fatal]);
    return failures || n_logged[fmi3Fatal] ? 1 : 0;
}

static int soak(long n) {
    fmi3Instance c = instance("soak", token);
    if (c == NULL || initialized(c, contact) > fmi3Warning) die("initialization failed");
    double in[N_IN], out;
    long rss_start = 0, warned = 0;
    step_out o;
    for (long i = 0; i < n; i++) {
        if (i == n / 10) rss_start = resident_kb();
        random_pose(in);
        api.set_float64(c, vr_in, N_IN, in, N_IN);
        fmi3Status s = step(c, 1e-3 * (double)i, 1e-3, &o);
        if (s == fmi3Warning) warned++;
        else if (s != fmi3OK) die("a random step was not fmi3OK or fmi3Warning");
        api.get_float64(c, &vr_u_w, 1, &out, 1);
    }
    long rss_end = resident_kb();
    printf("soak: %ld steps, %ld returned fmi3Warning, %ld warnings logged, resident memory %ld kB -> %ld kB "
           "(growth %ld kB)\n", n, warned, n_logged[fmi3Warning], rss_start, rss_end, rss_end - rss_start);
    api.terminate(c);
    api.free_instance(c);
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 3) die("usage: aw_fmi3_host FMU_DIR loop | abuse N | soak N");
    load(argv[1]);
    int status = 1;
    if (strcmp(argv[2], "loop") == 0) status = loop();
    else if (strcmp(argv[2], "abuse") == 0 && argc == 4) status = abuse(atol(argv[3]));
    else if (strcmp(argv[2], "soak") == 0 && argc == 4) status = soak(atol(argv[3]));
    else die("unknown mode");
    dlclose(api.lib);
    return status;
}
