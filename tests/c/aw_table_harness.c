/* A test harness for the native FMU's table readers (tests/test_native_npz.py compiles it with the
 * FMU's sources/): no FMI, the reader's functions themselves.
 *
 *     aw_table_harness dump TABLE OUT    load TABLE (.awt or .npz), write every field of the
 *                                        aw_table to OUT (the layout below); exit 2 with the
 *                                        reason on stdout if it is refused
 *     aw_table_harness many              one path a line on stdin -> "OK <FNV-1a of the dump>" or
 *                                        "ERR <reason>", a line each
 *     aw_table_harness inflate SIZE      raw DEFLATE on stdin -> the SIZE bytes it makes on stdout
 *                                        (exit 2 with the reason on stderr if refused)
 *     aw_table_harness peek TABLE        V_ref and span from the table's header or meta alone, or the reason
 *     aw_table_harness crc               stdin -> its CRC-32 in hex
 *     aw_table_harness name FILE MACH CL the table-naming warning of a file name, or nothing
 */
#include "aarwake_model.h"
#include "aarwake_naming.h"
#include "aarwake_npz.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct { unsigned char *data; size_t len, cap; } bytes;

static void put(bytes *b, const void *p, size_t n) {
    if (n == 0) return;
    if (b->len + n > b->cap) {
        b->cap = 2 * (b->len + n);
        b->data = realloc(b->data, b->cap);
        if (b->data == NULL) { fprintf(stderr, "out of memory\n"); exit(3); }
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
}

static void put_i(bytes *b, long long v) { put(b, &v, sizeof v); }
static void put_d(bytes *b, const double *v, size_t n) { put(b, v, sizeof(double) * n); }

/* n[3], value bytes, axes, values, V_ref, span, mach, CL, n_lm, n_f, has_kink, lm_x, lm_points,
 * n_rule, rule, span ratio limit, the reason's length and text: host byte order */
static void dump(const aw_table *t, bytes *b) {
    size_t nodes = (size_t)t->n[0] * t->n[1] * t->n[2];
    for (int k = 0; k < 3; k++) put_i(b, t->n[k]);
    put_i(b, t->values32 ? 4 : 8);
    for (int k = 0; k < 3; k++) put_d(b, t->axis[k], (size_t)t->n[k]);
    if (t->values32) put(b, t->values32, sizeof(float) * nodes * AW_NODE_VALUES);
    else put_d(b, t->values64, nodes * AW_NODE_VALUES);
    put_d(b, &t->V_ref_mps, 1);
    put_d(b, &t->span_m, 1);
    put_d(b, &t->mach, 1);
    put_d(b, &t->CL, 1);
    put_i(b, t->n_lm);
    put_i(b, t->n_f);
    put_i(b, t->has_kink);
    put_d(b, t->lm_x, (size_t)t->n_lm);
    put_d(b, t->lm_points, (size_t)t->n_lm * (4 + (size_t)t->n_f) * 2);
    put_i(b, t->n_rule);
    put_d(b, t->rule, 4 * (size_t)t->n_rule);
    put_d(b, &t->span_ratio_limit, 1);
    size_t n = strlen(t->no_landmarks_reason);
    put_i(b, (long long)n);
    put(b, t->no_landmarks_reason, n);
}

static unsigned char *read_all(FILE *f, size_t *n) {
    bytes b = {NULL, 0, 0};
    unsigned char chunk[65536];
    size_t got;
    while ((got = fread(chunk, 1, sizeof chunk, f)) > 0) put(&b, chunk, got);
    *n = b.len;
    return b.data ? b.data : calloc(1, 1);
}

int main(int argc, char **argv) {
    char err[2048];
    if (argc == 4 && strcmp(argv[1], "dump") == 0) {
        aw_table t;
        if (aw_table_load(argv[2], &t, err, sizeof err) != 0) { printf("%s\n", err); return 2; }
        bytes b = {NULL, 0, 0};
        dump(&t, &b);
        aw_table_free(&t);
        FILE *f = fopen(argv[3], "wb");
        if (f == NULL || fwrite(b.data, 1, b.len, f) != b.len || fclose(f) != 0) return 3;
        free(b.data);
        return 0;
    }
    if (argc == 2 && strcmp(argv[1], "many") == 0) {
        char path[4096];
        while (fgets(path, sizeof path, stdin)) {
            path[strcspn(path, "\n")] = '\0';
            aw_table t;
            if (aw_table_load(path, &t, err, sizeof err) != 0) { printf("ERR %s\n", err); fflush(stdout); continue; }
            bytes b = {NULL, 0, 0};
            dump(&t, &b);
            aw_table_free(&t);
            uint64_t h = 1469598103934665603ull;
            for (size_t i = 0; i < b.len; i++) h = (h ^ b.data[i]) * 1099511628211ull;
            free(b.data);
            printf("OK %016llx\n", (unsigned long long)h);
            fflush(stdout);
        }
        return 0;
    }
    if (argc == 3 && strcmp(argv[1], "inflate") == 0) {
        size_t n, size = (size_t)strtoull(argv[2], NULL, 10), got;
        unsigned char *in = read_all(stdin, &n), *out = malloc(size ? size : 1);
        const char *why;
        int status = aw_inflate(in, n, out, size, 0, &got, &why) != 0 ? 2 : 0;
        if (status) fprintf(stderr, "%s\n", why);
        else fwrite(out, 1, got, stdout);
        free(in);
        free(out);
        return status;
    }
    if (argc == 3 && strcmp(argv[1], "peek") == 0) {
        double V_ref, span;
        if (aw_table_peek(argv[2], &V_ref, &span, err, sizeof err) != 0) { printf("%s\n", err); return 2; }
        printf("%.17g %.17g\n", V_ref, span);
        return 0;
    }
    if (argc == 2 && strcmp(argv[1], "crc") == 0) {
        size_t n;
        unsigned char *in = read_all(stdin, &n);
        printf("%08lx\n", (unsigned long)aw_crc32(in, n));
        free(in);
        return 0;
    }
    if (argc == 5 && strcmp(argv[1], "name") == 0) {
        char text[2048];
        if (aw_name_disagreement(argv[2], strtod(argv[3], NULL), strtod(argv[4], NULL), text, sizeof text))
            printf("%s\n", text);
        return 0;
    }
    fprintf(stderr, "usage: aw_table_harness dump TABLE OUT | many | inflate SIZE | peek TABLE | crc | name FILE MACH CL\n");
    return 1;
}
