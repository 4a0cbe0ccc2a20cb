/* aarwake native FMU: the embedded wake table, loaded once per file and shared by the instances.
 *
 * Every instance of this binary whose `table` parameter is empty uses the FMU's embedded table
 * (resources/wake_table.awt, 8.3 MB in memory for the shipped one); they hold one read-only copy
 * between them instead of one each. Thread-safe: instances may acquire and release from any
 * threads at once. An instance given its own table file loads its own copy (aw_table_load).
 */
#ifndef AARWAKE_TABLE_CACHE_H
#define AARWAKE_TABLE_CACHE_H

#include "aarwake_model.h"

/* The table at path, shared: the copy already loaded from the same file if there is one, else
 * loaded now. NULL on failure, with err as aw_table_load's ("wake table PATH: problem"),
 * nothing kept. Each successful call is matched by one aw_shared_table_release. */
const aw_table *aw_shared_table_acquire(const char *path, char *err, size_t err_size);

/* Let go of a copy aw_shared_table_acquire gave; the last holder's release frees it. NULL: nothing. */
void aw_shared_table_release(const aw_table *t);

#ifdef AW_TEST_HOOKS
/* the copies loaded now and the holds on them, all together: a test build only (the C host's
 * share mode reads them through the binary's AARWakeNative_sharedTableCounts) */
void aw_shared_table_counts(int *copies, int *users);
#endif

#endif
