//! Bit-identity check of the tapping engine: runs the initial packing and a number of taps of
//! one replica and prints, per settle, the collision and event counts and an FNV-1a digest of
//! the bits of every disk position and of the settle time, then the process's CPU time per
//! tap. Two builds of the engine that print the same digests produced the same trajectories
//! (to the last bit of every final position).
//!
//! Usage: `tapping_digest [a|b] [N] [xi_percent] [taps] [seed]` (defaults: a 1000 3 10 1).

use worker::models::tapping::{Replica, TapParameters, TapRecord};

/// CPU time (user + system) of this process in seconds, from /proc/self/stat (Linux).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn fnv(mut h: u64, bits: u64) -> u64 {
    for b in bits.to_le_bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

fn digest(replica: &Replica, r: &TapRecord) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    for q in replica.disks() {
        h = fnv(h, q[0].to_bits());
        h = fnv(h, q[1].to_bits());
    }
    h = fnv(h, r.settle_time.to_bits());
    fnv(h, r.max_overlap.to_bits())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(String::as_str).unwrap_or("a");
    let n: usize = args.get(2).map_or(1000, |s| s.parse().expect("N"));
    let xi_percent: f64 = args.get(3).map_or(3.0, |s| s.parse().expect("xi"));
    let taps: u64 = args.get(4).map_or(10, |s| s.parse().expect("taps"));
    let seed: u64 = args.get(5).map_or(1, |s| s.parse().expect("seed"));
    let mut p = match kind {
        "a" => TapParameters::type_a(),
        "b" => TapParameters::type_b(),
        other => panic!("type {other}: a or b"),
    };
    p.disks = n;
    let xi = xi_percent / 100.0;
    let mut rng = proto::seed::realization_rng(seed, 0x7a9, 0);
    let (mut replica, first) = Replica::new(&p, xi, &mut rng).expect("initial packing");
    println!(
        "settle=0 collisions={} events={} digest={:016x}",
        first.collisions,
        first.events,
        digest(&replica, &first)
    );
    let mut coll = 0u64;
    let cpu0 = cpu_seconds();
    for k in 1..=taps {
        let r = replica.tap(&p, xi, &mut rng).expect("tap");
        coll += r.collisions;
        println!(
            "settle={k} collisions={} events={} digest={:016x}",
            r.collisions,
            r.events,
            digest(&replica, &r)
        );
    }
    let cpu = cpu_seconds() - cpu0;
    println!(
        "summary cpu_seconds_per_tap={:.4} cpu_collisions_per_second={:.4e} type={kind} N={n} taps={taps}",
        cpu / taps as f64,
        coll as f64 / cpu
    );
}
