//! glibc malloc settings for episode-sized tensors.
//!
//! A batched REINFORCE update allocates tensors of a few MB (`[16, 200, 128]` f32 is 1.6 MB).
//! By default glibc serves each from a fresh mmap and returns it on free, so every op pays page
//! faults and zeroing (measured ~25% of batched REINFORCE time in `../shared/notes/vectorised-runs.md`).
//! Raising the mmap threshold and keeping freed memory (trim threshold, top pad) lets those blocks
//! be reused. `PGRAD_MALLOC=default` leaves glibc alone (to measure the difference).

/// Apply the settings once at start-up; a no-op outside glibc.
pub fn tune() {
    if std::env::var("PGRAD_MALLOC").is_ok_and(|v| v == "default") {
        return;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        const M_TRIM_THRESHOLD: libc::c_int = -1;
        const M_TOP_PAD: libc::c_int = -2;
        const M_MMAP_THRESHOLD: libc::c_int = -3;
        // SAFETY: mallopt only changes allocator parameters; it is called before any thread starts.
        unsafe {
            libc::mallopt(M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(M_TRIM_THRESHOLD, 512 << 20);
            libc::mallopt(M_TOP_PAD, 64 << 20);
        }
    }
}
