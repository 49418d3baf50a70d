//! Structure-analysis time per snapshot (`worker::structure::analyze`) for N = 10³ and 10⁵
//! disks, the contact count alone (what the tapping model calls every tap), and the rayon
//! throughput of `analyze_many` over many N = 10³ snapshots.
//!
//! `cargo run --release -p granular-worker --example bench_structure` (see
//! `scripts/bench/bench_structure.sh`). Packings: a triangular lattice of spacing 1.03·d in a box of
//! width 1, each centre jittered by up to ±0.01·d, 5 % vacancies (seeded ChaCha20), with
//! d = 0.01784·√(1000/N) (the tapping model's disks for N = 1000).

use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::SeedableRng;
use std::time::Instant;
use worker::structure::{
    Container, Disk, StructureParameters, analyze, analyze_many, contacts::count_contacts,
};
use worker::uniform::open01;

fn packing(n: usize, seed: u64) -> Vec<Disk> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let d = 0.01784 * (1000.0 / n as f64).sqrt();
    let a = 1.03 * d;
    let per_row = ((1.0 - 1.2 * d) / a) as usize;
    let mut v = Vec::with_capacity(n);
    let mut row = 0;
    while v.len() < n {
        for k in 0..per_row {
            if v.len() == n {
                break;
            }
            let jitter = |rng: &mut ChaCha20Rng| 0.01 * d * (2.0 * open01(rng) - 1.0);
            let x = 0.6 * d + a * (k as f64 + 0.5 * (row % 2) as f64) + jitter(&mut rng);
            let y = 0.6 * d + a * row as f64 * 3f64.sqrt() / 2.0 + jitter(&mut rng);
            if open01(&mut rng) > 0.05 {
                v.push(Disk { x, y, d });
            }
        }
        row += 1;
    }
    v
}

/// Median wall time of `reps` calls, in seconds.
fn median(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let p = StructureParameters::default();
    let walls = Container::tapping_box(1.0);
    println!(
        "{:>8} {:>14} {:>14} {:>12}",
        "N", "analyze [ms]", "contacts [µs]", "closed cells"
    );
    for (n, reps) in [(1000, 31), (100_000, 3)] {
        let disks = packing(n, 1);
        let s = analyze(&disks, Some(&walls), &p).expect("valid packing");
        let t_all = median(reps, || {
            std::hint::black_box(analyze(&disks, Some(&walls), &p).unwrap());
        });
        let t_contacts = median(reps.max(101), || {
            std::hint::black_box(count_contacts(&disks, &p.cutoffs));
        });
        println!(
            "{n:>8} {:>14.3} {:>14.1} {:>12}",
            1e3 * t_all,
            1e6 * t_contacts,
            s.cells.len()
        );
    }
    let snaps: Vec<(Vec<Disk>, Option<Container>)> = (0..32)
        .map(|k| (packing(1000, 100 + k), Some(walls)))
        .collect();
    let serial = median(3, || {
        for (d, c) in &snaps {
            std::hint::black_box(analyze(d, c.as_ref(), &p).unwrap());
        }
    });
    let parallel = median(3, || {
        std::hint::black_box(analyze_many(&snaps, &p));
    });
    println!(
        "32 snapshots of N = 1000: serial {:.1} ms, analyze_many {:.1} ms on {} threads (×{:.2})",
        1e3 * serial,
        1e3 * parallel,
        rayon::current_num_threads(),
        serial / parallel
    );
}
