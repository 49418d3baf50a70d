//! Benchmark of the tapping engine: collisions per second during settles, seconds per tap, and
//! the per-tap record, for N disks of type A or B at intensity ξ. Prints one line per tap and a
//! summary (machine-readable `key=value`).
//!
//! Usage: `bench_tapping [a|b] [N] [xi_percent] [taps] [seed] [rules] [max_collisions]`
//! (defaults: a 1000 3 10 1 engine 1e8).
//!
//! Times are wall-clock per tap and, for the summary, also the process's CPU time (user +
//! system, from /proc/self/stat, 10 ms resolution), which other load on the machine disturbs
//! much less than the wall clock.

use std::time::Instant;
use worker::models::tapping::Replica;

#[path = "support/tap_bench.rs"]
mod tap_bench;
use tap_bench::cpu_seconds;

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
    let start = Instant::now();
    let (mut replica, first) = Replica::new(&p, xi, &mut rng).expect("initial packing");
    let t0 = start.elapsed().as_secs_f64();
    println!(
        "initial: time={t0:.3}s collisions_total={} density={:.4} height={:.4} {:?}",
        replica.total_collisions(),
        first.density,
        first.height,
        first
    );
    let mut coll = 0u64;
    let mut secs = 0.0;
    let cpu0 = cpu_seconds();
    for k in 1..=taps {
        let s = Instant::now();
        let r = replica.tap(&p, xi, &mut rng).expect("tap");
        let dt = s.elapsed().as_secs_f64();
        coll += r.counters.collisions;
        secs += dt;
        println!(
            "tap={k} time={dt:.4}s collisions={} rate={:.3e}/s density={:.4} global={:.4} height={:.4} speed={} rate_stop={} lift_stop={} cap={} lifts={} overlap={:.2e}",
            r.counters.collisions,
            r.counters.collisions as f64 / dt,
            r.density,
            r.global_density,
            r.height,
            r.counters.stopped_by_speed,
            r.counters.stopped_by_rate,
            r.counters.stopped_by_lift,
            r.counters.stopped_by_cap,
            r.counters.lifts,
            r.max_overlap
        );
    }
    let cpu = cpu_seconds() - cpu0;
    println!(
        "summary cpu_seconds_per_tap={:.4} cpu_collisions_per_second={:.4e} type={kind} rules={rules} N={n} xi={xi_percent}% taps={taps} seconds_per_tap={:.4} collisions_per_tap={:.0} collisions_per_second={:.4e} taps_per_hour={:.0}",
        cpu / taps as f64,
        coll as f64 / cpu,
        secs / taps as f64,
        coll as f64 / taps as f64,
        coll as f64 / secs,
        3600.0 * taps as f64 / secs
    );
}
