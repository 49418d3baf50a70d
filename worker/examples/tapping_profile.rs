//! Where a settle's events go: counts events by kind (moving pair, against a stopped disk,
//! floor, wall, cell crossing, stale) and zero-time collisions, for one tap of N = 1000.
//!
//! Usage: `tapping_profile [a|b] [xi_percent] [taps_before] [seed]`.

use worker::models::tapping::engine::{Engine, EngineConfig, Partner};
use worker::models::tapping::{Replica, TapParameters, WIDTH};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(String::as_str).unwrap_or("a");
    let xi: f64 = args.get(2).map_or(3.0, |s| s.parse().expect("xi")) / 100.0;
    let before: u64 = args.get(3).map_or(2, |s| s.parse().expect("taps"));
    let seed: u64 = args.get(4).map_or(1, |s| s.parse().expect("seed"));
    let p = if kind == "b" {
        TapParameters::type_b()
    } else {
        TapParameters::type_a()
    };
    let mut rng = proto::seed::realization_rng(seed, 0x7a9, 0);
    let (mut replica, _) = Replica::new(&p, xi, &mut rng).expect("initial");
    for _ in 0..before {
        replica.tap(&p, xi, &mut rng).expect("tap");
    }
    // One more tap by hand, through the engine, counting events.
    let d = replica.diameter();
    let n = p.disks;
    let mean_y = replica.disks().iter().map(|q| q[1]).sum::<f64>() / n as f64;
    let v_t = (2.0 * xi * mean_y).sqrt();
    let mut pos = replica.disks().to_vec();
    let mut vel = Vec::new();
    let mut spins = Vec::new();
    let w_t = (2.0 * xi * mean_y / (0.5 * 0.25 * d * d)).sqrt();
    use worker::uniform::half_open01;
    for q in &mut pos {
        let vx = (4.0 * half_open01(&mut rng) - 2.0) * v_t;
        let vy = if q[1] < d {
            10.0 * xi + v_t
        } else {
            (4.0 * half_open01(&mut rng) - 2.0) * v_t
        };
        let w = (4.0 * half_open01(&mut rng) - 2.0) * w_t;
        q[1] *= 1.0 + xi;
        vel.push([vx, vy]);
        spins.push(w);
    }
    let cfg = EngineConfig {
        diameter: d,
        width: WIDTH,
        gravity: 1.0,
        ceiling: None,
        grid_height: 1.0,
        material: p.material(),
        stopping: Some(p.stopping_rules()),
    };
    let mut e = Engine::new(cfg, &pos, &vel, &spins);
    let (mut pair, mut stopped, mut floor, mut wall, mut cross, mut stale, mut zero) =
        (0u64, 0u64, 0u64, 0u64, 0u64, 0u64, 0u64);
    let mut last_t = 0.0;
    let mut quartiles = [0u64; 4];
    let mut moving_hist = Vec::new();
    let mut per_disk = vec![0u64; n];
    while let Some(ev) = e.step() {
        if ev.stale {
            stale += 1;
            continue;
        }
        let is_collision = match ev.partner {
            Partner::Disk(j) => {
                if e.is_stopped(j as usize) {
                    stopped += 1
                } else {
                    pair += 1
                };
                true
            }
            Partner::Floor => {
                floor += 1;
                true
            }
            Partner::LeftWall | Partner::RightWall => {
                wall += 1;
                true
            }
            _ => {
                cross += 1;
                false
            }
        };
        if is_collision {
            per_disk[ev.disk as usize] += 1;
            if let Partner::Disk(j) = ev.partner {
                per_disk[j as usize] += 1;
            }
            if ev.time == last_t {
                zero += 1;
            }
            last_t = ev.time;
            let m = e.moving();
            quartiles[((n - m) * 4 / (n + 1)).min(3)] += 1;
            if e.counters().collisions.is_multiple_of(20000) {
                moving_hist.push((e.counters().collisions, m, ev.time));
            }
        }
    }
    let c = e.counters();
    println!(
        "collisions={} pair={pair} stopped={stopped} floor={floor} wall={wall} crossings={cross} stale={stale} zero_dt={zero}",
        c.collisions
    );
    println!(
        "collisions while stopped fraction in quarters [0-25%,25-50,50-75,75-100]: {quartiles:?}"
    );
    println!("counters {c:?} settle_time={}", e.now());
    let mut sorted = per_disk.clone();
    sorted.sort_unstable_by(|a, b| b.cmp(a));
    let total: u64 = sorted.iter().sum();
    println!(
        "disk-collision share of the top 1%, 10%, 50% of disks: {:.3} {:.3} {:.3}; max {}, median {}",
        sorted[..n / 100].iter().sum::<u64>() as f64 / total as f64,
        sorted[..n / 10].iter().sum::<u64>() as f64 / total as f64,
        sorted[..n / 2].iter().sum::<u64>() as f64 / total as f64,
        sorted[0],
        sorted[n / 2]
    );
    for (k, m, t) in moving_hist {
        println!("  after {k} collisions: {m} moving, t={t:.4}");
    }
}
