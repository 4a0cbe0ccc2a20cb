/* aarwake native FMUs: file checks of the readers (aarwake_file.h). */
#define _XOPEN_SOURCE 700 /* POSIX.1-2008: stat */
#include "aarwake_file.h"

#include <sys/stat.h>
#include <sys/types.h>

uint32_t aw_crc32(uint32_t crc, const unsigned char *data, size_t n) {
    /* the byte table, made on the stack per call (256 entries, negligible next to a table of
     * megabytes) so that nothing here is global mutable state */
    uint32_t table[256];
    for (uint32_t b = 0; b < 256; b++) {
        uint32_t c = b;
        for (int k = 0; k < 8; k++) c = c & 1u ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[b] = c;
    }
    crc = ~crc;
    for (size_t i = 0; i < n; i++) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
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
