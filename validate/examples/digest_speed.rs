//! CPU seconds per GiB of the digests `validate release` computes, on one core, from buffers
//! in memory (no I/O): `Sha2Pair` (interleaved where the CPU allows), `ring`'s SHA-256 and
//! SHA-512 one after the other, and each alone. Rerun (BENCHMARKS.md, `validate release`):
//! `cargo run --release -p irispath-validate --example digest_speed -- [MIB] [ROUNDS]`.

use std::time::Duration;

use irispath_validate::release::Sha2Pair;

/// CPU time of this thread.
fn thread_cpu() -> Duration {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    let ns = text.split_whitespace().next().and_then(|v| v.parse().ok());
    Duration::from_nanos(ns.unwrap_or(0))
}

fn seconds_per_gib(bytes: usize, work: impl FnOnce()) -> f64 {
    let start = thread_cpu();
    work();
    (thread_cpu() - start).as_secs_f64() / (bytes as f64 / f64::from(1u32 << 30))
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mib: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(512);
    let rounds: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(3);
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let data: Vec<u8> = (0..mib << 20)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    let piece = 1 << 20;
    println!(
        "interleaved available: {}",
        Sha2Pair::new().is_interleaved()
    );
    println!("round  pair  ring-both  ring-sha256  ring-sha512  (CPU s/GiB, 1 MiB updates)");
    for round in 0..rounds {
        let pair = seconds_per_gib(data.len(), || {
            let mut h = Sha2Pair::new();
            data.chunks(piece).for_each(|c| h.update(c));
            std::hint::black_box(h.finalize());
        });
        let ring_both = seconds_per_gib(data.len(), || {
            let mut h = Sha2Pair::separate();
            data.chunks(piece).for_each(|c| h.update(c));
            std::hint::black_box(h.finalize());
        });
        let one = |alg: &'static ring::digest::Algorithm| {
            seconds_per_gib(data.len(), || {
                let mut h = ring::digest::Context::new(alg);
                data.chunks(piece).for_each(|c| h.update(c));
                std::hint::black_box(h.finish());
            })
        };
        let sha256 = one(&ring::digest::SHA256);
        let sha512 = one(&ring::digest::SHA512);
        println!("{round:>5}  {pair:.3}  {ring_both:.3}      {sha256:.3}        {sha512:.3}");
    }
}
