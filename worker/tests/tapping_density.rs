//! The bulk density estimator of the tapping model (`packing::bulk_density`,
//! docs/tapping.md#observables) on packings whose density is known exactly: hexagonal and square
//! lattices resting on the floor of the unit-width box, at every packing height from 14 to 23 rows
//! and with the lattice shifted against the window. The estimator must give the lattice's density
//! to 1e-9 whatever the height; the first engine version's centre count in the same window
//! (`packing::window_count_density`) fails this by several per cent because the floor layers the
//! disks against the window's edges — the test shows that bias too, so it cannot pass on the old
//! estimator.

use std::f64::consts::PI;
use worker::models::tapping::{TapParameters, WIDTH, packing};

/// A lattice of rows on the floor: row k at height d/2 + k·dy, x offset alternating by
/// `stagger` (d/2 for hexagonal, 0 for square), everything shifted right by `shift`.
fn lattice(d: f64, rows: usize, dy: f64, stagger: f64, shift: f64) -> Vec<[f64; 2]> {
    let mut c = Vec::new();
    for k in 0..rows {
        let y = 0.5 * d + k as f64 * dy;
        let mut x = 0.5 * d + if k % 2 == 1 { stagger } else { 0.0 } + shift;
        while x <= WIDTH - 0.5 * d {
            c.push([x, y]);
            x += d;
        }
    }
    c
}

#[test]
fn lattices_give_their_exact_density_at_any_height() {
    let d = TapParameters::type_a().diameter();
    let cases = [
        // name, row spacing, stagger, exact density, least centre-count bias in the sweep
        // (the square lattice's rows fall at half-integer diameters, as do the window's
        // edges: no bias there; the hexagonal rows do not)
        (
            "hexagonal",
            0.5 * 3f64.sqrt() * d,
            0.5 * d,
            PI / (2.0 * 3f64.sqrt()),
            0.03,
        ),
        ("square", d, 0.0, PI / 4.0, 0.0),
    ];
    for (name, dy, stagger, exact, least_bias) in cases {
        let mut worst_count_bias: f64 = 0.0;
        for rows in 14..=23 {
            for shift in [0.0, 0.013 * d, 0.31 * d] {
                let c = lattice(d, rows, dy, stagger, shift);
                let h = packing::height(&c, d, WIDTH);
                let rho = packing::bulk_density(&c, d, WIDTH, h);
                assert!(
                    (rho - exact).abs() < 1e-9,
                    "{name}, {rows} rows, shift {shift}: bulk density {rho}, exact {exact}"
                );
                let counted = packing::window_count_density(&c, d, WIDTH, h);
                worst_count_bias = worst_count_bias.max((counted - exact).abs() / exact);
            }
        }
        // The centre count is biased by the layering against the window's edges.
        assert!(
            worst_count_bias >= least_bias,
            "{name}: centre-count bias only {worst_count_bias}"
        );
    }
}

#[test]
fn a_vacancy_lowers_the_density_by_one_disk_in_the_window() {
    // Removing k interior disks of a hexagonal lattice: their area is shared out among the
    // neighbours' cells, so the estimate is (n − k)·a / (n·cell): exact to rounding.
    let d = TapParameters::type_a().diameter();
    let dy = 0.5 * 3f64.sqrt() * d;
    let mut c = lattice(d, 20, dy, 0.5 * d, 0.0);
    let h = packing::height(&c, d, WIDTH);
    let full = packing::bulk_density(&c, d, WIDTH, h);
    let in_window = |q: &[f64; 2]| {
        q[0] >= 2.0 * d && q[0] < WIDTH - 2.0 * d && q[1] >= 2.0 * d && q[1] < h - 3.0 * d
    };
    let n = c.iter().filter(|q| in_window(q)).count();
    // remove three well-separated disks deep inside
    for target in [[0.3, 0.1], [0.5, 0.15], [0.7, 0.2]] {
        let k = (0..c.len())
            .min_by(|&a, &b| {
                let da = (c[a][0] - target[0]).hypot(c[a][1] - target[1]);
                let db = (c[b][0] - target[0]).hypot(c[b][1] - target[1]);
                da.total_cmp(&db)
            })
            .expect("a disk");
        c.remove(k);
    }
    let rho = packing::bulk_density(&c, d, WIDTH, h);
    let expected = full * (n - 3) as f64 / n as f64;
    assert!(
        (rho - expected).abs() < 1e-9,
        "with 3 vacancies: {rho}, expected {expected}"
    );
}
