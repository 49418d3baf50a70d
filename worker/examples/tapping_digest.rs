//! Bit-identity check of the tapping engine: runs the initial packing and a number of taps of
//! one replica and prints, per settle, the collision and event counts and an FNV-1a digest of
//! the bits of every disk position and of the settle time, then the process's CPU time per
//! tap. Two builds of the engine that print the same digests produced the same trajectories
//! (to the last bit of every final position).
//!
//! Usage: `tapping_digest [a|b] [N] [xi_percent] [taps] [seed] [rules]` (defaults: a 1000 3 10 1
//! engine).

use worker::models::tapping::{Replica, TapRecord};

#[path = "support/tap_bench.rs"]
mod tap_bench;
use tap_bench::cpu_seconds;

/// FNV-1a (the run digests' hash) of every disk position's bits, the settle time and the
/// largest overlap.
fn digest(replica: &Replica, r: &TapRecord) -> u64 {
    let mut h = proto::digest::Digest::default();
    for q in replica.disks() {
        h.bytes(&q[0].to_bits().to_le_bytes());
        h.bytes(&q[1].to_bits().to_le_bytes());
    }
    h.bytes(&r.settle_time.to_bits().to_le_bytes());
    h.bytes(&r.max_overlap.to_bits().to_le_bytes());
    h.finish()
}

fn main() {
    let tap_bench::TapBench {
        kind,
        params: p,
        xi,
        xi_percent,
        taps,
        mut rng,
        rules,
    } = tap_bench::from_args();
    let n = p.disks;
    let (mut replica, first) = Replica::new(&p, xi, &mut rng).expect("initial packing");
    println!(
        "settle=0 collisions={} events={} digest={:016x}",
        first.counters.collisions,
        first.counters.events,
        digest(&replica, &first)
    );
    let mut coll = 0u64;
    let cpu0 = cpu_seconds();
    for k in 1..=taps {
        let r = replica.tap(&p, xi, &mut rng).expect("tap");
        coll += r.counters.collisions;
        println!(
            "settle={k} collisions={} events={} digest={:016x}",
            r.counters.collisions,
            r.counters.events,
            digest(&replica, &r)
        );
    }
    let cpu = cpu_seconds() - cpu0;
    println!(
        "summary cpu_seconds_per_tap={:.4} cpu_collisions_per_second={:.4e} type={kind} rules={rules} N={n} xi={xi_percent}% taps={taps}",
        cpu / taps as f64,
        coll as f64 / cpu
    );
}
