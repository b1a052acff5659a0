//! CPU time of the process (not wall time, which the other jobs of a
//! shared machine inflate), for the `examples/*_cpu_time.rs` measurements.

/// CPU seconds used by this process so far (`CLOCK_PROCESS_CPUTIME_ID`).
pub fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Runs `f` 10 times; prints and returns the best CPU time [s] (and prints
/// the best wall time beside it).
pub fn best(label: &str, f: &mut dyn FnMut()) -> f64 {
    let (mut b, mut wall) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..10 {
        let (c0, w0) = (cpu_seconds(), std::time::Instant::now());
        f();
        b = b.min(cpu_seconds() - c0);
        wall = wall.min(w0.elapsed().as_secs_f64());
    }
    println!("{label}: {:.2} ms CPU, {:.2} ms wall (best of 10 each)", b * 1e3, wall * 1e3);
    b
}
