//! The `adaptone` command line: a thin layer over the library.
//!
//! Exit status: 0 ok, 1 processing error (unreadable input, failed write),
//! 2 bad configuration or arguments, 130 interrupted.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    keep_freed_frames();
    cli::main()
}

/// Frames are large (25 MB at 1080p in linear light) and allocated and
/// freed on every frame by different threads. glibc's defaults hand freed
/// heap tops back to the kernel and map the largest blocks anew, so every
/// frame page-faults its buffers in again (a quarter of the CPU time of
/// reading an EXR sequence, issue 13). Keep freed memory for reuse instead:
/// blocks up to glibc's largest mmap threshold (32 MiB) come from the heap,
/// and the heap is trimmed only past 512 MiB of free top. Peak memory stays
/// the pipeline's (frames in flight), since freed blocks are reused.
///
/// And at most one malloc arena per core (glibc's default is 8 per core): a
/// frame freed by one thread is kept in the arena of the thread that
/// allocated it, and the sequence source reads every file on a new thread,
/// so with many arenas freed frames were rarely reused. An EXR DWAA
/// sequence to null peaked at 356 MiB with the defaults and 143 MiB with 2
/// arenas, at the same speed (docs/PERFORMANCE.md, seventh session). A
/// `MALLOC_ARENA_MAX` in the environment is left as it is.
fn keep_freed_frames() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let arenas = std::thread::available_parallelism().map_or(2, |n| n.get().max(2));
        let arenas = libc::c_int::try_from(arenas).unwrap_or(libc::c_int::MAX);
        // SAFETY: mallopt only sets allocator parameters; called before any
        // thread starts.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
            if std::env::var_os("MALLOC_ARENA_MAX").is_none() {
                libc::mallopt(libc::M_ARENA_MAX, arenas);
            }
        }
    }
}
