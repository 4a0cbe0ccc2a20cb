/* aarwake native FMUs: file checks of the readers (aarwake_file.h). */
#define _XOPEN_SOURCE 700 /* POSIX.1-2008: stat */
#include "aarwake_file.h"

#include <sys/stat.h>
#include <sys/types.h>

uint32_t aw_crc32(uint32_t crc, const unsigned char *data, size_t n) {
    /* slicing by 8 (eight bytes a round through eight tables), about 4 times the byte-at-a-time
     * loop: a table of megabytes is checked in milliseconds. The tables are made on the stack per
     * call (8 KiB, 4,000 operations, nothing next to the file) so that nothing here is global
     * mutable state; the bytes are assembled little-endian explicitly, so any host gives zlib's CRC. */
    uint32_t t[8][256];
    for (uint32_t b = 0; b < 256; b++) {
        uint32_t c = b;
        for (int k = 0; k < 8; k++) c = c & 1u ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        t[0][b] = c;
    }
    for (int k = 1; k < 8; k++)
        for (int b = 0; b < 256; b++) t[k][b] = (t[k - 1][b] >> 8) ^ t[0][t[k - 1][b] & 0xFFu];
    crc = ~crc;
    for (; n >= 8; n -= 8, data += 8) {
        uint32_t lo = crc ^ ((uint32_t)data[0] | (uint32_t)data[1] << 8 | (uint32_t)data[2] << 16
                             | (uint32_t)data[3] << 24);
        uint32_t hi = (uint32_t)data[4] | (uint32_t)data[5] << 8 | (uint32_t)data[6] << 16 | (uint32_t)data[7] << 24;
        crc = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24]
              ^ t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
    }
    for (; n > 0; n--, data++) crc = t[0][(crc ^ *data) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

int aw_is_directory(const char *path) {
#ifdef _WIN32
    struct _stat st;
    return _stat(path, &st) == 0 && (st.st_mode & _S_IFDIR) != 0;
#else
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
#endif
}
