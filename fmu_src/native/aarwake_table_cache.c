/* aarwake native FMU: one shared, read-only copy of the embedded wake table per file.
 *
 * See aarwake_table_cache.h. The one piece of global mutable state of the FMU: the list of
 * loaded copies, each with the number of instances holding it, guarded by one mutex (a pthread
 * mutex on POSIX, an SRWLOCK on Windows; both statically initialised, so there is nothing to set
 * up or tear down when the library is loaded or unloaded). A copy is loaded by the first
 * instance that needs it, under the mutex (an instance initialising at the same time waits the
 * few milliseconds and then shares it), and freed by the last one that lets it go. A copy is
 * found by its file's resolved path and identity (device and inode), size, and modification and
 * status-change times to the nanosecond where the file system keeps them: two FMU folders in
 * one process never share, nor does a file rewritten on disk (even within the same second, at
 * the same size) with a copy of the old one. The file is stat'ed before and after it is read, so
 * a copy read while the file changed is not kept.
 */
#ifndef _WIN32
#define _XOPEN_SOURCE 700 /* POSIX.1-2008 with XSI: realpath, stat, pthread */
#endif
#include "aarwake_table_cache.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#ifdef _WIN32
#include <windows.h>
static SRWLOCK cache_lock = SRWLOCK_INIT;
#define AW_LOCK() AcquireSRWLockExclusive(&cache_lock)
#define AW_UNLOCK() ReleaseSRWLockExclusive(&cache_lock)
typedef struct _stat aw_stat_t;
#define aw_stat _stat
#define AW_NSEC(st, field) 0LL /* _stat keeps whole seconds */
#else
#include <pthread.h>
static pthread_mutex_t cache_lock = PTHREAD_MUTEX_INITIALIZER;
#define AW_LOCK() pthread_mutex_lock(&cache_lock)
#define AW_UNLOCK() pthread_mutex_unlock(&cache_lock)
typedef struct stat aw_stat_t;
#define aw_stat stat
#ifdef __APPLE__
#define AW_NSEC(st, field) ((long long)(st).st_##field##timespec.tv_nsec)
#else
#define AW_NSEC(st, field) ((long long)(st).st_##field##tim.tv_nsec) /* POSIX.1-2008 */
#endif
#endif

/* what tells one version of a file from another: equal keys, the same bytes */
typedef struct {
    long long dev, ino, size, mtime_s, mtime_ns, ctime_s, ctime_ns;
} aw_file_key;

static aw_file_key file_key(const aw_stat_t *st) {
    aw_file_key k;
    k.dev = (long long)st->st_dev;
    k.ino = (long long)st->st_ino;
    k.size = (long long)st->st_size;
    k.mtime_s = (long long)st->st_mtime;
    k.mtime_ns = AW_NSEC(*st, m);
    k.ctime_s = (long long)st->st_ctime;
    k.ctime_ns = AW_NSEC(*st, c);
    return k;
}

static int same_key(const aw_file_key *a, const aw_file_key *b) {
    return a->dev == b->dev && a->ino == b->ino && a->size == b->size && a->mtime_s == b->mtime_s
           && a->mtime_ns == b->mtime_ns && a->ctime_s == b->ctime_s && a->ctime_ns == b->ctime_ns;
}

typedef struct aw_cached {
    struct aw_cached *next;
    char *resolved_path;
    aw_file_key key;
    int users;
    aw_table table;
} aw_cached;

static aw_cached *cache_head; /* guarded by cache_lock */

/* the file's absolute path with links and "." / ".." resolved (malloc'd), NULL if it has none */
static char *resolve(const char *path) {
#ifdef _WIN32
    return _fullpath(NULL, path, 0);
#else
    return realpath(path, NULL);
#endif
}

const aw_table *aw_shared_table_acquire(const char *path, char *err, size_t err_size) {
    char *resolved = resolve(path);
    aw_stat_t st;
    if (resolved == NULL || aw_stat(resolved, &st) != 0) {
        /* no such file (or no path for it): aw_table_load names the problem */
        free(resolved);
        aw_table bad;
        if (aw_table_load(path, &bad, err, err_size) == 0) {
            aw_table_free(&bad);
            snprintf(err, err_size, "wake table %s: cannot find its absolute path", path);
        }
        return NULL;
    }
    aw_file_key key = file_key(&st);
    AW_LOCK();
    aw_cached *c = cache_head;
    while (c != NULL && !(strcmp(c->resolved_path, resolved) == 0 && same_key(&c->key, &key)))
        c = c->next;
    if (c != NULL) {
        c->users++;
        free(resolved);
    } else {
        c = calloc(1, sizeof *c);
        if (c == NULL) {
            snprintf(err, err_size, "wake table %s: out of memory", path);
            free(resolved);
        } else if (aw_table_load(path, &c->table, err, err_size) != 0) {
            free(c);
            free(resolved);
            c = NULL;
        } else {
            aw_stat_t after;
            int unchanged = aw_stat(resolved, &after) == 0;
            if (unchanged) {
                aw_file_key key_after = file_key(&after);
                unchanged = same_key(&key, &key_after);
            }
            if (!unchanged) {
                /* what was read may mix two versions of the file: neither kept nor used */
                snprintf(err, err_size, "wake table %s: the file changed while it was being read", path);
                aw_table_free(&c->table);
                free(c);
                free(resolved);
                c = NULL;
            } else {
                c->resolved_path = resolved;
                c->key = key;
                c->users = 1;
                c->next = cache_head;
                cache_head = c;
            }
        }
    }
    AW_UNLOCK();
    return c != NULL ? &c->table : NULL;
}

void aw_shared_table_release(const aw_table *t) {
    if (t == NULL) return;
    aw_cached *gone = NULL;
    AW_LOCK();
    for (aw_cached **at = &cache_head; *at != NULL; at = &(*at)->next) {
        if (&(*at)->table == t) {
            if (--(*at)->users == 0) {
                gone = *at;
                *at = gone->next;
            }
            break;
        }
    }
    AW_UNLOCK();
    if (gone != NULL) { /* no instance holds it: freed outside the lock */
        aw_table_free(&gone->table);
        free(gone->resolved_path);
        free(gone);
    }
}

#ifdef AW_TEST_HOOKS
void aw_shared_table_counts(int *copies, int *users) {
    int n = 0, u = 0;
    AW_LOCK();
    for (const aw_cached *c = cache_head; c != NULL; c = c->next) {
        n++;
        u += c->users;
    }
    AW_UNLOCK();
    *copies = n;
    *users = u;
}
#endif
