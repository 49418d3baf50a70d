//! Independent computations the structure tests compare the library with: a convex hull by
//! gift wrapping, the shoelace area, disk–polygon areas by the fan method, Voronoi cells by
//! brute-force half-plane clipping, O(N²) contact counts. Written apart from the library's
//! code, so that agreement means something.

use worker::structure::Disk;

pub fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull (gift wrapping, written independently of the library's).
pub fn hull(p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let start = (0..p.len())
        .min_by(|&i, &j| {
            p[i][0]
                .total_cmp(&p[j][0])
                .then(p[i][1].total_cmp(&p[j][1]))
        })
        .unwrap();
    let mut h = vec![];
    let mut cur = start;
    loop {
        h.push(p[cur]);
        let mut next = (cur + 1) % p.len();
        for j in 0..p.len() {
            let c = cross(p[cur], p[next], p[j]);
            let farther = (p[j][0] - p[cur][0]).hypot(p[j][1] - p[cur][1])
                > (p[next][0] - p[cur][0]).hypot(p[next][1] - p[cur][1]);
            if c < 0.0 || (c == 0.0 && farther) {
                next = j;
            }
        }
        cur = next;
        if cur == start {
            break;
        }
    }
    h
}

pub fn shoelace(p: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    for k in 0..p.len() {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        s += a[0] * b[1] - a[1] * b[0];
    }
    0.5 * s
}

/// Area of disk ∩ convex polygon by the fan method: Σ over edges of the signed area of the
/// disk ∩ triangle (centre, a, b). Independent of the library's Green's-theorem routine.
pub fn fan_area(c: [f64; 2], r: f64, poly: &[[f64; 2]]) -> f64 {
    let ang =
        |u: [f64; 2], v: [f64; 2]| (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]);
    let mut s = 0.0;
    for k in 0..poly.len() {
        let a = [poly[k][0] - c[0], poly[k][1] - c[1]];
        let q = poly[(k + 1) % poly.len()];
        let b = [q[0] - c[0], q[1] - c[1]];
        let d = [b[0] - a[0], b[1] - a[1]];
        let (aa, bb, cc) = (
            d[0] * d[0] + d[1] * d[1],
            a[0] * d[0] + a[1] * d[1],
            a[0] * a[0] + a[1] * a[1] - r * r,
        );
        let disc = bb * bb - aa * cc;
        let sector = |u, v| 0.5 * r * r * ang(u, v);
        if disc <= 0.0 {
            s += sector(a, b);
            continue;
        }
        let (t1, t2) = ((-bb - disc.sqrt()) / aa, (-bb + disc.sqrt()) / aa);
        if t2 <= 0.0 || t1 >= 1.0 {
            s += sector(a, b);
            continue;
        }
        let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
        let (p1, p2) = (at(t1.max(0.0)), at(t2.min(1.0)));
        s += sector(a, p1) + 0.5 * (p1[0] * p2[1] - p1[1] * p2[0]) + sector(p2, b);
    }
    s
}

/// The Voronoi cell of site i by clipping a large square with every bisector (brute force,
/// O(N) per cell): (area, perimeter).
/// The starting square has half-side `big` (relative to the site): clipping errors are of
/// order ε·big, so it should be a small multiple of the cell's size; neighbours are taken
/// nearest first so that the polygon shrinks early.
pub fn brute_cell(disks: &[Disk], i: usize, big: f64) -> (f64, f64) {
    let o = [disks[i].x, disks[i].y];
    let mut poly = vec![[-big, -big], [big, -big], [big, big], [-big, big]];
    let mut others: Vec<[f64; 2]> = (0..disks.len())
        .filter(|&j| j != i)
        .map(|j| [disks[j].x - o[0], disks[j].y - o[1]])
        .collect();
    others.sort_by(|a, b| a[0].hypot(a[1]).total_cmp(&b[0].hypot(b[1])));
    for n in others {
        let h = 0.5 * (n[0] * n[0] + n[1] * n[1]);
        let f = |p: [f64; 2]| p[0] * n[0] + p[1] * n[1] - h; // ≤ 0 inside
        let mut out = Vec::with_capacity(poly.len() + 1);
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (fa, fb) = (f(a), f(b));
            if fa <= 0.0 {
                out.push(a);
            }
            if (fa < 0.0) != (fb < 0.0) && fa != 0.0 && fb != 0.0 {
                let t = fa / (fa - fb);
                out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        poly = out;
    }
    let mut per = 0.0;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        per += (b[0] - a[0]).hypot(b[1] - a[1]);
    }
    (shoelace(&poly), per)
}

pub fn brute_contacts(disks: &[Disk], cutoff: f64) -> Vec<u32> {
    let mut n = vec![0; disks.len()];
    for i in 0..disks.len() {
        for j in 0..disks.len() {
            let (a, b) = (&disks[i], &disks[j]);
            if i != j && (a.x - b.x).hypot(a.y - b.y) <= cutoff * 0.5 * (a.d + b.d) {
                n[i] += 1;
            }
        }
    }
    n
}
