/* aarwake native FMU: reading the binary wake table, trilinear interpolation, L_RT and the rates
 * (the landmark distances and the region rule are in aarwake_landmarks.c).
 *
 * See aarwake_model.h. The formulas follow aarwake/runtime/table.py, frames.py and landmarks.py
 * (the same clamp rules, corner order and landmark rules), held to them within the parity rule
 * (4 ulp or 1e-12 of each output's scale), not bit for bit, so no floating-point flag or pragma
 * is needed (docs/native_build.md); the rate signs come from the generated header (single_point.py's
 * _RATE_TERMS), not typed here again.
 */
#include "aarwake_model.h"
#include "aarwake_native_variables.h"
#include "aarwake_awt_layout.h"
#include "aarwake_file.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the file's header: offsets, sizes and limits come from aarwake_awt_layout.h, generated from the
 * one declaration of the layout (aarwake/fmus/awt.py) that the Python writer packs with */
static uint32_t rd_u32(const unsigned char *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t rd_u64(const unsigned char *p) {
    return (uint64_t)rd_u32(p) | ((uint64_t)rd_u32(p + 4) << 32);
}

/* bytes -> IEEE 754 value whatever the host's byte order */
static double rd_f64(const unsigned char *p) {
    uint64_t bits = rd_u64(p);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

uint32_t aw_le_u32(const unsigned char *p) { return rd_u32(p); }
uint64_t aw_le_u64(const unsigned char *p) { return rd_u64(p); }
double aw_le_f64(const unsigned char *p) { return rd_f64(p); }

/* kept as float in memory; widened to double where it is used, exactly, as numpy's float32 -> float64 */
static float rd_float(const unsigned char *p) {
    uint32_t bits = rd_u32(p);
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

typedef struct {
    uint32_t n[3];
    uint32_t value_bytes;
    double V_ref_mps, span_m, mach, CL, span_ratio_limit, rho_kgpm3;
    uint32_t n_lm, n_f, n_rule, n_reason;
    uint64_t file_size;
} aw_header;

static int fail(char *err, size_t size, const char *path, const char *problem) {
    snprintf(err, size, "wake table %s: %s", path, problem);
    return -1;
}

/* Parse and check the header; actual_size is the file's length in bytes. */
static int parse_header(const unsigned char *h, size_t got, uint64_t actual_size, const char *path,
                        aw_header *hd, char *err, size_t size) {
    char why[1024];
    if (got >= 2 && h[0] == 'P' && h[1] == 'K') { /* a zip: the .npz aarwake regenerate writes */
        snprintf(why, sizeof why, "a .npz table (a zip archive), which this FMU does not read: convert it with "
                 "'aarwake export-table %s -o TABLE.awt' and give the .awt, or embed it in an FMU with "
                 "'python build_fmu.py --native --table %s'", path, path);
        return fail(err, size, path, why);
    }
    if (got < AW_AWT_HEADER_BYTES) {
        snprintf(why, sizeof why, "truncated: %lu bytes, shorter than the %u-byte header of an aarwake binary "
                 "table (write one with 'aarwake export-table')", (unsigned long)got, AW_AWT_HEADER_BYTES);
        return fail(err, size, path, why);
    }
    if (memcmp(h, AW_AWT_MAGIC, AW_AWT_MAGIC_BYTES) != 0)
        return fail(err, size, path, "not an aarwake binary table (no " AW_AWT_MAGIC " magic): write one "
                    "from a .npz with 'aarwake export-table TABLE.npz -o TABLE.awt'");
    if (rd_u32(h + AW_AWT_AT_version) != AW_AWT_VERSION) {
        snprintf(why, sizeof why, "format version %u, this FMU reads version %u (re-export the table with this "
                 "aarwake's 'aarwake export-table')", (unsigned)rd_u32(h + AW_AWT_AT_version), AW_AWT_VERSION);
        return fail(err, size, path, why);
    }
    if (rd_u32(h + AW_AWT_AT_byte_order_mark) != AW_AWT_BYTE_ORDER_MARK)
        return fail(err, size, path, "byte-order mark is not 0x01020304 read little-endian: the file was not "
                    "written by 'aarwake export-table'");
    if (rd_u32(h + AW_AWT_AT_header_bytes) != AW_AWT_HEADER_BYTES)
        return fail(err, size, path, "header size field is not the header's size");
    for (int k = 0; k < 3; k++) {
        hd->n[k] = rd_u32(h + (k == 0 ? AW_AWT_AT_nx : k == 1 ? AW_AWT_AT_ny : AW_AWT_AT_nz));
        if (hd->n[k] < 2 || hd->n[k] > AW_AWT_MAX_AXIS_POINTS) {
            snprintf(why, sizeof why, "grid axis '%c' has %u points, must have 2 to %u", "xyz"[k],
                     (unsigned)hd->n[k], AW_AWT_MAX_AXIS_POINTS);
            return fail(err, size, path, why);
        }
    }
    hd->value_bytes = rd_u32(h + AW_AWT_AT_value_bytes);
    if (hd->value_bytes != 4 && hd->value_bytes != 8) {
        snprintf(why, sizeof why, "value size %u bytes, must be 4 (float32) or 8 (float64)", (unsigned)hd->value_bytes);
        return fail(err, size, path, why);
    }
    hd->V_ref_mps = rd_f64(h + AW_AWT_AT_V_ref_mps);
    hd->span_m = rd_f64(h + AW_AWT_AT_span_m);
    if (!(isfinite(hd->V_ref_mps) && hd->V_ref_mps > 0.0)) {
        snprintf(why, sizeof why, "V_ref must be positive and finite, got %g", hd->V_ref_mps);
        return fail(err, size, path, why);
    }
    if (!(isfinite(hd->span_m) && hd->span_m > 0.0)) {
        snprintf(why, sizeof why, "span must be positive and finite, got %g", hd->span_m);
        return fail(err, size, path, why);
    }
    uint64_t nodes = (uint64_t)hd->n[0] * hd->n[1] * hd->n[2];
    if (nodes > AW_AWT_MAX_NODES)
        return fail(err, size, path, "grid has more nodes than the binary table's limit");
    hd->mach = rd_f64(h + AW_AWT_AT_mach);
    hd->CL = rd_f64(h + AW_AWT_AT_CL);
    hd->n_lm = rd_u32(h + AW_AWT_AT_n_landmark_stations);
    hd->n_f = rd_u32(h + AW_AWT_AT_n_sheet_points);
    hd->n_rule = rd_u32(h + AW_AWT_AT_n_rule_planes);
    hd->n_reason = rd_u32(h + AW_AWT_AT_n_reason_bytes);
    hd->span_ratio_limit = rd_f64(h + AW_AWT_AT_span_ratio_limit);
    hd->rho_kgpm3 = rd_f64(h + AW_AWT_AT_rho_kgpm3);
    if (hd->n_lm != 0 && (hd->n_lm < 2 || hd->n_lm > AW_AWT_MAX_AXIS_POINTS || hd->n_f < 3 || hd->n_f > AW_AWT_MAX_AXIS_POINTS)) {
        snprintf(why, sizeof why, "landmark record of %u stations and %u sheet points, must be 2 to %u and 3 to %u",
                 (unsigned)hd->n_lm, (unsigned)hd->n_f, AW_AWT_MAX_AXIS_POINTS, AW_AWT_MAX_AXIS_POINTS);
        return fail(err, size, path, why);
    }
    if (hd->n_rule < 1 || hd->n_rule > AW_AWT_MAX_RULE_PLANES || hd->n_reason > AW_AWT_MAX_REASON_BYTES) {
        snprintf(why, sizeof why, "region rule of %u planes (must be 1 to %u) or a reason of %u bytes (at most %u)",
                 (unsigned)hd->n_rule, AW_AWT_MAX_RULE_PLANES, (unsigned)hd->n_reason, AW_AWT_MAX_REASON_BYTES);
        return fail(err, size, path, why);
    }
    if (!(isfinite(hd->span_ratio_limit) && hd->span_ratio_limit > 0.0)) {
        snprintf(why, sizeof why, "span ratio limit must be positive and finite, got %g", hd->span_ratio_limit);
        return fail(err, size, path, why);
    }
    uint64_t lm_values = hd->n_lm ? (uint64_t)hd->n_lm * (1 + 2 * (4 + (uint64_t)hd->n_f)) : 0;
    uint64_t expected = AW_AWT_HEADER_BYTES + 8ull * (hd->n[0] + hd->n[1] + hd->n[2]) + nodes * AW_NODE_VALUES * hd->value_bytes
                        + 8ull * (lm_values + 4ull * hd->n_rule) + hd->n_reason;
    hd->file_size = rd_u64(h + AW_AWT_AT_file_bytes);
    if (hd->file_size != expected) {
        snprintf(why, sizeof why, "header says %llu bytes, its grid %u x %u x %u needs %llu (mis-shaped)",
                 (unsigned long long)hd->file_size, (unsigned)hd->n[0], (unsigned)hd->n[1], (unsigned)hd->n[2],
                 (unsigned long long)expected);
        return fail(err, size, path, why);
    }
    if (actual_size != expected) {
        snprintf(why, sizeof why, "%s: the file has %llu bytes, its header and grid %u x %u x %u need %llu",
                 actual_size < expected ? "truncated" : "trailing bytes", (unsigned long long)actual_size,
                 (unsigned)hd->n[0], (unsigned)hd->n[1], (unsigned)hd->n[2], (unsigned long long)expected);
        return fail(err, size, path, why);
    }
    return 0;
}

static FILE *open_table(const char *path, uint64_t *file_size, char *err, size_t size) {
    if (aw_is_directory(path)) {
        fail(err, size, path, "is a directory, not a table file: give the path of an .awt file");
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fail(err, size, path, "cannot open it (no such file, or not readable)");
        return NULL;
    }
    long end = -1;
    if (fseek(f, 0, SEEK_END) == 0) end = ftell(f);
    if (end < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        fail(err, size, path, "cannot read it (not a regular file?)");
        return NULL;
    }
    *file_size = (uint64_t)end;
    return f;
}

int aw_table_peek(const char *path, double *V_ref_mps, double *span_m, char *err, size_t err_size) {
    uint64_t file_size;
    unsigned char h[AW_AWT_HEADER_BYTES];
    aw_header hd;
    FILE *f = open_table(path, &file_size, err, err_size);
    if (f == NULL) return -1;
    size_t got = fread(h, 1, sizeof h, f);
    fclose(f);
    if (parse_header(h, got, file_size, path, &hd, err, err_size) != 0) return -1;
    *V_ref_mps = hd.V_ref_mps;
    *span_m = hd.span_m;
    return 0;
}

void aw_table_free(aw_table *t) {
    if (t == NULL) return;
    for (int k = 0; k < 3; k++) free(t->axis[k]);
    free(t->values32);
    free(t->values64);
    free(t->vel32);
    free(t->vel64);
    free(t->lm_x);
    free(t->lm_points);
    free(t->lm_boxes);
    free(t->lm_group_boxes);
    free(t->rule);
    free(t->no_landmarks_reason);
    memset(t, 0, sizeof *t);
}

/* what is wrong with a grid axis of n values by table.py's rule, checked in its order (every value
 * finite, then strictly increasing), as the words after "grid axis 'x' "; NULL when it is sound */
static const char *axis_problem(const double *axis, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(axis[i])) return "has non-finite values";
    for (int i = 1; i < n; i++)
        if (!(axis[i] > axis[i - 1])) return "is not strictly increasing";
    return NULL;
}

int aw_table_load(const char *path, aw_table *t, char *err, size_t err_size) {
    uint64_t file_size;
    unsigned char h[AW_AWT_HEADER_BYTES];
    aw_header hd;
    char why[1024];
    unsigned char *raw = NULL;
    memset(t, 0, sizeof *t);
    FILE *f = open_table(path, &file_size, err, err_size);
    if (f == NULL) return -1;
    size_t got = fread(h, 1, sizeof h, f);
    if (parse_header(h, got, file_size, path, &hd, err, err_size) != 0) goto failed;
    size_t body = (size_t)(hd.file_size - AW_AWT_HEADER_BYTES);
    size_t nodes = (size_t)hd.n[0] * hd.n[1] * hd.n[2];
    raw = malloc(body);
    for (int k = 0; k < 3; k++) t->axis[k] = malloc(sizeof(double) * hd.n[k]);
    if (hd.value_bytes == 4) {
        t->values32 = malloc(sizeof(float) * nodes * AW_NODE_VALUES);
        t->vel32 = malloc(sizeof(float) * nodes * 3);
    } else {
        t->values64 = malloc(sizeof(double) * nodes * AW_NODE_VALUES);
        t->vel64 = malloc(sizeof(double) * nodes * 3);
    }
    size_t n_points = (size_t)hd.n_lm * (4 + (size_t)hd.n_f);
    if (hd.n_lm) {
        t->lm_x = malloc(sizeof(double) * hd.n_lm);
        t->lm_points = malloc(sizeof(double) * 2 * n_points);
    }
    t->rule = malloc(sizeof(double) * 4 * hd.n_rule);
    t->no_landmarks_reason = malloc((size_t)hd.n_reason + 1);
    if (raw == NULL || t->axis[0] == NULL || t->axis[1] == NULL || t->axis[2] == NULL
        || (t->values32 == NULL && t->values64 == NULL) || (t->vel32 == NULL && t->vel64 == NULL) || (hd.n_lm && (t->lm_x == NULL || t->lm_points == NULL))
        || t->rule == NULL || t->no_landmarks_reason == NULL) {
        fail(err, err_size, path, "out of memory for its grid");
        goto failed;
    }
    if (fread(raw, 1, body, f) != body) {
        fail(err, err_size, path, "read error (the file changed or shrank while being read)");
        goto failed;
    }
    /* the CRC-32 of the whole file with its checksum field zero (aarwake/fmus/awt.py) */
    unsigned char h0[AW_AWT_HEADER_BYTES];
    memcpy(h0, h, sizeof h0);
    memset(h0 + AW_AWT_AT_checksum, 0, 4);
    uint32_t crc = aw_crc32(aw_crc32(0, h0, sizeof h0), raw, body), stated = rd_u32(h + AW_AWT_AT_checksum);
    if (crc != stated) {
        snprintf(why, sizeof why, "checksum mismatch: its contents' CRC-32 is 0x%08lx, its header says 0x%08lx, so "
                 "the file is damaged (a bad copy or disk): copy it again or write it anew with 'aarwake "
                 "export-table'", (unsigned long)crc, (unsigned long)stated);
        fail(err, err_size, path, why);
        goto failed;
    }
    const unsigned char *p = raw;
    for (int k = 0; k < 3; k++) {
        t->n[k] = (int)hd.n[k];
        for (uint32_t i = 0; i < hd.n[k]; i++, p += 8) t->axis[k][i] = rd_f64(p);
        const char *problem = axis_problem(t->axis[k], t->n[k]);
        if (problem != NULL) {
            snprintf(why, sizeof why, "grid axis '%c' %s", "xyz"[k], problem);
            fail(err, err_size, path, why);
            goto failed;
        }
    }
    /* the file holds vel (nodes x 3) then grad (nodes x 9); memory holds 12 per node, as the
     * Python runtime's _values, so one gather serves both */
    const unsigned char *vel = p, *grad = p + (size_t)nodes * 3 * hd.value_bytes;
    /* one loop per precision, so that no branch sits among the 12 x nodes values; a value that
     * is not finite is counted and reported after the loop */
    size_t bad_vel = 0, bad_grad = 0;
#define AW_FILL(dst, rd, size)                                                              \
    for (size_t node = 0; node < nodes; node++) {                                           \
        for (int c = 0; c < 3; c++) {                                                       \
            dst[node * AW_NODE_VALUES + c] = rd(vel + (node * 3 + c) * size);               \
            bad_vel += !isfinite(dst[node * AW_NODE_VALUES + c]);                           \
        }                                                                                   \
        for (int c = 0; c < 9; c++) {                                                       \
            dst[node * AW_NODE_VALUES + 3 + c] = rd(grad + (node * 9 + c) * size);          \
            bad_grad += !isfinite(dst[node * AW_NODE_VALUES + 3 + c]);                      \
        }                                                                                   \
    }
    if (t->values32) {
        AW_FILL(t->values32, rd_float, 4)
        for (size_t i = 0; i < 3 * nodes; i++) t->vel32[i] = t->values32[i / 3 * AW_NODE_VALUES + i % 3];
    } else {
        AW_FILL(t->values64, rd_f64, 8)
        for (size_t i = 0; i < 3 * nodes; i++) t->vel64[i] = t->values64[i / 3 * AW_NODE_VALUES + i % 3];
    }
#undef AW_FILL
    if (bad_vel || bad_grad) {
        fail(err, err_size, path, bad_vel ? "'vel' has non-finite values" : "'grad' has non-finite values");
        goto failed;
    }
    /* the landmark record (x, tip, kink, sheet, each C order), then the rule, then the reason */
    p = grad + (size_t)nodes * 9 * hd.value_bytes;
    if (hd.n_lm) {
        size_t n = hd.n_lm, nf = hd.n_f;
        const unsigned char *tip = p + 8 * n, *kink = tip + 8 * n * 4, *sheet = kink + 8 * n * 4;
        int finite = 1, increasing = 1;
        for (size_t k = 0; k < n; k++) {
            t->lm_x[k] = rd_f64(p + 8 * k);
            finite &= isfinite(t->lm_x[k]) != 0;
            if (k > 0 && !(t->lm_x[k] > t->lm_x[k - 1])) increasing = 0;
            double *row = t->lm_points + 2 * (4 + nf) * k;
            for (int c = 0; c < 4; c++) {
                row[c] = rd_f64(tip + 8 * (4 * k + c));
                row[4 + c] = rd_f64(kink + 8 * (4 * k + c));
                finite &= isfinite(row[c]) != 0;
            }
            for (size_t c = 0; c < 2 * nf; c++) {
                row[8 + c] = rd_f64(sheet + 8 * (2 * nf * k + c));
                finite &= isfinite(row[8 + c]) != 0;
            }
        }
        if (!finite || !increasing) {
            fail(err, err_size, path, "the landmark record has non-finite tip or sheet points or stations that do not "
                 "increase (re-export the table with 'aarwake export-table')");
            goto failed;
        }
        t->n_lm = (int)hd.n_lm;
        t->n_f = (int)hd.n_f;
        if (aw_landmarks_prepare(t) != 0) {
            fail(err, err_size, path, "out of memory for its landmark record");
            goto failed;
        }
        p = sheet + 8 * n * nf * 2;
    }
    int rule_ok = 1;
    for (uint32_t k = 0; k < 4 * hd.n_rule; k++) {
        t->rule[k] = rd_f64(p + 8 * k);
        rule_ok &= isfinite(t->rule[k]) != 0;
        if (k > 0 && k < hd.n_rule && !(t->rule[k] > t->rule[k - 1])) rule_ok = 0;
    }
    if (!rule_ok) {
        fail(err, err_size, path, "the region rule's planes are not finite and increasing");
        goto failed;
    }
    p += 8 * 4 * (size_t)hd.n_rule;
    memcpy(t->no_landmarks_reason, p, hd.n_reason);
    t->no_landmarks_reason[hd.n_reason] = '\0';
    t->n_lm = (int)hd.n_lm;
    t->n_f = (int)hd.n_f;
    t->n_rule = (int)hd.n_rule;
    t->span_ratio_limit = hd.span_ratio_limit;
    /* a file written before the field was added has zero padding there: no density stated */
    t->rho_kgpm3 = isfinite(hd.rho_kgpm3) && hd.rho_kgpm3 > 0.0 ? hd.rho_kgpm3 : NAN;
    t->mach = hd.mach;
    t->CL = hd.CL;
    t->V_ref_mps = hd.V_ref_mps;
    t->span_m = hd.span_m;
    free(raw);
    fclose(f);
    return 0;
failed:
    free(raw);
    fclose(f);
    aw_table_free(t);
    return -1;
}

/* table.py's _cell: the cell [a[i], a[i+1]] holding q clamped to the axis, and the fraction in it */
static int cell(const double *a, int n, double q, int *hint, double *t) {
    int last = n - 2;
    if (q <= a[0]) { *t = 0.0; return 0; }
    if (q >= a[n - 1]) { *t = 1.0; return last; }
    int i = *hint;
    /* the hint's neighbours next (a receiver's next lattice point, or the CG a step on, is mostly
     * in the same cell or the next one), then the whole search */
    if (i >= 0 && i <= last && !(a[i] <= q && q < a[i + 1])) {
        if (i > 0 && a[i - 1] <= q && q < a[i]) i--;
        else if (i < last && a[i + 1] <= q && q < a[i + 2]) i++;
        *hint = i;
    }
    if (!(i >= 0 && i <= last && a[i] <= q && q < a[i + 1])) {
        /* bisect_right - 1: the largest i with a[i] <= q (a[0] <= q < a[n-1] here), kept in
         * [i, i + len); the same halving whichever way each test goes, so a compiler can make it
         * branch-free (the tests of a random point mispredict half the time) */
        int len = n - 1;
        i = 0;
        while (len > 1) {
            int half = len / 2;
            i = a[i + half] <= q ? i + half : i;
            len -= half;
        }
        *hint = i;
    }
    double lo_q = a[i];
    *t = (q - lo_q) / (a[i + 1] - lo_q);
    return i;
}

int aw_axis_cell(const double *a, int n, double q, int *hint, double *t) { return cell(a, n, q, hint, t); }

void aw_dcm(double phi, double theta, double psi, double L[3][3]) {
    /* frames.py's _dcm_rows: the note's eq. (3) */
    double cf = cos(phi), sf = sin(phi), ct = cos(theta), st = sin(theta), cp = cos(psi), sp = sin(psi);
    L[0][0] = ct * cp, L[0][1] = ct * sp, L[0][2] = -st;
    L[1][0] = sf * st * cp - cf * sp, L[1][1] = sf * st * sp + cf * cp, L[1][2] = sf * ct;
    L[2][0] = cf * st * cp + sf * sp, L[2][1] = cf * st * sp - sf * cp, L[2][2] = cf * ct;
}

static const struct { int i, j; double sign; } rate_terms[5] = AW_RATE_TERMS;

int aw_single_point(const aw_table *t, aw_hint *hint, double x, double y, double z,
                    double phi, double theta, double psi, double V_mps,
                    double out[AW_POINT_REAL_OUTPUTS]) {
    const double *ax = t->axis[0], *ay = t->axis[1], *az = t->axis[2];
    int inside = ax[0] <= x && x <= ax[t->n[0] - 1] && ay[0] <= y && y <= ay[t->n[1] - 1]
                 && az[0] <= z && z <= az[t->n[2] - 1];
    double tx, ty, tz;
    int ix = cell(ax, t->n[0], x, &hint->cell[0], &tx);
    int iy = cell(ay, t->n[1], y, &hint->cell[1], &ty);
    int iz = cell(az, t->n[2], z, &hint->cell[2], &tz);
    /* the 8 corners: 4 pairs of nodes adjacent in z, each pair 2 x 12 values, the pairs far
     * apart in the table (megabytes): at random points they are not in the cache */
    size_t at[4];
    for (int d = 0; d < 4; d++)
        at[d] = (((size_t)(ix + (d >> 1)) * t->n[1] + (size_t)(iy + (d & 1))) * t->n[2] + (size_t)iz) * AW_NODE_VALUES;
#if defined(__GNUC__) || defined(__clang__)
    /* so ask for them now: their loads overlap the trigonometry below instead of following it
     * (a hint only; the arithmetic is the same without it) */
    for (int d = 0; d < 4; d++) {
        const char *first = t->values32 ? (const char *)(t->values32 + at[d]) : (const char *)(t->values64 + at[d]);
        size_t bytes = 2 * AW_NODE_VALUES * (t->values32 ? sizeof(float) : sizeof(double));
        for (size_t o = 0; o < bytes; o += 64) __builtin_prefetch(first + o);
        __builtin_prefetch(first + bytes - 1);
    }
#endif

    double L[3][3];
    aw_dcm(phi, theta, psi, L);

    /* table.py's _corner_weights, same association of the products; corner order z fastest,
     * then y, then x (_CORNERS) */
    double sx = 1.0 - tx, sy = 1.0 - ty, sz = 1.0 - tz;
    double sxy = V_mps * sx * sy, sxty = V_mps * sx * ty, txsy = V_mps * tx * sy, txty = V_mps * tx * ty;
    const double w[8] = {sxy * sz, sxy * tz, sxty * sz, sxty * tz, txsy * sz, txsy * tz, txty * sz, txty * tz};
    double v[AW_NODE_VALUES] = {0};
    for (int k = 0; k < 8; k++) {
        size_t node_at = at[k >> 1] + (size_t)(k & 1) * AW_NODE_VALUES;
        if (t->values32) {
            const float *node = t->values32 + node_at;
            for (int c = 0; c < AW_NODE_VALUES; c++) v[c] += w[k] * (double)node[c];
        } else {
            const double *node = t->values64 + node_at;
            for (int c = 0; c < AW_NODE_VALUES; c++) v[c] += w[k] * node[c];
        }
    }

    const double *g = v + 3;
    double H[3][3], G[3][3];
    /* frames.py's _rotate_gradient: H = G_T L^T, then G_R = L H */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            H[i][j] = g[3 * i + 0] * L[j][0] + g[3 * i + 1] * L[j][1] + g[3 * i + 2] * L[j][2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            G[i][j] = L[i][0] * H[0][j] + L[i][1] * H[1][j] + L[i][2] * H[2][j];
    for (int i = 0; i < 3; i++) out[i] = L[i][0] * v[0] + L[i][1] * v[1] + L[i][2] * v[2];
    for (int r = 0; r < 5; r++) out[3 + r] = rate_terms[r].sign * G[rate_terms[r].i][rate_terms[r].j];
    for (int i = 0; i < 3; i++) out[8 + i] = v[i];
    return inside;
}
