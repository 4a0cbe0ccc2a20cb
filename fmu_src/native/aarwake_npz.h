/* aarwake native FMU: reading the .npz wake tables aarwake regenerate writes, with libc and libm only.
 *
 * A .npz is a zip archive (numpy's savez_compressed: DEFLATE entries, zip64 extra fields in the
 * local headers) of .npy files: x, y, z, vel, grad, segments, gamma, meta (a JSON object in a 0-d
 * '<U' array) and, in tables aarwake regenerate writes, the landmark_* record (docs/table_format.md).
 * aw_npz_load reads one into the aw_table that aw_table_load makes of the .awt aarwake export-table
 * writes from the same file, field for field; the region rule and the span-ratio limit are the
 * FMU build's (aarwake/runtime/trust_regions.py, generated into aarwake_native_variables.h), as the
 * .awt carries the same ones. It refuses what aarwake/runtime/table.py refuses, with a message of
 * the same substance ("wake table PATH: problem"). Every size is bounded before anything is
 * allocated and every loop by its input, so a hostile file is refused, never followed.
 */
#ifndef AARWAKE_NPZ_H
#define AARWAKE_NPZ_H

#include "aarwake_model.h"

#include <stddef.h>
#include <stdint.h>

/* aw_table_load for a .npz (a file whose first bytes are "PK"): same contract */
int aw_npz_load(const char *path, aw_table *t, char *err, size_t err_size);

/* aw_table_peek for a .npz: V_ref and span from meta alone (only the meta entry is inflated) */
int aw_npz_peek(const char *path, double *V_ref_mps, double *span_m, char *err, size_t err_size);

/* Raw DEFLATE (RFC 1951) of in[0, in_size) into out[0, out_size).
 * prefix 0: the stream must end (a final block) within the input and make at most out_size bytes;
 * prefix 1: stop with success once out_size bytes are made or the stream ends (the start of an
 * entry, e.g. its header).
 * Returns 0 and the bytes made in *out_len, or -1 with the reason in *why (a static string). */
int aw_inflate(const unsigned char *in, size_t in_size, unsigned char *out, size_t out_size, int prefix,
               size_t *out_len, const char **why);

/* CRC-32 (ISO 3309, as zip and zlib compute it) of data[0, n) */
uint32_t aw_crc32(const unsigned char *data, size_t n);

#endif
