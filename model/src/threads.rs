//! The process's threads. candle 0.11 runs its elementwise kernels on a barrier pool whose
//! workers spin between operations; here the heavy passes are matrix multiplies (rayon) and our
//! own rayon operations, so a spinning worker only takes a core away from them (with 2 threads,
//! inference ran at about half speed). Programs call `quiet_candle_pool` first thing in `main`.

/// Runs candle's elementwise kernels on the calling thread (`CANDLE_NUM_THREADS=1`) unless the
/// variable is set already. Call before any other thread starts and before the first candle
/// operation (the pool is sized once); the matrix multiplies keep `RAYON_NUM_THREADS` threads.
pub fn quiet_candle_pool() {
    if std::env::var_os("CANDLE_NUM_THREADS").is_none() {
        std::env::set_var("CANDLE_NUM_THREADS", "1");
    }
}

/// The CPU seconds (user + system) this process has used so far, from /proc/self/stat (Linux;
/// 0 elsewhere): on a shared machine, work per CPU second is steadier than per wall second.
pub fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // The command name (which may hold spaces) ends with the last ')'; utime and stime are the
    // 12th and 13th fields after it, in clock ticks (100 per second on Linux).
    let rest = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}
