//! The `engine` command: a thin shell over [`soccer_engine::cli`].

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    keep_freed_memory();
    soccer_engine::cli::main(soccer_engine::cli::Cli::parse())
}

/// Tells glibc's allocator to keep freed memory for reuse instead of handing it back to the
/// kernel. A PPO gradient step allocates and frees tens of megabytes of tensors (a 2048 × 512
/// activation is 4 MiB); by default glibc maps each such block fresh with `mmap` or trims the heap
/// top after it is freed, and every reuse then page-faults the memory back in, zeroed. Measured
/// with `perf stat engine bench ppo --learner-only --steps 20`: 377,533 → 30,855 page faults and
/// 5.66 → 4.59 CPU-seconds. Blocks up to 32 MiB (glibc's ceiling for this setting) come from the
/// heap, and up to 1 GiB of free heap top is kept.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[expect(
        unsafe_code,
        reason = "mallopt is glibc's C interface; it only changes two allocator thresholds"
    )]
    // SAFETY: mallopt takes plain integers, touches only the allocator's settings, and runs
    // before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}
