//! Opt-in tuning of glibc's allocator for repeated sampling calls.
//!
//! One compact JMID call on 100 joint samples × 3 humans allocates activations of 3,600
//! tokens (≥ 128 KiB each). glibc's defaults return such buffers to the kernel on `free`
//! (they are above the dynamic mmap threshold, or trimmed off the top of the heap), so the
//! next operation page-faults them in again: about 15 % of a call in `perf`
//! (docs/jmid.md, "Sampling cost"). [`retain_freed_memory`] keeps freed memory in the
//! process instead. It changes process-wide allocator settings, so the library never
//! calls it by itself: binaries that sample in a loop (a planner, the benchmarks, the
//! command-line tool) opt in once at start-up.

/// Largest mmap threshold glibc accepts on 64-bit targets (half of `HEAP_MAX_SIZE`), B.
pub const MMAP_THRESHOLD_BYTES: i32 = 32 << 20;
/// Extra memory requested from the kernel whenever the heap grows, B.
pub const TOP_PAD_BYTES: i32 = 256 << 20;
/// Free memory at the top of the heap kept before trimming, B (never trim in practice).
pub const TRIM_THRESHOLD_BYTES: i32 = i32::MAX;

/// Makes glibc keep freed memory for reuse: allocations up to
/// [`MMAP_THRESHOLD_BYTES`] come from the heap (a fixed threshold, which also turns off
/// glibc's dynamic adjustment), the heap grows by at least [`TOP_PAD_BYTES`] and is not
/// trimmed below [`TRIM_THRESHOLD_BYTES`] of free space. This is the same as running
/// with `GLIBC_TUNABLES=glibc.malloc.trim_threshold=…:glibc.malloc.mmap_threshold=…:
/// glibc.malloc.top_pad=…`, set from inside the program.
///
/// Returns `true` when every setting was accepted, `false` on other C libraries (where
/// nothing is changed) or when glibc refused one of them. The cost is resident memory:
/// the process keeps its peak heap (tens of MB for the compact preset).
pub fn retain_freed_memory() -> bool {
    imp::retain_freed_memory()
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod imp {
    use super::{MMAP_THRESHOLD_BYTES, TOP_PAD_BYTES, TRIM_THRESHOLD_BYTES};

    pub fn retain_freed_memory() -> bool {
        let settings = [
            (libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES),
            (libc::M_TOP_PAD, TOP_PAD_BYTES),
            (libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES),
        ];
        settings.iter().fold(true, |ok, &(param, value)| {
            // SAFETY: `mallopt` only stores allocator parameters; glibc validates them
            // and returns 0 for a value it refuses.
            let accepted = unsafe { libc::mallopt(param, value) } == 1;
            ok && accepted
        })
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
mod imp {
    pub fn retain_freed_memory() -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_accepts_the_settings_and_allocation_still_works() {
        let applied = retain_freed_memory();
        if cfg!(all(target_os = "linux", target_env = "gnu")) {
            assert!(applied, "glibc refused a mallopt setting");
        } else {
            assert!(!applied);
        }
        // Large buffers below the threshold are allocated, written and freed repeatedly.
        for n in [1usize << 17, 1 << 20, 8 << 20] {
            let v = vec![1u8; n];
            assert_eq!(v.iter().map(|&b| b as usize).sum::<usize>(), n);
        }
    }
}
