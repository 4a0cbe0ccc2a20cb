/* aarwake native FMU: one shared, read-only copy of the embedded wake table per file.
 *
 * See aarwake_table_cache.h. The one piece of global mutable state of the FMU: the list of
 * loaded copies, each with the number of instances holding it, guarded by one mutex (a pthread
 * mutex on POSIX, an SRWLOCK on Windows; both statically initialised, so there is nothing to set
 * up or tear down when the library is loaded or unloaded). A copy is loaded by the first
 * instance that needs it, under the mutex (an instance initialising at the same time waits the
 * few milliseconds and then shares it), and freed by the last one that lets it go. A copy is
 * found by its file's resolved path, size and modification time: two FMU folders in one process
 * never share, nor does a file changed on disk with a copy of the old one.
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
#else
#include <pthread.h>
static pthread_mutex_t cache_lock = PTHREAD_MUTEX_INITIALIZER;
#define AW_LOCK() pthread_mutex_lock(&cache_lock)
#define AW_UNLOCK() pthread_mutex_unlock(&cache_lock)
typedef struct stat aw_stat_t;
#define aw_stat stat
#endif

typedef struct aw_cached {
    struct aw_cached *next;
    char *resolved_path;
    long long size, mtime;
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
    AW_LOCK();
    aw_cached *c = cache_head;
    while (c != NULL && !(strcmp(c->resolved_path, resolved) == 0 && c->size == (long long)st.st_size
                          && c->mtime == (long long)st.st_mtime))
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
            c->resolved_path = resolved;
            c->size = (long long)st.st_size;
            c->mtime = (long long)st.st_mtime;
            c->users = 1;
            c->next = cache_head;
            cache_head = c;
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
