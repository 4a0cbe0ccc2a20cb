/* A host of the native loads model's C functions themselves, no FMI (tests/test_native_loads.py and
 * benchmarks/bench_native_loads.py compile it with the FMU's model sources and generated headers).
 *
 *     aw_loads_harness load LATTICE                 "ok N K" or the reader's refusal (exit 2)
 *     aw_loads_harness table TABLE                  "ok" or the table reader's refusal (exit 2)
 *     aw_loads_harness eval TABLE LATTICE           one state a line on stdin (x y z phi theta psi
 *                                                   p q r V rho), the 15 outputs and in_table out,
 *                                                   the steps in order on one instance (kept cells)
 *     aw_loads_harness instances TABLE L1 L2 COUNT  COUNT instances alternating the two lattices,
 *                                                   stepped in turn along one path: each instance's
 *                                                   outputs must equal a lone instance's (exit 3 if not)
 *     aw_loads_harness bench TABLE LATTICE MODE N   N steps, MODE smooth (a trajectory at 100 Hz
 *                                                   through the refuelling box) or random (random
 *                                                   points in it); prints the median and quartiles
 *                                                   of a step, us, and the loading time, ms (built
 *                                                   with -DAW_LOADS_PHASES=5: also the mean time of each
 *                                                   phase of the step's median, us)
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include "aarwake_loads_model_lattice.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* the refuelling box behind the VC10 (tanker axes, m): a smooth path through it at time s, or a random point */
static void pose(int smooth, double s, double state[9]) {
    if (smooth) {
        state[0] = -44.55 + 3.0 * sin(0.31 * s);
        state[1] = 4.0 * sin(0.23 * s);
        state[2] = 4.0 + 2.0 * sin(0.17 * s + 1.0);
        state[3] = 0.05 * sin(0.5 * s);
        state[4] = 0.03 * sin(0.4 * s);
        state[5] = 0.02 * sin(0.3 * s);
        state[6] = 0.025 * cos(0.5 * s);
        state[7] = 0.012 * cos(0.4 * s);
        state[8] = 0.006 * cos(0.3 * s);
    } else {
        double u[9];
        for (int i = 0; i < 9; i++) u[i] = (double)rand() / RAND_MAX - 0.5;
        state[0] = -44.55 + 20.0 * u[0];
        state[1] = 20.0 * u[1];
        state[2] = 4.0 + 10.0 * u[2];
        for (int i = 3; i < 6; i++) state[i] = 0.2 * u[i];
        for (int i = 6; i < 9; i++) state[i] = 0.1 * u[i];
    }
}

typedef struct {
    aw_lattice lat;
    aw_loads_work work;
} instance;

static int open_instance(instance *in, const char *lattice, const aw_table *t, char *err, size_t size) {
    if (aw_lattice_load(lattice, &in->lat, err, size) != 0) return -1;
    if (aw_loads_work_init(&in->work, &in->lat) != 0 || aw_loads_work_table(&in->work, t) != 0) {
        aw_lattice_free(&in->lat);
        snprintf(err, size, "out of memory");
        return -1;
    }
    return 0;
}

static void close_instance(instance *in) {
    aw_loads_work_free(&in->work);
    aw_lattice_free(&in->lat);
}

static int step(instance *in, const aw_table *t, const double s[9], double V, double rho, double out[15]) {
    return aw_loads_step(&in->lat, t, &in->work, s, s[3], s[4], s[5], s + 6, V, rho, out);
}

int main(int argc, char **argv) {
    char err[2048];
    if (argc == 3 && strcmp(argv[1], "load") == 0) {
        aw_lattice lat;
        if (aw_lattice_load(argv[2], &lat, err, sizeof err) != 0) { printf("%s\n", err); return 2; }
        printf("ok %d %d\n", lat.n, lat.k);
        aw_lattice_free(&lat);
        return 0;
    }
    if (argc == 3 && strcmp(argv[1], "table") == 0) {
        aw_table t;
        if (aw_table_load(argv[2], &t, err, sizeof err) != 0) { printf("%s\n", err); return 2; }
        printf("ok\n");
        aw_table_free(&t);
        return 0;
    }
    if (argc < 4) {
        fprintf(stderr, "usage: aw_loads_harness load LATTICE | table TABLE | eval TABLE LATTICE | "
                        "instances TABLE L1 L2 COUNT | bench TABLE LATTICE smooth|random N\n");
        return 1;
    }
    double t0 = now_s();
    aw_table table;
    if (aw_table_load(argv[2], &table, err, sizeof err) != 0) { fprintf(stderr, "%s\n", err); return 2; }
    double t_table = now_s();
    int rc = 0;
    if (argc == 4 && strcmp(argv[1], "eval") == 0) {
        instance in;
        if (open_instance(&in, argv[3], &table, err, sizeof err) != 0) { fprintf(stderr, "%s\n", err); return 2; }
        double s[11], out[15];
        while (1) {
            int got = 0;
            for (int i = 0; i < 11; i++) got += scanf("%lf", &s[i]) == 1;
            if (got != 11) break;
            int inside = step(&in, &table, s, s[9], s[10], out);
            for (int i = 0; i < 15; i++) printf("%.17g ", out[i]);
            printf("%d\n", inside);
        }
        close_instance(&in);
    } else if (argc == 6 && strcmp(argv[1], "instances") == 0) {
        int count = atoi(argv[5]);
        instance *many = calloc((size_t)count + 2, sizeof *many);
        for (int i = 0; i < count + 2 && rc == 0; i++)
            if (open_instance(&many[i], argv[3 + i % 2], &table, err, sizeof err) != 0) { fprintf(stderr, "%s\n", err); rc = 2; }
        /* the last two are the lone references of each lattice, stepped alone afterwards */
        double s[9], out[15], ref[15];
        for (int k = 0; k < 200 && rc == 0; k++) {
            pose(1, 0.05 * k, s);
            for (int i = 0; i < count; i++) step(&many[i], &table, s, 179.0, 0.9, out);
            for (int r = 0; r < 2; r++) {
                step(&many[count + r], &table, s, 179.0, 0.9, ref);
                for (int i = r; i < count; i += 2) {
                    step(&many[i], &table, s, 179.0, 0.9, out); /* the same state again: the same numbers */
                    if (memcmp(out, ref, sizeof out) != 0) rc = 3;
                }
            }
        }
        for (int i = 0; i < count + 2; i++) close_instance(&many[i]);
        free(many);
        printf(rc == 0 ? "ok\n" : "differ\n");
    } else if (argc == 6 && strcmp(argv[1], "bench") == 0) {
        int smooth = strcmp(argv[4], "smooth") == 0, n = atoi(argv[5]);
        instance in;
        if (open_instance(&in, argv[3], &table, err, sizeof err) != 0) { fprintf(stderr, "%s\n", err); return 2; }
        double t_lattice = now_s();
        double *times = malloc(sizeof(double) * (size_t)n), s[9], out[15], sink = 0.0;
#ifdef AW_LOADS_PHASES
        double *phase_times = malloc(sizeof(double) * (size_t)n * AW_LOADS_PHASES), before[AW_LOADS_PHASES];
#endif
        for (int k = 0; k < n; k++) {
            pose(smooth, 0.01 * k, s);
#ifdef AW_LOADS_PHASES
            memcpy(before, aw_loads_phase_seconds, sizeof before);
#endif
            double a = now_s();
            step(&in, &table, s, 179.0, 0.9, out);
            times[k] = now_s() - a;
            sink += out[0];
#ifdef AW_LOADS_PHASES
            for (int p = 0; p < AW_LOADS_PHASES; p++) phase_times[(size_t)p * n + k] = aw_loads_phase_seconds[p] - before[p];
#endif
        }
        qsort(times, (size_t)n, sizeof *times, compare);
        printf("%s median %.3f us q1 %.3f q3 %.3f table %.2f ms lattice %.2f ms panels %d points %d (%g)\n", argv[4],
               1e6 * times[n / 2], 1e6 * times[n / 4], 1e6 * times[3 * n / 4], 1e3 * (t_table - t0),
               1e3 * (t_lattice - t_table), in.lat.n, in.lat.k, sink == sink ? 0.0 : 1.0);
#ifdef AW_LOADS_PHASES
        printf("phases");
        for (int p = 0; p < AW_LOADS_PHASES; p++) {
            qsort(phase_times + (size_t)p * n, (size_t)n, sizeof *times, compare);
            printf(" %.3f", 1e6 * phase_times[(size_t)p * n + n / 2]);
        }
        printf(" us\n");
        free(phase_times);
#endif
        free(times);
        close_instance(&in);
    } else {
        fprintf(stderr, "unknown command %s\n", argv[1]);
        rc = 1;
    }
    aw_table_free(&table);
    return rc;
}
