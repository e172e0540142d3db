//! The C allocator's settings for training on the CPU, applied once per process.
//!
//! burn flex allocates a fresh buffer for every tensor it produces (a layer's activations, each
//! gradient, each Adam moment), and many of them are larger than glibc's mmap threshold (128 KiB,
//! raised dynamically up to a few MiB). glibc serves such buffers with `mmap` and returns them
//! with `munmap`, so every training step maps fresh pages and the kernel zeroes each one on its
//! first touch: a profile of the paper's IDM step (`perf record` on the `idm_train_step` bench)
//! spent 10-12 % of its samples in page faults and page clearing. Keeping those buffers on the
//! heap and the heap's top mapped lets freed memory be reused without the kernel.
//!
//! Measured (`cargo bench -p fabco-learning --bench idm_train_step`, 2-core AMD EPYC, release):
//! the paper IDM's steps/s +8 % with burn flex's default features and +20 % with `rayon`; the
//! policy network unchanged within noise. The cost: memory freed by the process stays mapped up
//! to [`TRIM_THRESHOLD_BYTES`], so the resident size stays near its peak instead of falling back.

/// Buffers up to this size come from the heap instead of their own `mmap` (glibc's largest
/// allowed value on 64-bit; larger buffers are rare here: the paper IDM's biggest weight
/// matrix is 8 MiB).
pub const MMAP_THRESHOLD_BYTES: usize = 32 * 1024 * 1024;

/// Free memory at the heap's top is returned to the system only past this size.
pub const TRIM_THRESHOLD_BYTES: usize = 1024 * 1024 * 1024;

/// What [`keep_freed_memory_for_reuse`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MallocTuning {
    /// Both settings were accepted by glibc.
    Applied,
    /// glibc refused a setting (`mallopt` returned 0); the defaults stay.
    Refused,
    /// Not a glibc target: nothing to set.
    NotGlibc,
}

/// Sets glibc's mmap and trim thresholds to [`MMAP_THRESHOLD_BYTES`] and
/// [`TRIM_THRESHOLD_BYTES`]. Process-wide: call it once at the start of `main`, before other
/// threads start (the `fabco` binary and the training benchmarks do). Settings given in the
/// environment (`GLIBC_TUNABLES=glibc.malloc.mmap_threshold=...`) are overridden.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[allow(unsafe_code)]
pub fn keep_freed_memory_for_reuse() -> MallocTuning {
    let mmap = i32::try_from(MMAP_THRESHOLD_BYTES).unwrap_or(i32::MAX);
    let trim = i32::try_from(TRIM_THRESHOLD_BYTES).unwrap_or(i32::MAX);
    // SAFETY: `mallopt` takes two plain integers and only changes the allocator's parameters
    // under its own lock; it touches no memory of ours and is valid to call at any time.
    let ok = unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, mmap) == 1 && libc::mallopt(libc::M_TRIM_THRESHOLD, trim) == 1
    };
    if ok {
        MallocTuning::Applied
    } else {
        MallocTuning::Refused
    }
}

/// Not a glibc target: the system allocator keeps its own policy.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn keep_freed_memory_for_reuse() -> MallocTuning {
    MallocTuning::NotGlibc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_accepts_the_thresholds() {
        let expected = if cfg!(all(target_os = "linux", target_env = "gnu")) {
            MallocTuning::Applied
        } else {
            MallocTuning::NotGlibc
        };
        assert_eq!(keep_freed_memory_for_reuse(), expected);
        // Allocation still works on both sides of the new threshold.
        let small = vec![1u8; 1 << 20];
        let large = vec![2u8; MMAP_THRESHOLD_BYTES + 1];
        assert_eq!(small.iter().map(|&b| usize::from(b)).sum::<usize>(), 1 << 20);
        assert_eq!(large[MMAP_THRESHOLD_BYTES], 2);
    }
}
