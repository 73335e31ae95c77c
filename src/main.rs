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
fn keep_freed_frames() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any
    // thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
    }
}
