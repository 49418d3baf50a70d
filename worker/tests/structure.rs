//! Structure analysis (thesis ch. 5) against exact values: lattices (ζ of regular hexagons,
//! squares, pentagons; free volumes √3/π − 1/2 and 2/π − 1/2; coordination 6 and 4), random
//! packings against independent computations (brute-force Voronoi cells by half-plane
//! clipping, the convex hull's shoelace area, disk–polygon areas by the fan method, O(N²)
//! contact counts), the boundary rules, the tail fit, and refused input.

use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::SeedableRng;
use std::f64::consts::PI;
use worker::structure::pores::{Circle, covered_area, exponential_tail, polygon_area};
use worker::structure::{
    Container, Disk, ShapeClass, Structure, StructureError, StructureParameters, analyze,
    analyze_many, csv, summarize,
};
use worker::uniform::open01;

mod independent;
use independent::*;

const HEXAGON: f64 = 6.0 / (PI * 1.732_050_807_568_877_2); // 6/(π√3)
const SQUARE: f64 = 4.0 / PI;

fn params() -> StructureParameters {
    StructureParameters::default()
}

/// A rows × cols patch of the triangular lattice with spacing `a`, rotated by `angle` about
/// the origin and shifted by `shift` (to make the cocircular and collinear cases inexact).
fn triangular(rows: usize, cols: usize, a: f64, d: f64, angle: f64, shift: [f64; 2]) -> Vec<Disk> {
    let (s, c) = angle.sin_cos();
    let mut v = Vec::new();
    for r in 0..rows {
        for k in 0..cols {
            let x = a * (k as f64 + 0.5 * (r % 2) as f64);
            let y = a * r as f64 * 3f64.sqrt() / 2.0;
            v.push(Disk {
                x: c * x - s * y + shift[0],
                y: s * x + c * y + shift[1],
                d,
            });
        }
    }
    v
}

fn square(rows: usize, cols: usize, a: f64, d: f64, angle: f64, shift: [f64; 2]) -> Vec<Disk> {
    let (s, c) = angle.sin_cos();
    let mut v = Vec::new();
    for r in 0..rows {
        for k in 0..cols {
            let (x, y) = (a * k as f64, a * r as f64);
            v.push(Disk {
                x: c * x - s * y + shift[0],
                y: s * x + c * y + shift[1],
                d,
            });
        }
    }
    v
}

/// Disks whose centre is at least `margin` from every edge of the patch's hull.
fn deep_inside(disks: &[Disk], margin: f64) -> Vec<bool> {
    let hull = hull(disks.iter().map(|d| [d.x, d.y]).collect());
    disks
        .iter()
        .map(|d| {
            (0..hull.len()).all(|k| {
                let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
                let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                cross(a, b, [d.x, d.y]) / len >= margin
            })
        })
        .collect()
}

fn check_lattice(
    name: &str,
    disks: &[Disk],
    zeta: f64,
    free: f64,
    coordination: u32,
    tol: f64,
) -> Structure {
    let s = analyze(disks, None, &params()).unwrap();
    let deep = deep_inside(disks, 1.5);
    let n_deep = deep.iter().filter(|&&b| b).count();
    assert!(
        n_deep >= 20,
        "{name}: test patch too small ({n_deep} deep disks)"
    );
    for (i, _) in deep.iter().enumerate().filter(|(_, b)| **b) {
        assert!(
            s.cells.iter().any(|c| c.disk == i),
            "{name}: disk {i}, 1.5 d inside the patch, has no closed cell"
        );
    }
    for c in &s.cells {
        assert!(
            (c.shape_factor - zeta).abs() < tol,
            "{name}: cell of disk {} has ζ = {} (exact {zeta})",
            c.disk,
            c.shape_factor
        );
    }
    let mut interior_triangles = 0;
    for p in &s.pores {
        if p.disks
            .iter()
            .all(|&i| deep_inside_or_near(&deep, disks, i as usize))
        {
            interior_triangles += 1;
            assert!(
                (p.free_volume - free).abs() < tol,
                "{name}: triangle {:?} has free volume {} (exact {free})",
                p.disks,
                p.free_volume
            );
        }
    }
    assert!(
        interior_triangles >= 20,
        "{name}: only {interior_triangles} interior triangles"
    );
    // contacts at 1.04 d: `coordination` for every deep disk, and the mean over them
    let k104 = params().cutoffs.iter().position(|&c| c == 1.04).unwrap();
    let deep_counts: Vec<u32> = (0..disks.len())
        .filter(|&i| deep[i])
        .map(|i| s.contact_numbers[k104][i])
        .collect();
    let mean = deep_counts.iter().sum::<u32>() as f64 / deep_counts.len() as f64;
    assert_eq!(
        mean, coordination as f64,
        "{name}: ⟨N_c⟩ over interior disks"
    );
    for k in 0..3 {
        assert_eq!(
            s.contact_numbers[k],
            brute_contacts(disks, params().cutoffs[k]),
            "{name}: contact numbers at cutoff {}",
            params().cutoffs[k]
        );
    }
    s
}

fn deep_inside_or_near(deep: &[bool], _disks: &[Disk], i: usize) -> bool {
    deep[i]
}

#[test]
fn triangular_lattice_hexagons_and_free_volume() {
    let free = 3f64.sqrt() / PI - 0.5;
    for (angle, shift) in [(0.0, [0.0, 0.0]), (0.3217, [0.1234567, -7.654321])] {
        let disks = triangular(12, 14, 1.0, 1.0, angle, shift);
        let s = check_lattice("triangular", &disks, HEXAGON, free, 6, 1e-12);
        assert!(s.cells.iter().all(|c| c.class == ShapeClass::G1));
        // the lattice is as dense as disks get: the closed cells' packing fraction is π/(2√3)
        let phi = PI / (2.0 * 3f64.sqrt());
        assert!(
            (s.summary.packing_fraction - phi).abs() < 1e-12,
            "packing fraction {} (exact {phi})",
            s.summary.packing_fraction
        );
    }
}

#[test]
fn square_lattice_is_robust_to_its_degenerate_delaunay_triangulation() {
    let free = 2.0 / PI - 0.5;
    // exact cocircular quadruples (angle 0), then rounded ones that spade's exact predicates
    // see as slightly non-cocircular either way
    for (angle, shift) in [(0.0, [0.0, 0.0]), (0.1, [0.37, 0.91]), (1e-9, [1e3, 1e3])] {
        let disks = square(12, 13, 1.0, 1.0, angle, shift);
        let s = check_lattice("square", &disks, SQUARE, free, 4, 1e-9);
        // every triangle is half a unit square, whichever diagonal was chosen, except, once
        // rounding has made the boundary rows not exactly collinear, slivers along the hull
        let mut slivers = 0;
        for p in &s.pores {
            if p.area < 1e-6 {
                slivers += 1;
                assert!(angle != 0.0, "sliver {p:?} in the exact lattice");
                assert!(p.covered >= 0.0 && p.covered <= p.area, "{p:?}");
                continue;
            }
            assert!((p.area - 0.5).abs() < 1e-9, "triangle area {}", p.area);
            assert!(
                (p.free_volume - free).abs() < 1e-9,
                "free volume {}",
                p.free_volume
            );
        }
        assert!(slivers < 2 * (12 + 13), "{slivers} slivers");
        assert!(s.cells.iter().all(|c| c.class == ShapeClass::G8));
    }
}

#[test]
fn regular_pentagon_cell() {
    let a = 1.0;
    let mut disks = vec![Disk {
        x: 0.0,
        y: 0.0,
        d: a,
    }];
    for k in 0..5 {
        let t = 2.0 * PI * k as f64 / 5.0 + 0.1;
        disks.push(Disk {
            x: a * t.cos(),
            y: a * t.sin(),
            d: a,
        });
    }
    let s = analyze(&disks, None, &params()).unwrap();
    assert_eq!(s.cells.len(), 1, "only the centre's cell is closed");
    let zeta = 5.0 / PI * (PI / 5.0).tan();
    assert!(
        (s.cells[0].shape_factor - zeta).abs() < 1e-12,
        "ζ = {} (exact {zeta})",
        s.cells[0].shape_factor
    );
    assert_eq!(s.cells[0].class, ShapeClass::G6);
    assert_eq!(s.contact_numbers[1][0], 5);
}

#[test]
fn shape_classes_follow_table_5_4_1() {
    use ShapeClass::*;
    let cases = [
        (1.0, G1),
        (HEXAGON, G1),
        (1.107_999, G1),
        (1.108, G2),
        (1.125, G3),
        (1.1299, G3),
        (1.13, G4),
        (1.135, G5),
        (1.14, G6),
        (1.1563, G6),
        (1.16, G7),
        (1.2499, G7),
        (1.25, G8),
        (SQUARE, G8),
    ];
    for (z, c) in cases {
        assert_eq!(ShapeClass::of(z), c, "ζ = {z}");
    }
}

/// Random triangles with disks that do not overlap but may reach across the opposite edge:
/// the covered area equals Σᵢ |T ∩ Dᵢ| by the fan method, and where no disk reaches across,
/// the triangle area minus the three sectors.
#[test]
fn covered_area_matches_the_fan_method_and_the_sector_formula() {
    let mut rng = ChaCha20Rng::seed_from_u64(11);
    let (mut across, mut sectors_checked) = (0, 0);
    for _ in 0..20_000 {
        let mut p: Vec<[f64; 2]> = (0..3)
            .map(|_| [open01(&mut rng), open01(&mut rng)])
            .collect();
        if cross(p[0], p[1], p[2]) < 0.0 {
            p.swap(1, 2);
        }
        let area = polygon_area(&p);
        if area < 1e-3 {
            continue;
        }
        let dist = |i: usize, j: usize| (p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]);
        // radii up to half the shortest adjacent edge: no overlaps
        let r: Vec<f64> = (0..3)
            .map(|i| open01(&mut rng) * 0.5 * dist(i, (i + 1) % 3).min(dist(i, (i + 2) % 3)))
            .collect();
        let circles: Vec<Circle> = (0..3).map(|i| Circle { c: p[i], r: r[i] }).collect();
        let got = covered_area(&p, &circles);
        let fan: f64 = (0..3).map(|i| fan_area(p[i], r[i], &p)).sum();
        assert!(
            (got - fan).abs() < 1e-13,
            "triangle {p:?} radii {r:?}: Green {got}, fan {fan}"
        );
        let altitude = |i: usize| 2.0 * area / dist((i + 1) % 3, (i + 2) % 3);
        if (0..3).all(|i| r[i] <= altitude(i)) {
            sectors_checked += 1;
            let angle = |i: usize| {
                let (u, v) = (
                    [p[(i + 1) % 3][0] - p[i][0], p[(i + 1) % 3][1] - p[i][1]],
                    [p[(i + 2) % 3][0] - p[i][0], p[(i + 2) % 3][1] - p[i][1]],
                );
                (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1])
            };
            let sectors: f64 = (0..3).map(|i| 0.5 * angle(i) * r[i] * r[i]).sum();
            assert!((got - sectors).abs() < 1e-13, "{got} vs sectors {sectors}");
        } else {
            across += 1;
        }
    }
    assert!(
        across > 100 && sectors_checked > 1000,
        "{across} {sectors_checked}"
    );
}

/// Overlapping disks: the union of two disks of radius r at distance D inside a large square
/// is 2πr² minus the lens 2r²·acos(D/2r) − (D/2)·√(4r² − D²).
#[test]
fn covered_area_of_overlapping_disks_is_the_union() {
    let sq = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]];
    for &dd in &[1.999_999, 1.9, 1.0, 0.3, 1e-3] {
        let r = 1.0;
        let c = [
            Circle {
                c: [-0.5 * dd, 0.1],
                r,
            },
            Circle {
                c: [0.5 * dd, 0.1],
                r,
            },
        ];
        let lens =
            2.0 * r * r * (dd / (2.0 * r)).acos() - 0.5 * dd * (4.0 * r * r - dd * dd).sqrt();
        let exact = 2.0 * PI * r * r - lens;
        let got = covered_area(&sq, &c);
        assert!((got - exact).abs() < 1e-12, "D = {dd}: {got} vs {exact}");
    }
    // and one disk cut by two edges of the square: a quarter disk at a corner
    let q = covered_area(
        &sq,
        &[Circle {
            c: [5.0, 5.0],
            r: 1.0,
        }],
    );
    assert!((q - PI / 4.0).abs() < 1e-13, "{q}");
}

/// A random packing in a box: RSA of equal disks (dilute) or a jittered triangular lattice
/// with vacancies (dense, nearly cocircular).
fn random_packing(seed: u64, dense: bool) -> Vec<Disk> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let d = 0.05;
    if dense {
        let mut v = triangular(16, 18, 1.05 * d, d, 0.0, [0.6 * d, 0.6 * d]);
        for disk in v.iter_mut() {
            disk.x += 0.02 * d * (2.0 * open01(&mut rng) - 1.0) / 2f64.sqrt();
            disk.y += 0.02 * d * (2.0 * open01(&mut rng) - 1.0) / 2f64.sqrt();
        }
        v.into_iter().filter(|_| open01(&mut rng) > 0.05).collect()
    } else {
        let mut v: Vec<Disk> = Vec::new();
        for _ in 0..20_000 {
            let x = 0.5 * d + (1.0 - d) * open01(&mut rng);
            let y = 0.5 * d + 0.6 * open01(&mut rng);
            if v.iter().all(|o| (o.x - x).hypot(o.y - y) >= d) {
                v.push(Disk { x, y, d });
            }
        }
        v
    }
}

#[test]
fn random_packings_agree_with_independent_computations() {
    for (seed, dense) in [(1, false), (2, true), (3, true)] {
        let disks = random_packing(seed, dense);
        let n = disks.len();
        assert!(n > 150, "{n} disks");
        let s = analyze(&disks, Some(&Container::tapping_box(1.0)), &params()).unwrap();
        assert!(
            s.cells.len() > n / 3,
            "{} closed cells of {n}",
            s.cells.len()
        );
        // every closed cell equals the brute-force cell
        let mut brute_sum = 0.0;
        for c in &s.cells {
            // start from a square of half-side 4 d (a closed cell there is smaller; were it
            // not, the clipped cell would differ and the test fail)
            let (a, per) = brute_cell(&disks, c.disk, 4.0 * disks[c.disk].d);
            assert!(
                (a - c.area).abs() < 1e-12 * a && (per - c.perimeter).abs() < 1e-12 * per,
                "cell {}: area {} vs {a}, perimeter {} vs {per}",
                c.disk,
                c.area,
                c.perimeter
            );
            brute_sum += a;
        }
        let cell_sum: f64 = s.cells.iter().map(|c| c.area).sum();
        assert!(
            (cell_sum - brute_sum).abs() < 1e-12 * brute_sum,
            "closed cells {cell_sum} vs {brute_sum}"
        );
        assert_eq!(s.summary.closed_cell_area, cell_sum);
        // triangles tile the convex hull; covered parts are the disks' parts inside it
        let h = hull(disks.iter().map(|d| [d.x, d.y]).collect());
        let hull_area = shoelace(&h);
        let tri_area: f64 = s.pores.iter().map(|p| p.area).sum();
        assert!(
            (tri_area - hull_area).abs() < 1e-12 * hull_area,
            "triangles {tri_area} vs hull {hull_area}"
        );
        // covered parts are the disks' parts inside the hull (by the fan method, per disk)
        let covered: f64 = s.pores.iter().map(|p| p.covered).sum();
        let disk_parts: f64 = disks
            .iter()
            .map(|d| fan_area([d.x, d.y], 0.5 * d.d, &h))
            .sum();
        assert!(
            (covered - disk_parts).abs() < 1e-12 * hull_area,
            "covered {covered} vs Σ|D ∩ hull| {disk_parts}"
        );
        // and per triangle, its corner disks plus any other disk reaching into it, by the fan
        // method (no overlaps: the union is the sum)
        let mut intrusions = 0;
        for p in &s.pores {
            let t: Vec<[f64; 2]> = p
                .disks
                .iter()
                .map(|&i| [disks[i as usize].x, disks[i as usize].y])
                .collect();
            let mut fan = 0.0;
            for (j, d) in disks.iter().enumerate() {
                let a = fan_area([d.x, d.y], 0.5 * d.d, &t);
                if a > 1e-12 * d.d * d.d && !p.disks.contains(&(j as u32)) {
                    intrusions += 1;
                }
                fan += a;
            }
            assert!(
                (fan - p.covered).abs() < 1e-15,
                "triangle {:?}: covered {} vs {fan}",
                p.disks,
                p.covered
            );
        }
        eprintln!(
            "seed {seed}: {} triangles, {intrusions} with a non-corner disk reaching in",
            s.pores.len()
        );
        if dense {
            assert!(
                intrusions > 0,
                "the test should cover disks reaching into non-incident triangles"
            );
        }
        let disk_area = PI / 4.0 * disks[0].d * disks[0].d;
        let free: f64 = s.pores.iter().map(|p| p.free_volume).sum::<f64>() * disk_area;
        assert!(
            (free + disk_parts - hull_area).abs() < 1e-12 * hull_area,
            "free {free} + covered {disk_parts} vs hull {hull_area}"
        );
        for (k, &c) in params().cutoffs.iter().enumerate() {
            assert_eq!(
                s.contact_numbers[k],
                brute_contacts(&disks, c),
                "cutoff {c}"
            );
        }
        // distributions have unit area
        for dist in [
            &s.summary.shape_factor_distribution,
            &s.summary.free_volume_distribution,
        ] {
            let area: f64 = dist.density.iter().sum::<f64>() * dist.bin_width;
            assert!((area - 1.0).abs() < 1e-12, "area {area}");
        }
        // ζ ≥ 1 (isoperimetric) and free volumes ≥ 0
        assert!(s.cells.iter().all(|c| c.shape_factor >= 1.0));
        assert!(s.pores.iter().all(|p| p.free_volume >= -1e-12));
    }
}

/// Free-surface rule: a notch cut into the top of a lattice removes the cells around it; a
/// hole of the same size inside the packing (an arch's void) keeps them.
#[test]
fn a_notch_in_the_free_surface_is_excluded_and_an_enclosed_void_is_not() {
    let lattice = triangular(14, 16, 1.0, 1.0, 0.0, [0.5, 0.5]);
    let row_col = |i: usize| (i / 16, i % 16);
    // void: 3 rows × 3 disks in the middle; notch: the top 3 rows, 3 disks wide
    let in_void = |i: usize| {
        let (r, c) = row_col(i);
        (5..8).contains(&r) && (6..9).contains(&c)
    };
    let in_notch = |i: usize| {
        let (r, c) = row_col(i);
        r >= 11 && (6..9).contains(&c)
    };
    let kept: Vec<usize> = (0..lattice.len())
        .filter(|&i| !in_void(i) && !in_notch(i))
        .collect();
    let disks: Vec<Disk> = kept.iter().map(|&i| lattice[i]).collect();
    let s = analyze(&disks, None, &params()).unwrap();
    let closed = |x: f64, y: f64| {
        s.cells.iter().any(|c| {
            let d = disks[c.disk];
            (d.x - x).abs() < 1e-9 && (d.y - y).abs() < 1e-9
        })
    };
    let pos = |r: usize, c: usize| {
        (
            0.5 + c as f64 + 0.5 * (r % 2) as f64,
            0.5 + r as f64 * 3f64.sqrt() / 2.0,
        )
    };
    // neighbours of the void: left and right of its middle row, below and above
    for (r, c) in [(6, 5), (6, 9), (4, 7), (8, 7)] {
        let (x, y) = pos(r, c);
        assert!(
            closed(x, y),
            "disk at row {r} col {c} next to the enclosed void is not closed"
        );
    }
    // neighbours of the notch: beside it in its lowest row, and below it
    for (r, c) in [(11, 5), (11, 9), (10, 7)] {
        let (x, y) = pos(r, c);
        assert!(
            !closed(x, y),
            "disk at row {r} col {c} on the notch's surface is closed"
        );
    }
    // far from both, cells are closed and regular
    let (x, y) = pos(3, 3);
    assert!(closed(x, y));
}

#[test]
fn exponential_tail_fit_recovers_v0_within_its_error() {
    let mut rng = ChaCha20Rng::seed_from_u64(5);
    for &v0 in &[0.03, 0.1] {
        // a body below the tail plus an exponential tail above from = 0.2
        let mut v: Vec<f64> = (0..5000).map(|_| 0.2 * open01(&mut rng)).collect();
        v.extend((0..4000).map(|_| 0.2 - v0 * open01(&mut rng).ln()));
        let fit = exponential_tail(v.iter().copied(), 0.2).unwrap();
        assert_eq!(fit.samples, 4000);
        assert!(
            (fit.v0 - v0).abs() < 4.0 * fit.v0_error,
            "v0 = {} ± {} (true {v0})",
            fit.v0,
            fit.v0_error
        );
        assert!((fit.v0_error - v0 / 4000f64.sqrt()).abs() < 0.1 * fit.v0_error);
    }
    assert!(exponential_tail([0.1, 0.3], 0.2).is_none());
}

#[test]
fn distributions_have_unit_area_and_bounded_size() {
    use worker::structure::Distribution;
    let v = [0.0, 0.01, 0.012, 0.5, -1e-17];
    let d = Distribution::of(&v, 0.0, 0.005);
    assert_eq!(d.density.len(), 101);
    assert_eq!(
        d.density[0] * 0.005 * 5.0,
        2.0,
        "0 and the rounding-negative value"
    );
    assert!((d.density.iter().sum::<f64>() * d.bin_width - 1.0).abs() < 1e-12);
    let d = Distribution::of(&[0.1, 1e9], 0.0, 0.005);
    assert_eq!((d.density.len(), d.overflow), (Distribution::MAX_BINS, 1));
    assert!((d.density.iter().sum::<f64>() * d.bin_width - 0.5).abs() < 1e-12);
}

#[test]
fn contact_cutoffs_separate_gaps() {
    // lattice spacing 1.03 d: in contact at 1.04 and 1.06, not at 1.02
    let disks = triangular(10, 10, 1.03, 1.0, 0.2, [0.0, 0.0]);
    let s = analyze(&disks, None, &params()).unwrap();
    let deep = deep_inside(&disks, 1.5);
    for i in (0..disks.len()).filter(|&i| deep[i]) {
        assert_eq!(
            [0, 1, 2].map(|k| s.contact_numbers[k][i]),
            [0, 6, 6],
            "disk {i}"
        );
    }
    assert_eq!(s.summary.contacts[0].mean, 0.0);
    assert_eq!(s.summary.contacts[0].fractions[0], 1.0);
    let f = &s.summary.contacts[1];
    let total: f64 = f.fractions.iter().sum::<f64>() + f.above_six;
    assert!((total - 1.0).abs() < 1e-12);
}

#[test]
fn pooled_summary_and_parallel_analysis() {
    let a = random_packing(7, true);
    let b = random_packing(8, false);
    let c = Some(Container::tapping_box(1.0));
    let many = analyze_many(&[(a.clone(), c), (b.clone(), c)], &params());
    let sa = analyze(&a, c.as_ref(), &params()).unwrap();
    let sb = analyze(&b, c.as_ref(), &params()).unwrap();
    assert_eq!(many[0].as_ref().unwrap(), &sa);
    assert_eq!(many[1].as_ref().unwrap(), &sb);
    let pooled = summarize(&[&sa, &sb], &params());
    assert_eq!(pooled.closed_cells, sa.cells.len() + sb.cells.len());
    assert_eq!(pooled.disks, a.len() + b.len());
    let mean = (sa.summary.contacts[1].mean * a.len() as f64
        + sb.summary.contacts[1].mean * b.len() as f64)
        / (a.len() + b.len()) as f64;
    assert!((pooled.contacts[1].mean - mean).abs() < 1e-12);
    let d = &pooled.shape_factor_distribution;
    assert!((d.density.iter().sum::<f64>() * d.bin_width - 1.0).abs() < 1e-12);
}

#[test]
fn bad_input_is_refused_with_a_typed_error() {
    let ok = Disk {
        x: 0.0,
        y: 0.0,
        d: 1.0,
    };
    let p = params();
    let two = [ok, Disk { x: 2.0, ..ok }];
    assert_eq!(
        analyze(&two, None, &p).unwrap_err(),
        StructureError::TooFewDisks(2)
    );
    let nan = [ok, Disk { x: 2.0, ..ok }, Disk { y: f64::NAN, ..ok }];
    assert!(matches!(
        analyze(&nan, None, &p).unwrap_err(),
        StructureError::InvalidDisk {
            index: 2,
            field: "y",
            ..
        }
    ));
    let overlap = [
        ok,
        Disk { x: 2.0, ..ok },
        Disk {
            x: 2.5,
            y: 0.5,
            ..ok
        },
    ];
    assert!(matches!(
        analyze(&overlap, None, &p).unwrap_err(),
        StructureError::Overlap { i: 1, j: 2, .. }
    ));
    // within the tolerance: accepted
    let touching = [
        ok,
        Disk {
            x: 1.0 - 1e-9,
            ..ok
        },
        Disk {
            x: 0.5,
            y: 1.0,
            ..ok
        },
    ];
    assert!(analyze(&touching, None, &p).is_ok());
    let line = [ok, Disk { x: 2.0, ..ok }, Disk { x: 4.0, ..ok }];
    assert_eq!(
        analyze(&line, None, &p).unwrap_err(),
        StructureError::Collinear
    );
    let walls = Container::tapping_box(3.0);
    let outside = [
        Disk {
            x: 0.6,
            y: 0.6,
            ..ok
        },
        Disk {
            x: 2.0,
            y: 0.6,
            ..ok
        },
        Disk {
            x: 1.2,
            y: 0.4,
            ..ok
        },
    ];
    assert!(matches!(
        analyze(&outside, Some(&walls), &p).unwrap_err(),
        StructureError::OutsideContainer {
            index: 2,
            side: "floor",
            ..
        }
    ));
    let bad_cutoff = StructureParameters {
        cutoffs: vec![0.9],
        ..params()
    };
    assert!(matches!(
        analyze(&touching, None, &bad_cutoff).unwrap_err(),
        StructureError::Parameter { name: "cutoff", .. }
    ));
}

#[test]
fn csv_rows_parse_and_bad_rows_name_their_line() {
    let disks = csv::parse_disks("x,y,d\n# comment\n0,0,1\n\n2;0;1\n1 1.5\t1\n").unwrap();
    assert_eq!(disks.len(), 3);
    assert_eq!(
        disks[2],
        Disk {
            x: 1.0,
            y: 1.5,
            d: 1.0
        }
    );
    let round = csv::parse_disks(&csv::write_disks(&random_packing(4, false))).unwrap();
    assert_eq!(round, random_packing(4, false));
    for (text, line, needle) in [
        ("0,0,1\n1,2\n", 2, "expected 3 fields"),
        ("0,0,1\n1,2,x\n", 2, "d = \"x\" is not a number"),
        ("0,0,1\n1,nan,1\n", 2, "not finite"),
        ("0,0,1\n1,2,0\n", 2, "not > 0"),
        ("x,y,d\nx,y,d\n", 2, "not a number"),
    ] {
        let e = csv::parse_disks(text).unwrap_err();
        let StructureError::Csv { line: l, .. } = &e else {
            panic!("{e}")
        };
        assert_eq!(*l, line, "{text:?}: {e}");
        assert!(e.to_string().contains(needle), "{text:?}: {e}");
    }
}
