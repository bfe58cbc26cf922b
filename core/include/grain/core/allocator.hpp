// Process-wide allocator settings for grain's programs (the tool and the benchmarks; never set by the library), and
// the return of freed memory between phases.
#pragma once

namespace grain {

/// Keeps freed heap memory for reuse instead of handing it back to the kernel after every large free. Each
/// region's placement search and each tile's scratch allocate and free buffers of a few hundred KB to a few MB; by
/// default glibc unmaps or trims those at once, and every next call page-faults them in again (on a virtual
/// machine a page fault costs microseconds: a quarter of a small region's search). Up to 32 MB of free memory
/// per malloc arena stays mapped (counted in RSS; a few arenas on a few cores), and only blocks of 16 MB and
/// more get their own mapping. Call once at the start of main, before threads start. No effect off glibc.
void keep_freed_memory_for_reuse();

/// Puts the heap on transparent huge pages where the kernel gives them on request (THP mode `madvise`): glibc then
/// asks for them on the memory it maps (tunable glibc.malloc.hugetlb=1), and touching fresh memory costs one page
/// fault per 2 MiB instead of per 4 KiB (on a virtual machine a fault costs microseconds: counter_mm's run spent a
/// tenth of its time in them). glibc reads tunables only when a program starts, so this starts the program again,
/// once, with the tunable added to GLIBC_TUNABLES (the user's own tunables kept), through /proc/self/exe and the same
/// arguments. Returns (doing nothing) when the tunable is already set, GRAIN_HUGE_PAGES=0 is set, the kernel's mode
/// is not `madvise` (`always` already gives huge pages; `never` none), off Linux and glibc, in a sanitizer build
/// (its allocator is not glibc's), or when the new start fails. Call first in main, before threads start or output
/// is written.
void restart_with_huge_pages(char** argv);
/// Whether this build restarts at all (glibc 2.35 or later on Linux, not a sanitizer build); the environment and
/// the kernel's mode decide the rest.
bool restarts_for_huge_pages();

/// What main of the tool and of the benchmarks calls first: restart_with_huge_pages(argv), then
/// keep_freed_memory_for_reuse().
void set_up_process_allocator(char** argv);

/// Hands the free pages inside the heap back to the kernel (glibc's malloc_trim): for a stage that has just freed
/// per-tile memory (a dropped tile cache) and goes on to tables of another shape, which would fragment around it.
/// Safe from the library at any time; costs a walk of the free lists. No effect off glibc.
void release_freed_memory();

}  // namespace grain
