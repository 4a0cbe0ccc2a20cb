/* aarwake native FMUs: what the table and resource readers check of a file before trusting it.
 *
 * aw_crc32 is zlib's CRC-32 (the ISO-HDLC polynomial 0xEDB88320 reflected, initial and final
 * XOR 0xFFFFFFFF: what zip, PNG and Python's zlib.crc32 compute), so that the Python writer
 * (aarwake/fmus/awt.py) needs nothing beyond the standard library to agree with it.
 */
#ifndef AARWAKE_FILE_H
#define AARWAKE_FILE_H

#include <stddef.h>
#include <stdint.h>

/* the CRC-32 of n bytes continuing from crc (0 to start): aw_crc32(aw_crc32(0, a, na), b, nb)
 * is the CRC of a then b, as zlib.crc32(b, zlib.crc32(a)) */
uint32_t aw_crc32(uint32_t crc, const unsigned char *data, size_t n);

/* 1 if path names a directory (which fopen may open on POSIX, reading nothing), else 0 */
int aw_is_directory(const char *path);

#endif
