/* aarwake native FMU: the .npz reader (zip directory, DEFLATE, CRC-32, .npy headers, the JSON meta).
 *
 * See aarwake_npz.h. The Python reader it mirrors is aarwake/runtime/table.py on top of numpy's
 * np.load and Python's zipfile and json; where those accept more than a writer of this project
 * ever makes (bzip2 entries, big-endian or integer arrays, Fortran order, bytes after an array),
 * this reader refuses with the fix, 'aarwake export-table', which reads all of it.
 */
#include "aarwake_npz.h"
#include "aarwake_native_variables.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the .awt reader's limits (aarwake_model.c), so that both forms bound a table alike */
#define NPZ_MAX_AXIS_POINTS 100000u
#define NPZ_MAX_NODES 100000000ull
/* a meta record is a few kB; far more is no table's (and would be allocated before it is read) */
#define NPZ_MAX_META_BYTES (64u << 20)
/* numpy's _MAX_HEADER_SIZE: a longer .npy header is refused by np.load too */
#define NPY_MAX_HEADER_CHARS 10000u
#define NPY_PREFIX_BYTES (12u + NPY_MAX_HEADER_CHARS)
#define NPY_MAX_DIMS 32
/* the most a DEFLATE stream can make of one input byte (a 258-byte match per 2 bits, RFC 1951) */
#define DEFLATE_MAX_RATIO 1032u
/* Python's zipfile refuses an entry needing a newer version (MAX_EXTRACT_VERSION) */
#define ZIP_MAX_EXTRACT_VERSION 63u
/* Python 3.11's json refuses an integer of more digits (int max_str_digits) */
#define JSON_MAX_INT_DIGITS 4300u
/* json nests by recursion: Python stops near its recursion limit of 1000 */
#define JSON_MAX_DEPTH 900

/* ================================================================== CRC-32 */
/* eight bytes a step ("slicing by 8"): table[k][b] is the CRC of byte b followed by k zero bytes;
 * the tables are made per call (8 kB, microseconds) so that nothing is shared between threads */
uint32_t aw_crc32(const unsigned char *data, size_t n) {
    uint32_t (*table)[256] = malloc(8 * sizeof *table);
    uint32_t crc = 0xFFFFFFFFu;
    size_t i = 0;
    if (table != NULL) {
        for (uint32_t b = 0; b < 256; b++) {
            uint32_t c = b;
            for (int k = 0; k < 8; k++) c = c & 1u ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            table[0][b] = c;
        }
        for (uint32_t b = 0; b < 256; b++)
            for (int k = 1; k < 8; k++) table[k][b] = table[0][table[k - 1][b] & 0xFFu] ^ (table[k - 1][b] >> 8);
        for (; i + 8 <= n; i += 8) {
            const unsigned char *p = data + i;
            uint32_t lo = crc ^ ((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24);
            crc = table[7][lo & 0xFFu] ^ table[6][lo >> 8 & 0xFFu] ^ table[5][lo >> 16 & 0xFFu] ^ table[4][lo >> 24]
                  ^ table[3][p[4]] ^ table[2][p[5]] ^ table[1][p[6]] ^ table[0][p[7]];
        }
        for (; i < n; i++) crc = table[0][(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
        free(table);
        return crc ^ 0xFFFFFFFFu;
    }
    for (; i < n; i++) { /* no memory for the tables: bit by bit */
        crc ^= data[i];
        for (int k = 0; k < 8; k++) crc = crc & 1u ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
    }
    return crc ^ 0xFFFFFFFFu;
}

/* ================================================================== DEFLATE (RFC 1951) */
#define HUFF_MAX_BITS 15
#define HUFF_FAST_BITS 10

/* a canonical Huffman code: count[len] codes of each length, symbol[] in canonical order, and a
 * table of the codes up to HUFF_FAST_BITS long indexed by the next bits of the stream (entry
 * symbol << 4 | length; 0 sends the decoder to the canonical walk, for longer codes and non-codes) */
typedef struct {
    short count[HUFF_MAX_BITS + 1];
    short symbol[288];
    uint16_t fast[1u << HUFF_FAST_BITS];
} huffman;

typedef struct {
    const unsigned char *in;
    size_t in_size, pos; /* pos: the next input byte not yet in bits */
    uint64_t bits;       /* the stream's next bits, first bit lowest */
    int nbits;
    size_t pad;          /* zero bytes put into bits past the input's end */
    unsigned char *out;
    size_t out_size, out_len;
    int prefix;
    huffman lencode, distcode, lencode_fixed, distcode_fixed;
    unsigned char lengths[320];
} inflater;

static void refill(inflater *s) {
    while (s->nbits <= 56) {
        uint64_t byte = 0;
        if (s->pos < s->in_size) byte = s->in[s->pos++];
        else s->pad++;
        s->bits |= byte << s->nbits;
        s->nbits += 8;
    }
}

/* the stream read past its input's end: bits of the padding were used */
static int overrun(const inflater *s) { return (size_t)s->nbits < 8 * s->pad; }

static unsigned take(inflater *s, int n) { /* n <= 16 bits, refilled before */
    unsigned v = (unsigned)(s->bits & ((1ull << n) - 1));
    s->bits >>= n;
    s->nbits -= n;
    return v;
}

static unsigned reverse_bits(unsigned code, int len) {
    unsigned r = 0;
    for (int i = 0; i < len; i++, code >>= 1) r = (r << 1) | (code & 1u);
    return r;
}

/* Build h from n code lengths: 0 complete, > 0 incomplete (codes left unused), < 0 over-subscribed. */
static int build(huffman *h, const unsigned char *length, int n) {
    short offs[HUFF_MAX_BITS + 1];
    memset(h->count, 0, sizeof h->count);
    memset(h->fast, 0, sizeof h->fast);
    for (int s = 0; s < n; s++) h->count[length[s]]++;
    if (h->count[0] == n) return 0; /* no codes: nothing decodes (zlib allows it for the distances) */
    int left = 1;
    for (int len = 1; len <= HUFF_MAX_BITS; len++) {
        left <<= 1;
        left -= h->count[len];
        if (left < 0) return left;
    }
    offs[1] = 0;
    for (int len = 1; len < HUFF_MAX_BITS; len++) offs[len + 1] = (short)(offs[len] + h->count[len]);
    for (int s = 0; s < n; s++)
        if (length[s] != 0) h->symbol[offs[length[s]]++] = (short)s;
    unsigned code = 0;
    int k = 0;
    for (int len = 1; len <= HUFF_FAST_BITS; len++, code <<= 1) {
        for (int i = 0; i < h->count[len]; i++, k++, code++) {
            uint16_t entry = (uint16_t)((unsigned)h->symbol[k] << 4 | (unsigned)len);
            for (unsigned at = reverse_bits(code, len); at < (1u << HUFF_FAST_BITS); at += 1u << len) h->fast[at] = entry;
        }
    }
    return left;
}

/* the next symbol of code h (the stream refilled before), or -1 if the bits are no code of h */
static int decode(inflater *s, const huffman *h) {
    unsigned entry = h->fast[s->bits & ((1u << HUFF_FAST_BITS) - 1)];
    if (entry) {
        take(s, (int)(entry & 15u));
        return (int)(entry >> 4);
    }
    int code = 0, first = 0, index = 0;
    uint64_t b = s->bits;
    for (int len = 1; len <= HUFF_MAX_BITS; len++) {
        code |= (int)(b & 1u);
        b >>= 1;
        int count = h->count[len];
        if (code - count < first) {
            take(s, len);
            return h->symbol[index + (code - first)];
        }
        index += count;
        first += count;
        first <<= 1;
        code <<= 1;
    }
    return -1;
}

enum { INFLATE_MORE = 0, INFLATE_FULL = 1, INFLATE_ERROR = -1 };

/* room for n more bytes; INFLATE_FULL once a prefix is complete */
static int room(inflater *s, size_t n, const char **why) {
    if (n <= s->out_size - s->out_len) return INFLATE_MORE;
    if (s->prefix) return INFLATE_FULL;
    *why = "the entry inflates to more bytes than the zip directory declares";
    return INFLATE_ERROR;
}

static const short len_base[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                   31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
static const short len_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
static const int dist_base[30] = {1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,    65,    97,    129,
                                  193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
static const short dist_extra[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6,
                                     6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

/* one block's literals and matches, up to its end-of-block code */
static int codes(inflater *s, const huffman *lencode, const huffman *distcode, const char **why) {
    for (;;) {
        refill(s);
        int sym = decode(s, lencode);
        if (sym < 0) { *why = "invalid literal/length code"; return INFLATE_ERROR; }
        if (sym < 256) {
            if (overrun(s)) break;
            int r = room(s, 1, why);
            if (r != INFLATE_MORE) return r;
            s->out[s->out_len++] = (unsigned char)sym;
            continue;
        }
        if (sym == 256) return overrun(s) ? (*why = "truncated DEFLATE data", INFLATE_ERROR) : INFLATE_MORE;
        sym -= 257;
        if (sym >= 29) { *why = "invalid literal/length code"; return INFLATE_ERROR; }
        size_t len = (size_t)len_base[sym] + take(s, len_extra[sym]);
        int dsym = decode(s, distcode);
        if (dsym < 0 || dsym >= 30) { *why = "invalid distance code"; return INFLATE_ERROR; }
        size_t dist = (size_t)dist_base[dsym] + take(s, dist_extra[dsym]);
        if (overrun(s)) break;
        if (dist > s->out_len) { *why = "invalid distance, too far back"; return INFLATE_ERROR; }
        int r = room(s, len, why);
        if (r == INFLATE_ERROR) return r;
        if (r == INFLATE_FULL) len = s->out_size - s->out_len;
        unsigned char *to = s->out + s->out_len, *from = to - dist;
        for (size_t i = 0; i < len; i++) to[i] = from[i]; /* byte by byte: a match may overlap itself */
        s->out_len += len;
        if (r == INFLATE_FULL) return r;
    }
    *why = "truncated DEFLATE data";
    return INFLATE_ERROR;
}

static int stored(inflater *s, const char **why) {
    take(s, s->nbits & 7); /* to the byte boundary */
    unsigned len = take(s, 16), nlen = take(s, 16);
    if (overrun(s)) { *why = "truncated DEFLATE data"; return INFLATE_ERROR; }
    if (len != (~nlen & 0xFFFFu)) { *why = "invalid stored block lengths"; return INFLATE_ERROR; }
    /* give back the whole bytes still in the bit buffer: the block's bytes are read from the input */
    s->pos -= (size_t)s->nbits / 8 - s->pad;
    s->bits = 0;
    s->nbits = 0;
    s->pad = 0;
    if (len > s->in_size - s->pos) { *why = "truncated DEFLATE data"; return INFLATE_ERROR; }
    size_t n = len;
    int r = room(s, n, why);
    if (r == INFLATE_ERROR) return r;
    if (r == INFLATE_FULL) n = s->out_size - s->out_len;
    memcpy(s->out + s->out_len, s->in + s->pos, n);
    s->out_len += n;
    s->pos += len;
    return r;
}

static int dynamic(inflater *s, const char **why) {
    static const unsigned char order[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
    refill(s);
    int nlen = (int)take(s, 5) + 257, ndist = (int)take(s, 5) + 1, ncode = (int)take(s, 4) + 4;
    if (nlen > 286 || ndist > 30) { *why = "invalid dynamic block code counts"; return INFLATE_ERROR; }
    memset(s->lengths, 0, sizeof s->lengths);
    for (int i = 0; i < ncode; i++) {
        refill(s);
        s->lengths[order[i]] = (unsigned char)take(s, 3);
    }
    if (overrun(s)) { *why = "truncated DEFLATE data"; return INFLATE_ERROR; }
    if (build(&s->lencode, s->lengths, 19) != 0) { *why = "invalid code lengths set"; return INFLATE_ERROR; }
    int index = 0;
    while (index < nlen + ndist) {
        refill(s);
        int sym = decode(s, &s->lencode);
        if (sym < 0) { *why = "invalid code lengths set"; return INFLATE_ERROR; }
        if (sym < 16) {
            s->lengths[index++] = (unsigned char)sym;
        } else {
            unsigned char len = 0;
            int rep;
            if (sym == 16) {
                if (index == 0) { *why = "invalid bit length repeat"; return INFLATE_ERROR; }
                len = s->lengths[index - 1];
                rep = 3 + (int)take(s, 2);
            } else if (sym == 17) {
                rep = 3 + (int)take(s, 3);
            } else {
                rep = 11 + (int)take(s, 7);
            }
            if (index + rep > nlen + ndist) { *why = "invalid bit length repeat"; return INFLATE_ERROR; }
            while (rep--) s->lengths[index++] = len;
        }
        if (overrun(s)) { *why = "truncated DEFLATE data"; return INFLATE_ERROR; }
    }
    if (s->lengths[256] == 0) { *why = "invalid code, missing end-of-block"; return INFLATE_ERROR; }
    /* zlib's rule: an incomplete code only if it is a single code of one bit */
    int left = build(&s->lencode, s->lengths, nlen);
    if (left < 0 || (left > 0 && nlen - s->lencode.count[0] != 1)) {
        *why = "invalid literal/lengths set";
        return INFLATE_ERROR;
    }
    left = build(&s->distcode, s->lengths + nlen, ndist);
    if (left < 0 || (left > 0 && ndist - s->distcode.count[0] != 1)) {
        *why = "invalid distances set";
        return INFLATE_ERROR;
    }
    return codes(s, &s->lencode, &s->distcode, why);
}

int aw_inflate(const unsigned char *in, size_t in_size, unsigned char *out, size_t out_size, int prefix,
               size_t *out_len, const char **why) {
    *out_len = 0;
    if (prefix && out_size == 0) return 0;
    inflater *s = malloc(sizeof *s); /* ~14 kB of tables: kept off a host thread's stack */
    if (s == NULL) { *why = "out of memory"; return -1; }
    memset(s, 0, offsetof(inflater, lencode));
    s->in = in;
    s->in_size = in_size;
    s->out = out;
    s->out_size = out_size;
    s->prefix = prefix;
    int fixed_built = 0, r = INFLATE_MORE, last = 0;
    /* every block takes at least 3 bits of input, so the loop ends when the input does */
    while (!last && r == INFLATE_MORE) {
        refill(s);
        last = (int)take(s, 1);
        unsigned type = take(s, 2);
        if (overrun(s)) { *why = "truncated DEFLATE data"; r = INFLATE_ERROR; break; }
        if (type == 0) {
            r = stored(s, why);
        } else if (type == 1) {
            if (!fixed_built) {
                unsigned char *l = s->lengths;
                memset(l, 8, 144);
                memset(l + 144, 9, 112);
                memset(l + 256, 7, 24);
                memset(l + 280, 8, 8);
                build(&s->lencode_fixed, l, 288);
                memset(l, 5, 30);
                build(&s->distcode_fixed, l, 30);
                fixed_built = 1;
            }
            r = codes(s, &s->lencode_fixed, &s->distcode_fixed, why);
        } else if (type == 2) {
            r = dynamic(s, why);
        } else {
            *why = "invalid block type";
            r = INFLATE_ERROR;
        }
    }
    *out_len = s->out_len;
    free(s);
    if (r == INFLATE_ERROR) return -1;
    return 0; /* a prefix may end with the stream: the caller sees how much came */
}

/* ================================================================== the zip archive */
enum {
    K_X, K_Y, K_Z, K_VEL, K_GRAD, K_SEGMENTS, K_GAMMA, K_META, /* table.py's TABLE_KEYS, in its order */
    K_LM_X, K_LM_TIP, K_LM_KINK, K_LM_SHEET,                    /* landmarks.py's LANDMARK_KEYS */
    N_KEYS
};
#define N_TABLE_KEYS 8
static const char *const key_names[N_KEYS] = {"x", "y", "z", "vel", "grad", "segments", "gamma", "meta",
                                              "landmark_x_m", "landmark_tip_yz_m", "landmark_kink_yz_m",
                                              "landmark_sheet_yz_m"};

typedef struct {
    uint64_t csize, usize, offset; /* offset: of the local header in the file */
    uint64_t data_at;              /* where the compressed bytes begin */
    uint32_t crc;
    unsigned method, flags;
    unsigned char *name; /* the directory's name bytes, as the local header must repeat them */
    size_t name_len;
} zip_entry;

typedef struct {
    char kind;            /* 'f' float ('<f4', '<f8'), 'U' unicode ('<U'), '?' any other dtype */
    char descr[48];       /* the dtype as the header gives it (cut at 40 characters) */
    int fortran;
    unsigned itemsize;    /* bytes per element */
    int ndim;
    uint64_t shape[NPY_MAX_DIMS];
    uint64_t count;       /* elements */
    size_t data_offset;   /* where the array's bytes begin in the entry */
} npy_header;

typedef struct {
    const char *path;
    char *err;
    size_t err_size;
    FILE *f;
    uint64_t file_size;
    int found[N_KEYS];
    zip_entry entry[N_KEYS];
    unsigned char *comp[N_KEYS]; /* the entries' compressed bytes, read once */
    npy_header npy[N_KEYS];
} npz_reader;

static int failf(npz_reader *r, const char *fmt, ...) {
    char why[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    /* a message may quote the file's bytes (a name, a dtype, a JSON value): only printable ASCII of
     * them reaches a log, which a host may read as UTF-8 */
    for (char *c = why; *c; c++)
        if ((unsigned char)*c < 0x20 || (unsigned char)*c >= 0x7f) *c = '?';
    snprintf(r->err, r->err_size, "wake table %s: %s", r->path, why);
    return -1;
}

static uint32_t u16(const unsigned char *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }
static uint32_t u32(const unsigned char *p) { return u16(p) | u16(p + 2) << 16; }
static uint64_t u64(const unsigned char *p) { return (uint64_t)u32(p) | (uint64_t)u32(p + 4) << 32; }

static int read_at(npz_reader *r, uint64_t offset, void *buf, size_t n) {
    if (offset > r->file_size || n > r->file_size - offset) return -1;
    if (fseek(r->f, (long)offset, SEEK_SET) != 0) return -1;
    return fread(buf, 1, n, r->f) == n ? 0 : -1;
}

#define NOT_ZIP "not a readable .npz archive"

/* Python's strict UTF-8 (no overlong forms, surrogates or code points above U+10FFFF) */
static int utf8_valid(const unsigned char *s, size_t n) {
    for (size_t i = 0; i < n;) {
        unsigned c = s[i];
        size_t extra = c < 0x80 ? 0 : (c & 0xE0) == 0xC0 ? 1 : (c & 0xF0) == 0xE0 ? 2 : (c & 0xF8) == 0xF0 ? 3 : 9;
        if (extra == 9 || extra > n - i - 1) return 0;
        uint32_t cp = extra == 0 ? c : extra == 1 ? c & 0x1F : extra == 2 ? c & 0x0F : c & 0x07;
        for (size_t k = 1; k <= extra; k++) {
            if ((s[i + k] & 0xC0) != 0x80) return 0;
            cp = cp << 6 | (s[i + k] & 0x3Fu);
        }
        static const uint32_t least[4] = {0, 0x80, 0x800, 0x10000};
        if (cp < least[extra] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
        i += extra + 1;
    }
    return 1;
}

/* The entry's local header, as zipfile's open checks it: magic, not encrypted or patched, the
 * directory's name repeated; sets z->data_at. */
static int local_header(npz_reader *r, zip_entry *z) {
    unsigned char lh[30];
    char name[64];
    snprintf(name, sizeof name, "%.*s", (int)(z->name_len < 60 ? z->name_len : 60), (const char *)z->name);
    if (z->offset == UINT64_MAX || read_at(r, z->offset, lh, 30) != 0 || u32(lh) != 0x04034b50u)
        return failf(r, NOT_ZIP " (bad magic number for the zip file header of '%s'; truncated?)", name);
    if (z->flags & 0x1u) return failf(r, NOT_ZIP " ('%s' is encrypted)", name);
    if (z->flags & 0x60u) return failf(r, NOT_ZIP " ('%s' is patched or strongly encrypted data)", name);
    size_t name_len = u16(lh + 26), extra_len = u16(lh + 28);
    unsigned char *local = malloc(name_len + 1);
    if (local == NULL) return failf(r, "out of memory");
    int same = name_len == z->name_len && read_at(r, z->offset + 30, local, name_len) == 0
               && memcmp(local, z->name, name_len) == 0;
    free(local);
    if (!same) return failf(r, NOT_ZIP " (the file name of '%s' in the zip directory and its header differ)", name);
    z->data_at = z->offset + 30 + name_len + extra_len;
    if (z->data_at > r->file_size) return failf(r, NOT_ZIP " ('%s' begins past the end of the file: truncated)", name);
    /* zipfile reads the compressed bytes as far as the file goes: a stream that ends in them is whole */
    if (z->csize > r->file_size - z->data_at) z->csize = r->file_size - z->data_at;
    return 0;
}

/* The end-of-central-directory record, the zip64 one if there is one, and every directory entry
 * (each checked as Python's zipfile checks it); the entries named after a key are kept, the last
 * one of a name winning as in zipfile's NameToInfo. */
static int read_directory(npz_reader *r) {
    size_t n = r->file_size < 22 + 65535 ? (size_t)r->file_size : 22 + 65535;
    uint64_t tail_at = r->file_size - n;
    unsigned char *tail = malloc(n ? n : 1);
    if (tail == NULL) return failf(r, "out of memory");
    if (n < 22 || read_at(r, tail_at, tail, n) != 0) {
        free(tail);
        return failf(r, NOT_ZIP ": the file is too short for a zip archive (truncated?)");
    }
    size_t at = n - 22;
    for (;;) { /* the last signature that leaves room for the record, as zipfile's rfind */
        if (tail[at] == 'P' && tail[at + 1] == 'K' && tail[at + 2] == 5 && tail[at + 3] == 6) break;
        if (at == 0) {
            free(tail);
            return failf(r, NOT_ZIP ": no zip end-of-central-directory record (the file is truncated or not a zip "
                         "archive)");
        }
        at--;
    }
    uint64_t eocd_at = tail_at + at, cd_size = u32(tail + at + 12), cd_offset = u32(tail + at + 16);
    free(tail);
    uint64_t zip64_bytes = 0;
    if (eocd_at >= 20) { /* the zip64 locator just before, and the zip64 record just before it */
        unsigned char loc[20], rec[56];
        if (read_at(r, eocd_at - 20, loc, 20) == 0 && u32(loc) == 0x07064b50u) {
            if (u32(loc + 4) != 0 || u32(loc + 16) > 1)
                return failf(r, NOT_ZIP ": zip archives that span several disks are not supported");
            if (eocd_at >= 76 && read_at(r, eocd_at - 76, rec, 56) == 0 && u32(rec) == 0x06064b50u) {
                cd_size = u64(rec + 40);
                cd_offset = u64(rec + 48);
                zip64_bytes = 76;
            }
        }
    }
    /* zipfile's "concat": the archive may follow other bytes; offsets are then shifted alike */
    if (cd_size > eocd_at - zip64_bytes || cd_offset > eocd_at - zip64_bytes - cd_size)
        return failf(r, NOT_ZIP ": bad offset or size of the zip central directory (truncated?)");
    uint64_t concat = eocd_at - zip64_bytes - cd_size - cd_offset;
    unsigned char *cd = malloc(cd_size ? (size_t)cd_size : 1);
    if (cd == NULL) return failf(r, "out of memory reading the zip directory of %llu bytes", (unsigned long long)cd_size);
    if (read_at(r, cd_offset + concat, cd, (size_t)cd_size) != 0) {
        free(cd);
        return failf(r, NOT_ZIP ": cannot read its zip central directory");
    }
    int status = 0;
    for (size_t p = 0; p < cd_size && status == 0;) {
        const unsigned char *c = cd + p;
        if (cd_size - p < 46) { status = failf(r, NOT_ZIP ": truncated zip central directory"); break; }
        if (u32(c) != 0x02014b50u) { status = failf(r, NOT_ZIP ": bad magic number for the zip central directory"); break; }
        size_t name_len = u16(c + 28), extra_len = u16(c + 30), comment_len = u16(c + 32);
        /* zipfile reads on past the directory's end (a shorter name, the next entries lost): refused here */
        if (name_len + extra_len + comment_len > cd_size - p - 46) {
            status = failf(r, NOT_ZIP ": truncated zip central directory (an entry runs past its end)");
            break;
        }
        zip_entry z = {u32(c + 20), u32(c + 24), u32(c + 42), 0, u32(c + 16), u16(c + 10), u16(c + 8),
                       (unsigned char *)(c + 46), name_len};
        if (c[6] > ZIP_MAX_EXTRACT_VERSION) { /* one byte, as zipfile reads it (the next is the system) */
            status = failf(r, NOT_ZIP ": an entry needs zip version %.1f", c[6] / 10.0);
            break;
        }
        /* zipfile's _decodeExtra: the zip64 field holds, in order, the sizes and offset whose
         * 32-bit fields are all ones */
        const unsigned char *x = c + 46 + name_len;
        for (size_t left = extra_len; left >= 4 && status == 0;) {
            size_t tp = u16(x), ln = u16(x + 2);
            if (ln + 4 > left) {
                status = failf(r, NOT_ZIP ": corrupt zip extra field %04x (size=%u)", (unsigned)tp, (unsigned)ln);
                break;
            }
            if (tp == 0x0001) {
                const unsigned char *d = x + 4;
                size_t dl = ln;
                uint64_t *fields[3] = {&z.usize, &z.csize, &z.offset};
                const char *names[3] = {"File size", "Compress size", "Header offset"};
                for (int k = 0; k < 3; k++) {
                    if (*fields[k] != 0xFFFFFFFFu) continue;
                    if (dl < 8) { status = failf(r, NOT_ZIP ": corrupt zip64 extra field, %s not found", names[k]); break; }
                    *fields[k] = u64(d);
                    d += 8;
                    dl -= 8;
                }
            }
            x += ln + 4;
            left -= ln + 4;
        }
        if (status) break;
        if ((z.flags & 0x800u) && !utf8_valid(z.name, name_len)) {
            status = failf(r, NOT_ZIP ": an entry's name is not valid UTF-8");
            break;
        }
        if (z.offset > UINT64_MAX - concat) z.offset = UINT64_MAX; /* refused by local_header */
        else z.offset += concat;
        /* np.load opens every entry: its local header is checked whether the FMU reads it or not */
        if ((status = local_header(r, &z)) != 0) break;
        /* zipfile's ZipInfo keeps a name up to its first NUL */
        const unsigned char *nul = memchr(z.name, 0, name_len);
        size_t key_len = nul ? (size_t)(nul - z.name) : name_len;
        for (int k = 0; k < N_KEYS; k++) {
            size_t kl = strlen(key_names[k]);
            if (key_len == kl + 4 && memcmp(z.name, key_names[k], kl) == 0 && memcmp(z.name + kl, ".npy", 4) == 0) {
                unsigned char *own = malloc(name_len + 1);
                if (own == NULL) { status = failf(r, "out of memory"); break; }
                memcpy(own, z.name, name_len);
                z.name = own;
                if (r->found[k]) free(r->entry[k].name);
                r->entry[k] = z;
                r->found[k] = 1;
            }
        }
        p += 46 + name_len + extra_len + comment_len;
    }
    free(cd);
    return status;
}

/* ------------------------------------------------------------------ .npy headers */
static void shape_text(const npy_header *h, char *buf, size_t size) {
    size_t o = 0;
    o += (size_t)snprintf(buf + o, size - o, "(");
    for (int i = 0; i < h->ndim && o < size; i++)
        o += (size_t)snprintf(buf + o, size - o, i ? ", %llu" : "%llu", (unsigned long long)h->shape[i]);
    if (o < size) snprintf(buf + o, size - o, h->ndim == 1 ? ",)" : ")");
}

static const char *skip_space(const char *p, const char *end) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
    return p;
}

/* a quoted Python string without escapes (what numpy writes); NULL if not one */
static const char *py_string(const char *p, const char *end, const char **s, size_t *n) {
    if (p >= end || (*p != '\'' && *p != '"')) return NULL;
    char q = *p++;
    *s = p;
    while (p < end && *p != q) {
        if (*p == '\\') return NULL;
        p++;
    }
    if (p >= end) return NULL;
    *n = (size_t)(p - *s);
    return p + 1;
}

#define FIX "convert the table with 'aarwake export-table %s -o TABLE.awt', which reads every .npz numpy does, and give that"

/* Parse the header of entry k ("x.npy" ...) from its first bytes. */
static int parse_npy(npz_reader *r, int k, const unsigned char *b, size_t n) {
    const char *key = key_names[k];
    npy_header *h = &r->npy[k];
    memset(h, 0, sizeof *h);
    if (n < 10 || memcmp(b, "\x93NUMPY", 6) != 0)
        return failf(r, NOT_ZIP " ('%s' is not a .npy array: no \\x93NUMPY magic)", key);
    unsigned major = b[6], minor = b[7];
    size_t len, start;
    if (major == 1 && minor == 0) { len = u16(b + 8); start = 10; }
    else if ((major == 2 || major == 3) && minor == 0) {
        if (n < 12) return failf(r, NOT_ZIP " ('%s': truncated .npy header)", key);
        len = u32(b + 8);
        start = 12;
    } else {
        return failf(r, NOT_ZIP " ('%s': .npy format version %u.%u; numpy reads 1.0, 2.0 and 3.0)", key, major, minor);
    }
    if (len > NPY_MAX_HEADER_CHARS)
        return failf(r, NOT_ZIP " ('%s': .npy header of %lu characters, more than numpy's limit of %u)", key,
                     (unsigned long)len, NPY_MAX_HEADER_CHARS);
    if (len > n - start) return failf(r, NOT_ZIP " ('%s': truncated .npy header)", key);
    const char *p = (const char *)b + start, *end = p + len;
    for (const char *q = p; q < end; q++)
        if ((unsigned char)*q >= 0x80) return failf(r, NOT_ZIP " ('%s': the .npy header is not ASCII)", key);
    const char *descr = NULL;
    size_t descr_len = 0;
    int have_shape = 0, have_order = 0, fortran = 0;
    p = skip_space(p, end);
    if (p >= end || *p++ != '{') goto bad;
    for (;;) {
        p = skip_space(p, end);
        if (p < end && *p == '}') { p++; break; }
        const char *name;
        size_t name_len;
        if ((p = py_string(p, end, &name, &name_len)) == NULL) goto bad;
        p = skip_space(p, end);
        if (p >= end || *p++ != ':') goto bad;
        p = skip_space(p, end);
        if (name_len == 5 && memcmp(name, "descr", 5) == 0) {
            if ((p = py_string(p, end, &descr, &descr_len)) == NULL) {
                return failf(r, "'%s' has a structured or unknown .npy dtype; the native FMU reads '<f4' and '<f8' "
                             "arrays: " FIX, key, r->path);
            }
        } else if (name_len == 13 && memcmp(name, "fortran_order", 13) == 0) {
            if (end - p >= 4 && memcmp(p, "True", 4) == 0) { fortran = 1; p += 4; }
            else if (end - p >= 5 && memcmp(p, "False", 5) == 0) { fortran = 0; p += 5; }
            else goto bad;
            have_order = 1;
        } else if (name_len == 5 && memcmp(name, "shape", 5) == 0) {
            if (p >= end || *p++ != '(') goto bad;
            int commas = 0;
            h->ndim = 0;
            for (;;) {
                p = skip_space(p, end);
                if (p < end && *p == ')') { p++; break; }
                if (p >= end || *p < '0' || *p > '9') goto bad;
                uint64_t v = 0;
                while (p < end && *p >= '0' && *p <= '9') {
                    if (v > (UINT64_MAX - 9) / 10) goto bad;
                    v = v * 10 + (uint64_t)(*p++ - '0');
                }
                if (h->ndim == NPY_MAX_DIMS) goto bad;
                h->shape[h->ndim++] = v;
                p = skip_space(p, end);
                if (p < end && *p == ',') { p++; commas++; continue; }
                if (p < end && *p == ')') { p++; break; }
                goto bad;
            }
            if (h->ndim == 1 && commas == 0) goto bad; /* (28) is an int in Python, not a shape */
            have_shape = 1;
        } else {
            goto bad;
        }
        p = skip_space(p, end);
        if (p < end && *p == ',') { p++; continue; }
        if (p < end && *p == '}') { p++; break; }
        goto bad;
    }
    if (skip_space(p, end) != end || !descr || !have_shape || !have_order) goto bad;
    h->fortran = fortran;
    snprintf(h->descr, sizeof h->descr, "%.*s", (int)(descr_len > 40 ? 40 : descr_len), descr);
    h->kind = '?';
    if (descr_len == 3 && (memcmp(descr, "<f4", 3) == 0 || memcmp(descr, "<f8", 3) == 0)) {
        h->kind = 'f';
        h->itemsize = (unsigned)(descr[2] - '0');
    } else if (descr_len >= 3 && memcmp(descr, "<U", 2) == 0 && strspn(descr + 2, "0123456789") >= descr_len - 2
               && descr_len - 2 <= 9) {
        h->kind = 'U';
        h->itemsize = 0;
        for (size_t i = 2; i < descr_len; i++) h->itemsize = h->itemsize * 10 + (unsigned)(descr[i] - '0');
        h->itemsize *= 4;
    }
    h->count = 1;
    for (int i = 0; i < h->ndim; i++) {
        if (h->shape[i] != 0 && h->count > UINT64_MAX / 16 / h->shape[i])
            return failf(r, NOT_ZIP " ('%s': .npy shape too large)", key);
        h->count *= h->shape[i];
    }
    h->data_offset = start + len;
    return 0;
bad:
    return failf(r, NOT_ZIP " ('%s': the .npy header is not the dictionary numpy writes)", key);
}

/* Read entry k's compressed bytes and parse its .npy header (inflating only the header's bytes);
 * the entry's declared size must be the header plus the array, and no more than DEFLATE can make. */
static int open_entry(npz_reader *r, int k) {
    zip_entry *z = &r->entry[k];
    const char *key = key_names[k];
    if (z->method == 0) {
        if (z->usize != z->csize)
            return failf(r, NOT_ZIP " (the stored entry '%s.npy' declares %llu bytes and holds %llu)", key,
                         (unsigned long long)z->usize, (unsigned long long)z->csize);
    } else if (z->method == 8) {
        if (z->usize / DEFLATE_MAX_RATIO > z->csize)
            return failf(r, NOT_ZIP " ('%s.npy' declares %llu bytes from %llu compressed, more than DEFLATE can make: "
                         "a corrupt or hostile file)", key, (unsigned long long)z->usize, (unsigned long long)z->csize);
    } else {
        return failf(r, "'%s.npy' is compressed with zip method %u; the native FMU reads stored and deflate entries "
                     "(np.savez_compressed writes deflate): " FIX, key, z->method, r->path);
    }
    r->comp[k] = malloc(z->csize ? (size_t)z->csize : 1);
    if (r->comp[k] == NULL) return failf(r, "out of memory reading '%s.npy'", key);
    if (read_at(r, z->data_at, r->comp[k], (size_t)z->csize) != 0)
        return failf(r, "read error in '%s.npy' (the file changed or shrank while being read)", key);
    size_t n = z->usize < NPY_PREFIX_BYTES ? (size_t)z->usize : NPY_PREFIX_BYTES, got = n;
    unsigned char *prefix = malloc(NPY_PREFIX_BYTES);
    const char *why;
    if (prefix == NULL) return failf(r, "out of memory");
    if (z->method == 0) {
        memcpy(prefix, r->comp[k], n);
    } else if (aw_inflate(r->comp[k], (size_t)z->csize, prefix, n, 1, &got, &why) != 0) {
        free(prefix);
        return failf(r, NOT_ZIP " ('%s.npy': %s)", key, why);
    }
    int parsed = parse_npy(r, k, prefix, got);
    free(prefix);
    if (parsed != 0) return -1;
    npy_header *h = &r->npy[k];
    /* the sizes matter where the array is read: not for the dtypes refused where they are needed,
     * nor for segments and gamma, whose shapes alone are checked */
    if (h->kind == '?' || k == K_SEGMENTS || k == K_GAMMA) return 0;
    if (h->itemsize && h->count > UINT64_MAX / h->itemsize) return failf(r, NOT_ZIP " ('%s': .npy shape too large)", key);
    uint64_t data_bytes = h->count * h->itemsize;
    if (z->usize < h->data_offset || z->usize - h->data_offset < data_bytes)
        return failf(r, NOT_ZIP " ('%s': the array data is truncated, %llu bytes for %llu)", key,
                     (unsigned long long)(z->usize < h->data_offset ? 0 : z->usize - h->data_offset),
                     (unsigned long long)data_bytes);
    if (z->usize - h->data_offset != data_bytes)
        return failf(r, NOT_ZIP " ('%s.npy' declares %llu bytes more than its header and array take: a corrupt zip "
                     "directory, or an entry numpy did not write)", key,
                     (unsigned long long)(z->usize - h->data_offset - data_bytes));
    return 0;
}

/* Entry k must be numbers the native FMU reads: little-endian float32 or float64, C order. numpy
 * reads more (the table is then fine for the pythonfmu FMU and for 'aarwake export-table'). */
static int need_floats(npz_reader *r, int k) {
    const npy_header *h = &r->npy[k];
    const char *key = key_names[k];
    if (h->kind == 'U') return failf(r, "'%s' is a string array ('%s'), not numbers", key, h->descr);
    if (h->kind != 'f' && (h->descr[0] == '>' || h->descr[0] == '!'))
        return failf(r, "'%s' is big-endian ('%s'), which the native FMU does not read: " FIX, key, h->descr, r->path);
    if (h->kind != 'f')
        return failf(r, "'%s' has the dtype '%s'; the native FMU reads little-endian float32 and float64 ('<f4', "
                     "'<f8') arrays: " FIX, key, h->descr, r->path);
    if (h->fortran && h->ndim > 1)
        return failf(r, "'%s' is stored in Fortran order (fortran_order True), which the native FMU does not read: "
                     FIX, key, r->path);
    return 0;
}

/* Inflate entry k whole, check its size and CRC-32; *out (free it) holds the entry, the array at
 * npy[k].data_offset. The caller has bounded the array's shape first. */
static int entry_data(npz_reader *r, int k, unsigned char **out) {
    zip_entry *z = &r->entry[k];
    *out = malloc(z->usize ? (size_t)z->usize : 1);
    if (*out == NULL) return failf(r, "out of memory for '%s' (%llu bytes)", key_names[k], (unsigned long long)z->usize);
    size_t got = (size_t)z->usize;
    const char *why;
    if (z->method == 0) memcpy(*out, r->comp[k], got);
    else if (aw_inflate(r->comp[k], (size_t)z->csize, *out, (size_t)z->usize, 0, &got, &why) != 0)
        return failf(r, NOT_ZIP " ('%s.npy': %s)", key_names[k], why);
    if (got != z->usize)
        return failf(r, NOT_ZIP " ('%s.npy' inflates to %llu bytes, its zip directory declares %llu)", key_names[k],
                     (unsigned long long)got, (unsigned long long)z->usize);
    if (aw_crc32(*out, got) != z->crc) return failf(r, NOT_ZIP " (bad CRC-32 for '%s.npy')", key_names[k]);
    return 0;
}

/* element i of a float entry, widened to double (exact, as numpy's astype(float)) */
static double float_at(const npy_header *h, const unsigned char *data, size_t i) {
    if (h->itemsize == 4) {
        uint32_t bits = u32(data + 4 * i);
        float v;
        memcpy(&v, &bits, sizeof v);
        return (double)v;
    }
    uint64_t bits = u64(data + 8 * i);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

/* ================================================================== the JSON meta */
/* The fields of meta the FMU needs, as Python's float(meta[key]) would give them. */
enum { M_V_REF, M_SPAN, M_MACH, M_CL, N_META };
static const char *const meta_names[N_META] = {"V_ref_mps", "span_m", "mach", "CL"};
typedef struct {
    int present[N_META];
    int numeric[N_META];    /* float() accepts the value */
    double value[N_META];   /* NaN where it does not */
    char quoted[N_META][72]; /* the start of the value's JSON text, for a message */
} meta_fields;

typedef struct {
    const char *s, *end, *p;
    const char *why;
    char buf[64]; /* a decoded key (only short keys can be wanted ones) */
    size_t buf_len;
    int buf_over;
} json;

static int json_fail(json *j, const char *why) { j->why = why; return -1; }

static void json_space(json *j) {
    while (j->p < j->end && (*j->p == ' ' || *j->p == '\t' || *j->p == '\n' || *j->p == '\r')) j->p++;
}

static int hex4(const char *p, unsigned *v) {
    *v = 0;
    for (int i = 0; i < 4; i++) {
        char c = p[i];
        unsigned d = c >= '0' && c <= '9' ? (unsigned)(c - '0') : c >= 'a' && c <= 'f' ? (unsigned)(c - 'a' + 10)
                     : c >= 'A' && c <= 'F' ? (unsigned)(c - 'A' + 10) : 16u;
        if (d == 16) return -1;
        *v = *v << 4 | d;
    }
    return 0;
}

static void buf_put(json *j, unsigned cp) {
    if (cp >= 0x80 || j->buf_len + 1 >= sizeof j->buf) { j->buf_over = 1; return; } /* wanted keys are ASCII */
    j->buf[j->buf_len++] = (char)cp;
}

/* a string at j->p (on '"'): validated as json does (strict: no raw control characters), decoded into buf */
static int json_string(json *j) {
    j->buf_len = 0;
    j->buf_over = 0;
    j->p++;
    while (j->p < j->end) {
        unsigned char c = (unsigned char)*j->p++;
        if (c == '"') { j->buf[j->buf_len] = '\0'; return 0; }
        if (c < 0x20) return json_fail(j, "invalid control character in a string");
        if (c != '\\') { buf_put(j, c); continue; }
        if (j->p >= j->end) break;
        char e = *j->p++;
        const char *simple = strchr("\"\\/bfnrt", e);
        if (e != '\0' && simple != NULL) { buf_put(j, (unsigned)"\"\\/\b\f\n\r\t"[simple - "\"\\/bfnrt"]); continue; }
        unsigned v;
        if (e != 'u' || j->end - j->p < 4 || hex4(j->p, &v) != 0) return json_fail(j, "invalid \\escape in a string");
        j->p += 4;
        buf_put(j, v);
    }
    return json_fail(j, "unterminated string");
}

/* a number at j->p, as json's NUMBER_RE: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][-+]?[0-9]+)? */
static int json_number(json *j) {
    const char *p = j->p, *digits;
    if (p < j->end && *p == '-') p++;
    if (p >= j->end || *p < '0' || *p > '9') return json_fail(j, "expecting a value");
    digits = p;
    if (*p == '0') p++;
    else while (p < j->end && *p >= '0' && *p <= '9') p++;
    size_t int_digits = (size_t)(p - digits);
    int is_int = 1;
    if (p + 1 < j->end && *p == '.' && p[1] >= '0' && p[1] <= '9') {
        is_int = 0;
        for (p++; p < j->end && *p >= '0' && *p <= '9'; p++) ;
    }
    if (p < j->end && (*p == 'e' || *p == 'E')) {
        const char *q = p + 1;
        if (q < j->end && (*q == '+' || *q == '-')) q++;
        if (q < j->end && *q >= '0' && *q <= '9') {
            is_int = 0;
            for (p = q; p < j->end && *p >= '0' && *p <= '9'; p++) ;
        }
    }
    if (is_int && int_digits > JSON_MAX_INT_DIGITS)
        return json_fail(j, "an integer of more digits than Python converts (4300)");
    j->p = p;
    return 0;
}

/* Python's float() of a decimal text s[0, n) that is already known to be [-+]?digits[.digits][e[-+]digits]
 * without '_', locale-free: rewritten as [-]DIGITSe[-]EXP, which strtod reads alike in every locale
 * (only its decimal point is the locale's), correctly rounded. */
static double decimal_value(const char *s, size_t n) {
    char *buf = malloc(n + 32);
    if (buf == NULL) return NAN;
    size_t o = 0, i = 0;
    long frac = 0, exp10 = 0;
    int exp_negative = 0;
    if (i < n && (s[i] == '-' || s[i] == '+')) { if (s[i] == '-') buf[o++] = '-'; i++; }
    size_t first_digit = o;
    for (; i < n && s[i] >= '0' && s[i] <= '9'; i++) buf[o++] = s[i];
    if (i < n && s[i] == '.')
        for (i++; i < n && s[i] >= '0' && s[i] <= '9'; i++, frac++) buf[o++] = s[i];
    if (o == first_digit) buf[o++] = '0';
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '-' || s[i] == '+')) exp_negative = s[i++] == '-';
        for (; i < n && s[i] >= '0' && s[i] <= '9'; i++)
            if (exp10 < 100000000L) exp10 = exp10 * 10 + (s[i] - '0'); /* beyond: inf or 0 all the same */
    }
    snprintf(buf + o, 32, "e%ld", (exp_negative ? -exp10 : exp10) - frac);
    double v = strtod(buf, NULL);
    free(buf);
    return v;
}

static int ascii_ieq(const char *a, size_t n, const char *b) {
    if (strlen(b) != n) return 0;
    for (size_t i = 0; i < n; i++) {
        char c = a[i] >= 'A' && a[i] <= 'Z' ? (char)(a[i] - 'A' + 'a') : a[i];
        if (c != b[i]) return 0;
    }
    return 1;
}

/* Python's float(str) for the ASCII texts it accepts (whitespace, sign, '_' between digits, inf, nan):
 * 0 and the value, or -1 (ValueError) */
static int python_float_of_text(const char *s, size_t n, double *v) {
    while (n && strchr(" \t\n\v\f\r\x1c\x1d\x1e\x1f", *s) && *s) { s++; n--; }
    while (n && strchr(" \t\n\v\f\r\x1c\x1d\x1e\x1f", s[n - 1]) && s[n - 1]) n--;
    char *clean = malloc(n + 1);
    if (clean == NULL) return -1;
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] == '_') { /* only between two digits */
            if (i == 0 || i + 1 >= n || s[i - 1] < '0' || s[i - 1] > '9' || s[i + 1] < '0' || s[i + 1] > '9') o = n + 1;
            if (o > n) break;
            continue;
        }
        clean[o++] = s[i];
    }
    int ok = o <= n;
    size_t len = ok ? o : 0, i = 0;
    if (ok) {
        size_t sign = len && (clean[0] == '-' || clean[0] == '+');
        const char *body = clean + sign;
        size_t bl = len - sign;
        if (ascii_ieq(body, bl, "inf") || ascii_ieq(body, bl, "infinity")) {
            *v = sign && clean[0] == '-' ? -INFINITY : INFINITY;
        } else if (ascii_ieq(body, bl, "nan")) {
            *v = NAN;
        } else {
            size_t int_digits = 0, frac_digits = 0;
            i = sign;
            while (i < len && clean[i] >= '0' && clean[i] <= '9') i++, int_digits++;
            if (i < len && clean[i] == '.') for (i++; i < len && clean[i] >= '0' && clean[i] <= '9'; i++) frac_digits++;
            ok = int_digits + frac_digits > 0;
            if (ok && i < len && (clean[i] == 'e' || clean[i] == 'E')) {
                i++;
                if (i < len && (clean[i] == '-' || clean[i] == '+')) i++;
                size_t d = i;
                while (i < len && clean[i] >= '0' && clean[i] <= '9') i++;
                ok = i > d;
            }
            ok = ok && i == len;
            if (ok) *v = decimal_value(clean, len);
        }
    }
    free(clean);
    return ok ? 0 : -1;
}

/* Python's float() of the JSON string s[0, n) (the text between its quotes, validated): escapes
 * decoded; anything but ASCII is left to Python's float (Unicode digits and spaces), refused here */
static int float_of_json_string(const char *s, size_t n, double *v) {
    char *text = malloc(n + 1);
    size_t tl = 0;
    int ascii = 1;
    if (text == NULL) return -1;
    for (size_t i = 0; i < n;) {
        unsigned cp = (unsigned char)s[i++];
        if (cp == '\\') {
            char e = s[i++];
            const char *simple = strchr("\"\\/bfnrt", e);
            if (simple != NULL) cp = (unsigned char)"\"\\/\b\f\n\r\t"[simple - "\"\\/bfnrt"];
            else { hex4(s + i, &cp); i += 4; }
        }
        if (cp == 0 || cp >= 0x80) ascii = 0;
        else text[tl++] = (char)cp;
    }
    int status = ascii ? python_float_of_text(text, tl, v) : -1;
    free(text);
    return status;
}

/* The whole document validated as json.loads validates it; *is_object says whether the top level
 * is an object; its wanted fields (the last of a repeated key, as in a dict) converted as float() does. */
static int json_meta(json *j, meta_fields *m, int *is_object) {
    char stack[JSON_MAX_DEPTH]; /* '{' or '[' per open level */
    int depth = 0, want = -1;
    memset(m, 0, sizeof *m);
    *is_object = 0;
    if (j->end - j->s >= 3 && memcmp(j->s, "\xef\xbb\xbf", 3) == 0) return json_fail(j, "unexpected UTF-8 BOM");
    for (;;) { /* at a value */
        json_space(j);
        if (j->p >= j->end) return json_fail(j, "expecting a value");
        const char *start = j->p;
        char c = *j->p;
        int numeric = 0;
        double number = NAN;
        if (c == '{' || c == '[') {
            if (depth == 0) *is_object = c == '{';
            if (want >= 0) { /* a container: float() of it is a TypeError */
                m->present[want] = 1;
                m->numeric[want] = 0;
                int shown = (int)(j->end - j->p > 40 ? 40 : j->end - j->p);
                snprintf(m->quoted[want], sizeof m->quoted[want], "%.*s...", shown, j->p);
                want = -1;
            }
            if (depth == JSON_MAX_DEPTH) return json_fail(j, "nested too deeply (Python's json stops near 1000 levels)");
            stack[depth++] = c;
            j->p++;
            json_space(j);
            if (j->p < j->end && *j->p == (c == '{' ? '}' : ']')) {
                j->p++;
                depth--;
            } else if (c == '[') {
                continue;
            } else {
                goto at_key;
            }
        } else {
            if (c == '"') {
                if (json_string(j) != 0) return -1;
                numeric = float_of_json_string(start + 1, (size_t)(j->p - start - 2), &number) == 0;
            } else if (j->end - j->p >= 4 && memcmp(j->p, "null", 4) == 0) {
                j->p += 4;
            } else if (j->end - j->p >= 4 && memcmp(j->p, "true", 4) == 0) {
                j->p += 4, numeric = 1, number = 1.0;
            } else if (j->end - j->p >= 5 && memcmp(j->p, "false", 5) == 0) {
                j->p += 5, numeric = 1, number = 0.0;
            } else if (j->end - j->p >= 3 && memcmp(j->p, "NaN", 3) == 0) {
                j->p += 3, numeric = 1, number = NAN;
            } else if (j->end - j->p >= 8 && memcmp(j->p, "Infinity", 8) == 0) {
                j->p += 8, numeric = 1, number = INFINITY;
            } else if (j->end - j->p >= 9 && memcmp(j->p, "-Infinity", 9) == 0) {
                j->p += 9, numeric = 1, number = -INFINITY;
            } else {
                if (json_number(j) != 0) return -1;
                numeric = 1;
                number = decimal_value(start, (size_t)(j->p - start));
            }
            if (want >= 0) {
                m->present[want] = 1;
                m->numeric[want] = numeric;
                m->value[want] = numeric ? number : NAN;
                snprintf(m->quoted[want], sizeof m->quoted[want], "%.*s", (int)(j->p - start > 60 ? 60 : j->p - start), start);
                want = -1;
            }
        }
        /* after a value: the end of the containers it closes, then a ',' or the end */
        for (;;) {
            json_space(j);
            if (depth == 0) break;
            if (j->p >= j->end) return json_fail(j, "unterminated object or array");
            if (*j->p != (stack[depth - 1] == '{' ? '}' : ']')) break;
            j->p++;
            depth--;
        }
        if (depth == 0) break;
        if (*j->p != ',') return json_fail(j, "expecting ',' delimiter");
        j->p++;
        if (stack[depth - 1] == '[') continue;
    at_key:
        json_space(j);
        if (j->p >= j->end || *j->p != '"') return json_fail(j, "expecting property name enclosed in double quotes");
        if (json_string(j) != 0) return -1;
        json_space(j);
        if (j->p >= j->end || *j->p != ':') return json_fail(j, "expecting ':' delimiter");
        j->p++;
        if (depth == 1 && !j->buf_over)
            for (int k = 0; k < N_META; k++) if (strcmp(j->buf, meta_names[k]) == 0) want = k;
    }
    if (j->p != j->end) return json_fail(j, "extra data after the JSON value");
    return 0;
}

/* UTF-32LE code points (numpy's '<U', trailing NULs dropped as numpy's str does) into UTF-8; NULL
 * (and *bad set) if a code point is not Unicode */
static char *utf8_of_utf32(const unsigned char *d, size_t chars, size_t *len, int *bad) {
    while (chars && u32(d + 4 * (chars - 1)) == 0) chars--;
    char *out = malloc(4 * chars + 1);
    size_t o = 0;
    *bad = 0;
    if (out == NULL) return NULL;
    for (size_t i = 0; i < chars; i++) {
        uint32_t c = u32(d + 4 * i);
        if (c < 0x80) out[o++] = (char)c;
        else if (c < 0x800) { out[o++] = (char)(0xC0 | c >> 6); out[o++] = (char)(0x80 | (c & 0x3F)); }
        else if (c < 0x10000) {
            out[o++] = (char)(0xE0 | c >> 12);
            out[o++] = (char)(0x80 | (c >> 6 & 0x3F));
            out[o++] = (char)(0x80 | (c & 0x3F));
        } else if (c <= 0x10FFFF) {
            out[o++] = (char)(0xF0 | c >> 18);
            out[o++] = (char)(0x80 | (c >> 12 & 0x3F));
            out[o++] = (char)(0x80 | (c >> 6 & 0x3F));
            out[o++] = (char)(0x80 | (c & 0x3F));
        } else { *bad = 1; free(out); return NULL; }
    }
    out[o] = '\0';
    *len = o;
    return out;
}

/* table.py's _parse_meta: the meta entry is one string holding a JSON object; its fields into m
 * (check_meta is _check_meta: V_ref_mps and span_m positive finite numbers; mach and CL are as
 * export_table's _meta_float, NaN when absent or not a number). */
static int read_meta(npz_reader *r, meta_fields *m) {
    const npy_header *h = &r->npy[K_META];
    char shape[256];
    shape_text(h, shape, sizeof shape);
    if (h->kind != 'U')
        return failf(r, "'meta' is not valid JSON (it is a '%s' array, not a string '<U')", h->descr);
    if (h->ndim != 0) return failf(r, "'meta' is not valid JSON (it is an array of shape %s, not one string)", shape);
    if (h->itemsize > NPZ_MAX_META_BYTES)
        return failf(r, "'meta' is a string of %u bytes, more than any table's (%u)", h->itemsize, NPZ_MAX_META_BYTES);
    unsigned char *data;
    if (entry_data(r, K_META, &data) != 0) { free(data); return -1; }
    size_t len;
    int bad;
    char *text = utf8_of_utf32(data + h->data_offset, h->itemsize / 4, &len, &bad);
    free(data);
    if (text == NULL)
        return bad ? failf(r, "'meta' is not valid JSON (it holds a character that is not Unicode)")
                   : failf(r, "out of memory reading 'meta'");
    json j = {text, text + len, text, NULL, {0}, 0, 0};
    int is_object;
    int status = json_meta(&j, m, &is_object);
    if (status != 0) status = failf(r, "'meta' is not valid JSON (%s: char %lu)", j.why, (unsigned long)(j.p - j.s));
    else if (!is_object) status = failf(r, "'meta' must be a JSON object");
    for (int k = 0; k < N_META; k++)
        if (!m->present[k] || !m->numeric[k]) m->value[k] = NAN;
    free(text);
    return status;
}

static int check_meta(npz_reader *r, const meta_fields *m) {
    for (int k = M_V_REF; k <= M_SPAN; k++) {
        if (!m->present[k]) return failf(r, "'meta' lacks the field '%s'", meta_names[k]);
        if (!m->numeric[k]) return failf(r, "meta field '%s' is not a number: %s", meta_names[k], m->quoted[k]);
        if (!(isfinite(m->value[k]) && m->value[k] > 0.0))
            return failf(r, "meta field '%s' must be positive and finite, got %.17g", meta_names[k], m->value[k]);
    }
    return 0;
}

/* ================================================================== the table */
static void reader_close(npz_reader *r) {
    for (int k = 0; k < N_KEYS; k++) {
        free(r->comp[k]);
        if (r->found[k]) free(r->entry[k].name);
    }
    if (r->f) fclose(r->f);
}

static int reader_open(npz_reader *r, const char *path, char *err, size_t err_size) {
    memset(r, 0, sizeof *r);
    r->path = path;
    r->err = err;
    r->err_size = err_size;
    r->f = fopen(path, "rb");
    if (r->f == NULL) return failf(r, "cannot open it (no such file, or not readable)");
    long end = -1;
    if (fseek(r->f, 0, SEEK_END) == 0) end = ftell(r->f);
    if (end < 0) return failf(r, "cannot read it (not a regular file?)");
    r->file_size = (uint64_t)end;
    if (read_directory(r) != 0) return -1;
    /* every entry numpy would load is opened (its .npy header checked), the contract's keys first */
    for (int k = 0; k < N_KEYS; k++)
        if (r->found[k] && open_entry(r, k) != 0) return -1;
    char missing[256] = "";
    for (int k = 0; k < N_TABLE_KEYS; k++)
        if (!r->found[k]) snprintf(missing + strlen(missing), sizeof missing - strlen(missing), "%s%s",
                                   missing[0] ? ", " : "", key_names[k]);
    if (missing[0]) return failf(r, "missing key(s) %s", missing);
    return 0;
}

int aw_npz_peek(const char *path, double *V_ref_mps, double *span_m, char *err, size_t err_size) {
    npz_reader r;
    meta_fields m;
    int status = reader_open(&r, path, err, err_size);
    if (status == 0) status = read_meta(&r, &m);
    if (status == 0) status = check_meta(&r, &m);
    if (status == 0) {
        *V_ref_mps = m.value[M_V_REF];
        *span_m = m.value[M_SPAN];
    }
    reader_close(&r);
    return status;
}

/* one float entry whole, as doubles in *out (n values) */
static int read_doubles(npz_reader *r, int k, double **out) {
    unsigned char *data;
    *out = NULL;
    if (entry_data(r, k, &data) != 0) { free(data); return -1; }
    const npy_header *h = &r->npy[k];
    *out = malloc(sizeof(double) * (h->count ? (size_t)h->count : 1));
    if (*out == NULL) { free(data); return failf(r, "out of memory"); }
    for (size_t i = 0; i < h->count; i++) (*out)[i] = float_at(h, data + h->data_offset, i);
    free(data);
    return 0;
}

static int shape_is(const npy_header *h, int ndim, const uint64_t *shape) {
    if (h->ndim != ndim) return 0;
    for (int i = 0; i < ndim; i++) if (h->shape[i] != shape[i]) return 0;
    return 1;
}

/* The landmark record (landmarks.py's _from_arrays, then what the .awt reader checks); 0 with
 * t->n_lm 0 and the reason when the table has none or a broken one (the FMU then warns). */
static int read_landmarks(npz_reader *r, aw_table *t) {
    const char *reason = NULL;
    char why[1200];
    int all = 1, any = 0;
    for (int k = K_LM_X; k <= K_LM_SHEET; k++) { all &= r->found[k]; any |= r->found[k]; }
    if (!all) {
        snprintf(why, sizeof why, "the table %s %s (keys landmark_*, which 'aarwake regenerate' writes), and the native "
                 "FMU cannot compute one from the segments; for the distances and single_point_trusted convert it with "
                 "'aarwake export-table %s -o TABLE.awt', which computes them (where the table has a marched wake), "
                 "and give that file", r->path,
                 any ? "has only some of the landmark record's keys" : "carries no landmark record", r->path);
        reason = why;
    } else {
        const npy_header *x = &r->npy[K_LM_X], *tip = &r->npy[K_LM_TIP], *kink = &r->npy[K_LM_KINK];
        const npy_header *sheet = &r->npy[K_LM_SHEET];
        for (int k = K_LM_X; k <= K_LM_SHEET; k++)
            if (need_floats(r, k) != 0) return -1;
        int ok = x->ndim == 1;
        uint64_t n = ok ? x->shape[0] : 0, pair[3] = {n, 2, 2};
        ok = ok && n >= 2 && n <= NPZ_MAX_AXIS_POINTS && shape_is(tip, 3, pair) && shape_is(kink, 3, pair)
             && sheet->ndim == 3 && sheet->shape[0] == n && sheet->shape[1] >= 3 && sheet->shape[1] <= NPZ_MAX_AXIS_POINTS
             && sheet->shape[2] == 2 && n * sheet->shape[1] <= NPZ_MAX_NODES;
        double *lx = NULL, *ltip = NULL, *lkink = NULL, *lsheet = NULL;
        if (ok && (read_doubles(r, K_LM_X, &lx) || read_doubles(r, K_LM_TIP, &ltip) || read_doubles(r, K_LM_KINK, &lkink)
                   || read_doubles(r, K_LM_SHEET, &lsheet))) {
            free(lx); free(ltip); free(lkink); free(lsheet);
            return -1;
        }
        size_t nf = ok ? (size_t)sheet->shape[1] : 0;
        int increasing = 1, finite = 1, stations_finite = 1;
        for (size_t k = 0; ok && k < n; k++) {
            if (k > 0 && !(lx[k] > lx[k - 1])) increasing = 0;
            stations_finite &= isfinite(lx[k]) != 0;
            for (int c = 0; c < 4; c++) finite &= isfinite(ltip[4 * k + c]) != 0;
            for (size_t c = 0; c < 2 * nf; c++) finite &= isfinite(lsheet[2 * nf * k + c]) != 0;
        }
        if (ok && increasing && finite && !stations_finite) {
            /* landmarks.py takes infinite stations that increase; the .awt reader then refuses the table */
            free(lx); free(ltip); free(lkink); free(lsheet);
            return failf(r, "the landmark record has non-finite tip or sheet points or stations that do not increase "
                         "(re-export the table with 'aarwake export-table')");
        }
        if (!(ok && increasing && finite)) {
            snprintf(why, sizeof why, "%s: the landmark keys landmark_x_m, landmark_tip_yz_m, landmark_kink_yz_m, "
                     "landmark_sheet_yz_m break docs/table_format.md's shapes; remove them and convert the table with "
                     "'aarwake export-table' (which computes them), or regenerate the table", r->path);
            reason = why;
        } else {
            size_t m = 4 + nf;
            t->n_lm = (int)n;
            t->n_f = (int)nf;
            t->lm_x = lx;
            t->lm_points = malloc(sizeof(double) * 2 * m * n);
            lx = NULL;
            if (t->lm_points == NULL) {
                free(ltip); free(lkink); free(lsheet);
                return failf(r, "out of memory");
            }
            for (size_t k = 0; k < n; k++) {
                double *row = t->lm_points + 2 * m * k;
                for (int c = 0; c < 4; c++) {
                    row[c] = ltip[4 * k + c];
                    row[4 + c] = lkink[4 * k + c];
                }
                memcpy(row + 8, lsheet + 2 * nf * k, sizeof(double) * 2 * nf);
            }
            if (aw_landmarks_prepare(t) != 0) { /* the kink's presence and the boxes, as the .awt reader */
                free(ltip); free(lkink); free(lsheet);
                return failf(r, "out of memory");
            }
        }
        free(lx); free(ltip); free(lkink); free(lsheet);
    }
    /* the reason as export_table stores it: at most 2000 bytes, cut at a character boundary */
    const char *text = reason ? reason : "";
    size_t n = strlen(text);
    if (n > 2000) { n = 2000; while (n > 0 && ((unsigned char)text[n] & 0xC0) == 0x80) n--; }
    t->no_landmarks_reason = malloc(n + 1);
    if (t->no_landmarks_reason == NULL) return failf(r, "out of memory");
    memcpy(t->no_landmarks_reason, text, n);
    t->no_landmarks_reason[n] = '\0';
    return 0;
}

static int load(npz_reader *r, aw_table *t) {
    meta_fields m;
    if (read_meta(r, &m) != 0) return -1;
    /* table.py's WakeTable.validate, in its order */
    for (int k = 0; k < 3; k++) {
        const npy_header *h = &r->npy[k];
        char shape[256];
        shape_text(h, shape, sizeof shape);
        if (need_floats(r, k) != 0) return -1;
        if (h->ndim != 1 || h->shape[0] < 2)
            return failf(r, "grid axis '%s' must be 1-D with at least 2 points, got shape %s", key_names[k], shape);
        if (h->shape[0] > NPZ_MAX_AXIS_POINTS)
            return failf(r, "grid axis '%s' has %llu points, must have 2 to %u", key_names[k],
                         (unsigned long long)h->shape[0], NPZ_MAX_AXIS_POINTS);
        if (read_doubles(r, k, &t->axis[k]) != 0) return -1;
        t->n[k] = (int)h->shape[0];
        const char *problem = aw_axis_problem(t->axis[k], t->n[k]);
        if (problem != NULL) return failf(r, "grid axis '%s' %s", key_names[k], problem);
    }
    uint64_t nodes = (uint64_t)t->n[0] * (uint64_t)t->n[1] * (uint64_t)t->n[2];
    if (nodes > NPZ_MAX_NODES) return failf(r, "grid has more than 1e8 nodes");
    const npy_header *vel = &r->npy[K_VEL], *grad = &r->npy[K_GRAD];
    uint64_t want_vel[4] = {(uint64_t)t->n[0], (uint64_t)t->n[1], (uint64_t)t->n[2], 3};
    uint64_t want_grad[5] = {(uint64_t)t->n[0], (uint64_t)t->n[1], (uint64_t)t->n[2], 3, 3};
    char got[256];
    if (!shape_is(vel, 4, want_vel)) {
        shape_text(vel, got, sizeof got);
        return failf(r, "'vel' has shape %s, expected (%d, %d, %d, 3) from the grid", got, t->n[0], t->n[1], t->n[2]);
    }
    if (!shape_is(grad, 5, want_grad)) {
        shape_text(grad, got, sizeof got);
        return failf(r, "'grad' has shape %s, expected (%d, %d, %d, 3, 3) from the grid", got, t->n[0], t->n[1], t->n[2]);
    }
    if (need_floats(r, K_VEL) != 0 || need_floats(r, K_GRAD) != 0) return -1;
    unsigned char *vel_data = NULL, *grad_data = NULL;
    if (entry_data(r, K_VEL, &vel_data) != 0 || entry_data(r, K_GRAD, &grad_data) != 0) {
        free(vel_data);
        free(grad_data);
        return -1;
    }
    /* _table_bytes: float32 in memory if both are float32, else float64 (a float32 one widened exactly) */
    size_t n_nodes = (size_t)nodes, bad_vel = 0, bad_grad = 0;
    const unsigned char *v = vel_data + vel->data_offset, *g = grad_data + grad->data_offset;
    if (vel->itemsize == 4 && grad->itemsize == 4) t->values32 = malloc(sizeof(float) * n_nodes * AW_NODE_VALUES);
    else t->values64 = malloc(sizeof(double) * n_nodes * AW_NODE_VALUES);
    if (t->values32 == NULL && t->values64 == NULL) {
        free(vel_data);
        free(grad_data);
        return failf(r, "out of memory for a grid of %llu nodes", (unsigned long long)nodes);
    }
    for (size_t node = 0; node < n_nodes; node++) {
        for (int c = 0; c < 3; c++) {
            double x = float_at(vel, v, node * 3 + (size_t)c);
            bad_vel += !isfinite(x);
            if (t->values32) t->values32[node * AW_NODE_VALUES + (size_t)c] = (float)x;
            else t->values64[node * AW_NODE_VALUES + (size_t)c] = x;
        }
        for (int c = 0; c < 9; c++) {
            double x = float_at(grad, g, node * 9 + (size_t)c);
            bad_grad += !isfinite(x);
            if (t->values32) t->values32[node * AW_NODE_VALUES + 3 + (size_t)c] = (float)x;
            else t->values64[node * AW_NODE_VALUES + 3 + (size_t)c] = x;
        }
    }
    free(vel_data);
    free(grad_data);
    if (bad_vel || bad_grad) return failf(r, bad_vel ? "'vel' has non-finite values" : "'grad' has non-finite values");
    /* segments and gamma: their shapes only (the FMU does not use them; their data is not inflated) */
    const npy_header *seg = &r->npy[K_SEGMENTS], *gamma = &r->npy[K_GAMMA];
    if (seg->ndim != 3 || seg->shape[1] != 2 || seg->shape[2] != 3) {
        shape_text(seg, got, sizeof got);
        return failf(r, "'segments' has shape %s, expected (N, 2, 3)", got);
    }
    if (gamma->ndim != 1 || gamma->shape[0] != seg->shape[0]) {
        shape_text(gamma, got, sizeof got);
        return failf(r, "'gamma' has shape %s, expected (%llu,) to match 'segments'", got, (unsigned long long)seg->shape[0]);
    }
    if (check_meta(r, &m) != 0) return -1;
    if (read_landmarks(r, t) != 0) return -1;
    /* the region rule and the span-ratio limit: the FMU build's (trust_regions.py), as the .awt's */
    static const double rule[4 * AW_RULE_PLANES] = AW_RULE;
    t->rule = malloc(sizeof rule);
    if (t->rule == NULL) return failf(r, "out of memory");
    memcpy(t->rule, rule, sizeof rule);
    t->n_rule = AW_RULE_PLANES;
    t->span_ratio_limit = AW_SPAN_RATIO_LIMIT;
    t->V_ref_mps = m.value[M_V_REF];
    t->span_m = m.value[M_SPAN];
    t->mach = m.value[M_MACH];
    t->CL = m.value[M_CL];
    return 0;
}

int aw_npz_load(const char *path, aw_table *t, char *err, size_t err_size) {
    npz_reader r;
    memset(t, 0, sizeof *t);
    int status = reader_open(&r, path, err, err_size);
    if (status == 0) status = load(&r, t);
    reader_close(&r);
    if (status != 0) aw_table_free(t);
    return status;
}
