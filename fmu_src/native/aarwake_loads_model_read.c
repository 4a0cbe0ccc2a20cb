/* aarwake native loads FMU: reading and checking the receiver lattice (.awl, aarwake/fmus/awl.py).
 *
 * See aarwake_loads_model_lattice.h (aw_lattice_load). The offsets, the arrays and the limits come
 * from aarwake_awl_layout.h, generated from the one layout declaration the Python writer packs with;
 * the CRC-32 is zlib's (aarwake_file.c), the file's own field read as zero.
 */
#include "aarwake_loads_model_lattice.h"
#include "aarwake_awl_layout.h"
#include "aarwake_file.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fail(char *err, size_t size, const char *path, const char *problem) {
    snprintf(err, size, "receiver lattice %s: %s (rebuild the FMU with 'python build_fmu.py --native --receiver FILE')",
             path, problem);
    return -1;
}

/* the whole file, malloc'd; NULL with err set */
static unsigned char *read_file(const char *path, size_t *bytes, char *err, size_t err_size) {
    if (aw_is_directory(path)) {
        fail(err, err_size, path, "a directory, not a file");
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fail(err, err_size, path, "cannot open it (no such file, or not readable)");
        return NULL;
    }
    long end = -1;
    if (fseek(f, 0, SEEK_END) == 0) end = ftell(f);
    unsigned char *data = NULL;
    if (end < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fail(err, err_size, path, "cannot read it (not a regular file?)");
    } else if ((data = malloc(end > 0 ? (size_t)end : 1)) == NULL) {
        fail(err, err_size, path, "out of memory");
    } else if (fread(data, 1, (size_t)end, f) != (size_t)end) {
        fail(err, err_size, path, "cannot read it");
        free(data);
        data = NULL;
    }
    fclose(f);
    *bytes = end > 0 ? (size_t)end : 0;
    return data;
}

/* the element count of a layout array for n panels and k points */
#define AW_COUNT(nn, n1, k1, fixed) ((size_t)(nn) * n * n + (size_t)(n1) * n + (size_t)(k1) * k + (size_t)(fixed))

static size_t body_bytes(size_t n, size_t k) {
    size_t total = 0;
#define AW_ADD(name, type, nn, n1, k1, fixed) total += AW_COUNT(nn, n1, k1, fixed) * sizeof(type);
    AW_AWL_ARRAYS(AW_ADD)
#undef AW_ADD
    return total;
}

int aw_lattice_load(const char *path, aw_lattice *lat, char *err, size_t err_size) {
    char why[512];
    size_t got;
    memset(lat, 0, sizeof *lat);
    unsigned char *data = read_file(path, &got, err, err_size);
    if (data == NULL) return -1;
    const unsigned char *h = data;
    if (got < AW_AWL_HEADER_BYTES || memcmp(h, AW_AWL_MAGIC, AW_AWL_MAGIC_BYTES) != 0) {
        free(data);
        return fail(err, err_size, path, "not an aarwake binary lattice (no " AW_AWL_MAGIC " header)");
    }
    if (aw_le_u32(h + AW_AWL_AT_version) != AW_AWL_VERSION || aw_le_u32(h + AW_AWL_AT_byte_order_mark) != AW_AWL_BYTE_ORDER_MARK
        || aw_le_u32(h + AW_AWL_AT_header_bytes) != AW_AWL_HEADER_BYTES) {
        snprintf(why, sizeof why, "format version %u, this FMU reads version %u with byte-order mark 0x%08x",
                 (unsigned)aw_le_u32(h + AW_AWL_AT_version), AW_AWL_VERSION, AW_AWL_BYTE_ORDER_MARK);
        free(data);
        return fail(err, err_size, path, why);
    }
    uint32_t n32 = aw_le_u32(h + AW_AWL_AT_n_panels), k32 = aw_le_u32(h + AW_AWL_AT_n_points);
    uint32_t meta_bytes = aw_le_u32(h + AW_AWL_AT_n_meta_bytes);
    if (n32 < 1 || n32 > AW_AWL_MAX_PANELS || k32 < n32 || k32 > 4 * n32 || meta_bytes > AW_AWL_MAX_META_BYTES) {
        snprintf(why, sizeof why, "%u panels and %u points with %u bytes of meta (1 to %u panels, n to 4 n points, "
                 "at most %u bytes)", (unsigned)n32, (unsigned)k32, (unsigned)meta_bytes, AW_AWL_MAX_PANELS,
                 AW_AWL_MAX_META_BYTES);
        free(data);
        return fail(err, err_size, path, why);
    }
    size_t n = n32, k = k32, body = body_bytes(n, k);
    uint64_t expected = AW_AWL_HEADER_BYTES + (uint64_t)body + meta_bytes;
    if (aw_le_u64(h + AW_AWL_AT_file_bytes) != expected || got != expected) {
        snprintf(why, sizeof why, "%s: the file has %llu bytes, its header says %llu and its %u panels need %llu",
                 got < expected ? "truncated" : "mis-sized", (unsigned long long)got,
                 (unsigned long long)aw_le_u64(h + AW_AWL_AT_file_bytes), (unsigned)n32, (unsigned long long)expected);
        free(data);
        return fail(err, err_size, path, why);
    }
    static const unsigned char zero[4] = {0, 0, 0, 0};
    uint32_t crc = aw_crc32(0, data, AW_AWL_AT_crc32);
    crc = aw_crc32(crc, zero, 4);
    crc = aw_crc32(crc, data + AW_AWL_AT_crc32 + 4, got - AW_AWL_AT_crc32 - 4);
    if (crc != aw_le_u32(h + AW_AWL_AT_crc32)) {
        snprintf(why, sizeof why, "damaged: its CRC-32 is 0x%08x, the header says 0x%08x", (unsigned)crc,
                 (unsigned)aw_le_u32(h + AW_AWL_AT_crc32));
        free(data);
        return fail(err, err_size, path, why);
    }
    lat->n = (int)n;
    lat->k = (int)k;
    lat->S_ref_m2 = aw_le_f64(h + AW_AWL_AT_S_ref_m2);
    lat->b_ref_m = aw_le_f64(h + AW_AWL_AT_b_ref_m);
    lat->c_ref_m = aw_le_f64(h + AW_AWL_AT_c_ref_m);
    lat->mach = aw_le_f64(h + AW_AWL_AT_mach);
    lat->n_plus = (int)aw_le_u32(h + AW_AWL_AT_n_plus);
    lat->m_plus = (int)aw_le_u32(h + AW_AWL_AT_m_plus);
    if (aw_le_u32(h + AW_AWL_AT_n_plus) > n32 || aw_le_u32(h + AW_AWL_AT_m_plus) > 2 * n32) {
        free(data);
        return fail(err, err_size, path, "the symmetric blocks are larger than the lattice");
    }
    if (!(isfinite(lat->S_ref_m2) && lat->S_ref_m2 > 0 && isfinite(lat->b_ref_m) && lat->b_ref_m > 0
          && isfinite(lat->c_ref_m) && lat->c_ref_m > 0 && isfinite(lat->mach) && lat->mach >= 0)) {
        free(data);
        return fail(err, err_size, path, "S_ref, b_ref and c_ref must be positive and finite, the Mach number finite");
    }
    /* one block: the arrays in the file's order (awl.py's lattice_bytes checks that every double array
     * starts 8-byte aligned), then the meta */
    lat->block = malloc(body + meta_bytes + 1);
    if (lat->block == NULL) {
        free(data);
        return fail(err, err_size, path, "out of memory");
    }
    unsigned char *to = lat->block;
    const unsigned char *from = data + AW_AWL_HEADER_BYTES;
    int finite = 1, rows_ok = 1;
#define AW_READ(name, type, nn, n1, k1, fixed)                                                   \
    {                                                                                            \
        size_t count = AW_COUNT(nn, n1, k1, fixed);                                              \
        type *a = (type *)(void *)to;                                                            \
        lat->name = a;                                                                           \
        for (size_t i = 0; i < count; i++, from += sizeof(type)) {                               \
            if (sizeof(type) == 8) {                                                             \
                double v = aw_le_f64(from);                                                      \
                memcpy(&a[i], &v, sizeof v);                                                     \
                finite &= isfinite(v) != 0;                                                      \
            } else {                                                                             \
                uint32_t bits = aw_le_u32(from);                                                 \
                memcpy(&a[i], &bits, sizeof bits);                                               \
            }                                                                                    \
        }                                                                                        \
        to += count * sizeof(type);                                                              \
    }
    AW_AWL_ARRAYS(AW_READ)
#undef AW_READ
    for (size_t i = 0; i < 3 * n; i++) rows_ok &= lat->force_index[i] >= (int32_t)n && lat->force_index[i] < (int32_t)k;
    for (size_t i = 0; i < n; i++) rows_ok &= lat->surface[i] >= -1 && lat->surface[i] <= 2;
    for (size_t i = 0; i < 2 * n; i++) rows_ok &= lat->onset_index[i] >= 0 && lat->onset_index[i] < (int32_t)n;
    for (size_t i = 0; i < 6 * n; i++) rows_ok &= lat->response_index[i] >= 0 && lat->response_index[i] < (int32_t)(3 * n);
    memcpy(to, from, meta_bytes);
    to[meta_bytes] = '\0';
    lat->meta = (char *)to;
    free(data);
    if (!finite || !rows_ok) {
        aw_lattice_free(lat);
        return fail(err, err_size, path, finite ? "a force point's row, a surface code or a transform's index lies "
                                                  "outside its range"
                                                : "the arrays hold non-finite values");
    }
    return 0;
}

void aw_lattice_free(aw_lattice *lat) {
    free(lat->block);
    memset(lat, 0, sizeof *lat);
}

