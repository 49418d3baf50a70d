//! The tapping model's figures (docs/tapping.md, docs/analyses.md; thesis ch. 4–6): density against
//! taps with the fitted Mittag-Leffler law (fig. 4.1) beside table 4.2, the coloured Voronoi
//! tessellation of the last stored packing (fig. 5.4.1), P(ζ) and P(v) families across the stored
//! taps (pooled over replicas; ch. 5), ⟨N_c⟩ and N_c^(p) against taps, and the switch runs (ch. 6)
//! beside the constant-intensity points they start and end at.

use super::page::{Drawing, Figure, ModelReport, RunData, Section, curve, ml_fit, pm, thin_log};
use super::thesis_reference as thesis;

/// The global density observable (the thesis's definition).
const GLOBAL: &str = "global_density";
use crate::ops::analyze::Snapshot;
use crate::ops::analyze::run_snapshots;
use crate::ops::analyze::tessellation_map;
use plot::{Chart, Color, Dash, LegendPos, PALETTE, Scale, Series};
use runfile::domain::input::InputError;
use std::collections::BTreeMap;
use worker::models::ModelSpec;
use worker::models::tapping::model::TappingParams;
use worker::structure::{StructureParameters, analyze_many, summarize};

fn label(p: &TappingParams) -> String {
    let rules = worker::models::tapping::rules::label(&p.disks);
    let xi = match p.switch {
        Some(s) => format!(
            "ξ = {}% → {}% after tap {}",
            100.0 * p.xi,
            100.0 * s.xi_to,
            s.at_tap
        ),
        None => format!("ξ = {}%", 100.0 * p.xi),
    };
    if rules.is_empty() {
        xi
    } else {
        format!("{xi}, {rules}")
    }
}

fn is_type_a(p: &TappingParams) -> Option<bool> {
    let (e, m) = (p.disks.eps0, p.disks.mu);
    if (e - 0.6).abs() < 1e-12 && (m - 0.4).abs() < 1e-12 {
        Some(true)
    } else if (e - 0.9).abs() < 1e-12 && (m - 0.2).abs() < 1e-12 {
        Some(false)
    } else {
        None
    }
}

/// The tapping report: one run's sections (several runs are not pooled).
pub const REPORT: ModelReport = ModelReport {
    model: "tapping",
    sections,
    pooled: None,
};

/// The report's tapping sections.
pub fn sections(run: &RunData) -> Result<Vec<Section>, InputError> {
    let pts: Vec<(usize, &TappingParams)> = run
        .plan
        .points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| match &p.model {
            ModelSpec::Tapping(t) => Some((i, t)),
            _ => None,
        })
        .collect();
    let mut out = Vec::new();

    // Density against taps, fig. 4.1, with ML fits beside table 4.2.
    let mut s = Section::new("Density against taps (thesis fig. 4.1, table 4.2)");
    let mut chart = Chart::new("Compaction by tapping", "taps", "ρ")
        .with_scales(Scale::Log10, Scale::Linear)
        .with_legend(LegendPos::TopLeft)
        .with_grid(true);
    for (k, &(i, p)) in pts.iter().filter(|(_, p)| p.switch.is_none()).enumerate() {
        // the thesis's density: the global one (disk area over W·h); files without it: bulk
        let observable = if run.series(i, GLOBAL).is_some() {
            GLOBAL
        } else {
            "density"
        };
        let Some(c) = run.series(i, observable).map(curve) else {
            continue;
        };
        let colour = PALETTE[k % PALETTE.len()];
        let shown = thin_log(&c, 60);
        chart.push(
            Series::points(label(p), shown.iter().map(|r| (r.0, r.1)).collect())
                .with_y_err(shown.iter().map(|r| r.2).collect())
                .with_color(colour),
        );
        let reference = is_type_a(p)
            .and_then(|a| thesis::tapping_ml_fit(100.0 * p.xi, a).map(|r| (a, r)))
            .map_or("not in table 4.2".to_string(), |(a, (tau, alpha))| {
                format!(
                    "thesis table 4.2, type {}: τ_r = {tau}, α = {alpha}",
                    if a { "A" } else { "B" }
                )
            });
        let rules = worker::models::tapping::rules::describe(&p.disks)
            .iter()
            .map(|(name, value)| format!("{name}={value}"))
            .collect::<Vec<_>>()
            .join(", ");
        let preset = worker::models::tapping::rules::preset_of(&p.disks)
            .map_or("no preset".to_string(), |r| format!("preset {}", r.name()));
        s.compare(format!("rules, {}", label(p)), rules, preset);
        // both estimators (their relaxations differ), from tap 1 (the global one drawn) and
        // from tap 10, the thesis's window (README: the window moves the fit more than its
        // errors)
        let mut estimators = vec![observable];
        if observable != "density" && run.series(i, "density").is_some() {
            estimators.push("density");
        }
        for (estimator, from) in estimators.iter().flat_map(|&e| [(e, 1.0), (e, 10.0)]) {
            let what = format!("ML fit of {estimator} τ_r, α, taps ≥ {from}, {}", label(p));
            match ml_fit(run, i, estimator, from) {
                None => {}
                Some(Err(e)) => s.compare(what, format!("no fit: {e}"), reference.clone()),
                Some(Ok(f)) => {
                    if from == 1.0 && estimator == observable {
                        let hi = c.iter().map(|r| r.0).fold(1.0, f64::max);
                        chart.push(
                            Series::line(
                                "",
                                (0..=100)
                                    .map(|j| {
                                        let x = hi.powf(f64::from(j) / 100.0);
                                        (x, f.fit.evaluate(x))
                                    })
                                    .collect(),
                            )
                            .with_color(colour)
                            .with_dash(Dash::Dashed),
                        );
                    }
                    s.compare(
                        what,
                        format!(
                            "{}, {}, {}",
                            f.quote("tau"),
                            f.quote("alpha"),
                            f.quote("rho_inf"),
                        ),
                        reference.clone(),
                    );
                }
            }
        }
        if let Some(last) = c.last() {
            s.compare(
                format!("{observable} at the last tap ({}), {}", last.0, label(p)),
                pm(last.1, last.2),
                thesis::tapping_steady_density(100.0 * p.xi)
                    .map_or("no thesis value".into(), |r| {
                        format!("thesis steady state, type A: {r}")
                    }),
            );
        }
        if let Some(h) = run
            .series(i, "height")
            .and_then(|s| s.rows.first().copied())
        {
            s.compare(
                format!("initial packing height, {}", label(p)),
                pm(h.mean, h.sem),
                format!("thesis: about {}", thesis::TAPPING_INITIAL_HEIGHT),
            );
        }
    }
    s.chart(
        "tapping_density",
        "Mean packing density against taps — the global density, disk area over W·h, the \
         thesis's definition (replicas' standard errors) — with the weighted Mittag-Leffler fit \
         ρ_∞ − Δρ·E_α(−(n/τ_r)^α) of taps ≥ 1 dashed. The table gives it and the fit of taps \
         ≥ 10 (the thesis's window), of the global and of the bulk (Voronoi) density, with the batch standard errors (the spread of the \
         per-replica fits): the window moves τ_r and α by more than those errors.",
        chart,
    );
    out.push(s);

    // Coordination and connectivity against taps.
    let mut s = Section::new("Coordination ⟨N_c⟩ and connectivity N_c^(p) against taps");
    let mut chart = Chart::new("Mean coordination number", "taps", "⟨N_{c}⟩")
        .with_scales(Scale::Log10, Scale::Linear)
        .with_legend(LegendPos::Auto)
        .with_grid(true);
    for (k, &(i, p)) in pts.iter().enumerate() {
        if let Some(c) = run.series(i, "coordination").map(curve) {
            let c: Vec<_> = c.into_iter().filter(|r| r.0 >= 1.0).collect();
            chart.push(
                Series::line_points(label(p), c.iter().map(|r| (r.0, r.1)).collect())
                    .with_y_err(c.iter().map(|r| r.2).collect())
                    .with_color(PALETTE[k % PALETTE.len()]),
            );
        }
    }
    let cutoff = pts.first().map_or(1.04, |p| p.1.contact_cutoff);
    s.chart(
        "tapping_coordination",
        format!("Mean coordination number at the contact cutoff {cutoff}d against taps."),
        chart,
    );
    if let Some(&(i, p)) = pts.first() {
        let mut chart = Chart::new(format!("Connectivity, {}", label(p)), "taps", "N_{c}^{(p)}")
            .with_scales(Scale::Log10, Scale::Linear)
            .with_legend(LegendPos::Auto)
            .with_grid(true);
        for q in 0..=6 {
            if let Some(c) = run.series(i, &format!("connectivity_{q}")).map(curve) {
                let c: Vec<_> = c.into_iter().filter(|r| r.0 >= 1.0).collect();
                chart.push(
                    Series::line(format!("p = {q}"), c.iter().map(|r| (r.0, r.1)).collect())
                        .with_color(PALETTE[q % PALETTE.len()]),
                );
            }
        }
        s.chart(
            "tapping_connectivity",
            format!(
                "Fraction N_c^(p) of disks with exactly p contacts (p = 0..6) against taps, {}.",
                label(p)
            ),
            chart,
        );
    }
    out.push(s);

    // Structure of the stored packings.
    let snaps = run_snapshots(&run.file).map_err(InputError)?;
    if snaps.is_empty() {
        let mut s = Section::new("Structure (thesis ch. 5)");
        s.notes.push(
            "The run stores no packing snapshots (run with --snapshot-every K): no tessellation, \
             P(ζ) or P(v)."
                .into(),
        );
        out.push(s);
    } else {
        out.push(structure_section(&snaps)?);
    }

    // Switch runs, ch. 6.
    let switches: Vec<&(usize, &TappingParams)> =
        pts.iter().filter(|(_, p)| p.switch.is_some()).collect();
    if !switches.is_empty() {
        let mut s = Section::new("Memory: intensity switches (thesis ch. 6)");
        let mut chart = Chart::new("Intensity switch", "taps", "ρ")
            .with_scales(Scale::Linear, Scale::Linear)
            .with_legend(LegendPos::BottomRight)
            .with_grid(true);
        // The constant-intensity points the switches start or end at, each drawn once.
        let mut constants: Vec<usize> = Vec::new();
        for &&(_, p) in &switches {
            let sw = p.switch.expect("a switch point");
            for xi in [p.xi, sw.xi_to] {
                if let Some(&(j, _)) = pts
                    .iter()
                    .find(|(_, q)| q.switch.is_none() && (q.xi - xi).abs() < 1e-12)
                    && !constants.contains(&j)
                {
                    constants.push(j);
                }
            }
        }
        let mut colour = 0;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &j in &constants {
            if let (Some(c), Some((_, q))) = (
                run.series(j, "density").map(curve),
                pts.iter().find(|x| x.0 == j),
            ) {
                chart.push(
                    Series::line(
                        format!("constant {}", label(q)),
                        c.iter().map(|r| (r.0, r.1)).collect(),
                    )
                    .with_color(PALETTE[colour % PALETTE.len()])
                    .with_dash(Dash::Dashed),
                );
                colour += 1;
            }
        }
        for &&(i, p) in &switches {
            let sw = p.switch.expect("a switch point");
            let Some(c) = run.series(i, "density").map(curve) else {
                continue;
            };
            for r in &c {
                lo = lo.min(r.1 - r.2);
                hi = hi.max(r.1 + r.2);
            }
            chart.push(
                Series::line_points(label(p), c.iter().map(|r| (r.0, r.1)).collect())
                    .with_y_err(c.iter().map(|r| r.2).collect())
                    .with_color(PALETTE[colour % PALETTE.len()]),
            );
            colour += 1;
            if let Some(r) = c.iter().find(|r| r.0 == sw.at_tap as f64) {
                s.compare(
                    format!("density at the switch (tap {}), {}", sw.at_tap, label(p)),
                    pm(r.1, r.2),
                    format!(
                        "thesis memory runs: ρ = {} at taps 30 and 39",
                        thesis::TAPPING_MEMORY_DENSITY
                    ),
                );
            }
        }
        let mut at: Vec<u64> = switches
            .iter()
            .filter_map(|x| x.1.switch.map(|s| s.at_tap))
            .collect();
        at.sort_unstable();
        at.dedup();
        if lo < hi {
            for t in at {
                chart.push(
                    Series::line("", vec![(t as f64, lo), (t as f64, hi)])
                        .with_color(Color::BLACK)
                        .with_dash(Dash::Dotted),
                );
            }
        }
        s.chart(
            "tapping_memory",
            "Density of runs whose intensity changes after a tap (dotted vertical line), with \
             the constant-intensity points of the run at the first and second intensity \
             (dashed), when it has them.",
            chart,
        );
        out.push(s);
    }
    Ok(out)
}

/// Display bins shared by several samples: from the smallest value to the 99.5th percentile of
/// all of them pooled (the tail beyond it, a few hull triangles, would stretch the axis), about
/// √n/1.5 bins (8 to 60) for the smallest sample: (lower edge, width, number of bins).
pub fn display_bins(samples: &[&[f64]]) -> Option<(f64, f64, usize)> {
    let mut all: Vec<f64> = samples
        .iter()
        .flat_map(|s| s.iter().copied())
        .filter(|x| x.is_finite())
        .collect();
    let n_min = samples.iter().map(|s| s.len()).min()?;
    if all.len() < 2 || n_min < 2 {
        return None;
    }
    all.sort_by(f64::total_cmp);
    let lo = all[0];
    let hi = all[((all.len() - 1) as f64 * 0.995).round() as usize];
    if !(hi > lo) {
        return None;
    }
    let bins = ((n_min as f64).sqrt() / 1.5).clamp(8.0, 60.0).round() as usize;
    Some((lo, (hi - lo) / bins as f64, bins))
}

/// The histogram of `values` on `bins` = (lower, width, count), unit area over all values (those
/// beyond the last bin count in the normalisation, in no bin): points at the bin centres.
/// The library's distributions (fixed widths, every value) are what tables and `analyze` give.
pub fn display_histogram(values: &[f64], bins: (f64, f64, usize)) -> Vec<(f64, f64)> {
    let (lo, w, n) = bins;
    let d = worker::structure::Distribution::of(values, lo, w);
    d.centres()
        .into_iter()
        .zip(d.density.iter().copied())
        .take(n)
        .collect()
}

fn structure_section(snaps: &[(u32, Snapshot)]) -> Result<Section, InputError> {
    let mut s = Section::new("Structure of the stored packings (thesis ch. 5, fig. 5.4.1)");
    let params = StructureParameters::default();
    let input: Vec<_> = snaps
        .iter()
        .map(|(_, sn)| (sn.disks.clone(), sn.container))
        .collect();
    let results = analyze_many(&input, &params);
    let mut structures = Vec::with_capacity(results.len());
    for (r, (point, sn)) in results.into_iter().zip(snaps) {
        structures.push(r.map_err(|e| {
            InputError(format!(
                "the snapshot of point {point}, tap {:?}, replica {:?}: {e}",
                sn.tap, sn.replica
            ))
        })?);
    }
    // The first point's snapshots: the tessellation of its last tap (lowest replica), and the
    // families across its taps.
    let first = snaps[0].0;
    let mut by_tap: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (k, (p, sn)) in snaps.iter().enumerate() {
        if *p == first {
            by_tap.entry(sn.tap.unwrap_or(0)).or_default().push(k);
        }
    }
    let (&last_tap, ks) = by_tap
        .iter()
        .next_back()
        .expect("a snapshot of the first point");
    let k_map = *ks
        .iter()
        .min_by_key(|&&k| snaps[k].1.replica)
        .expect("a snapshot");
    let map = tessellation_map(
        &snaps[k_map].1.disks,
        snaps[k_map].1.container,
        &structures[k_map],
    );
    let sum = &structures[k_map].summary;
    let classes: Vec<String> = sum
        .shape_classes
        .iter()
        .map(|c| format!("{:?} {:.1}%", c.class, 100.0 * c.fraction))
        .collect();
    s.figures.push(Figure {
        stem: "tapping_tessellation".into(),
        caption: format!(
            "Closed Voronoi cells of the packing after tap {last_tap} (point {first}, replica {}) \
             coloured by shape class (table 5.4.1: G1 yellow … G8); disks outlined. {} closed \
             cells of {} disks; classes: {}.",
            snaps[k_map].1.replica.unwrap_or(0),
            sum.closed_cells,
            sum.disks,
            classes.join(", ")
        ),
        drawing: Drawing::Map(Box::new(map)),
    });
    let mut zeta = Chart::new("Voronoi shape factor", "ζ", "P(ζ)")
        .with_legend(LegendPos::TopRight)
        .with_grid(true);
    let mut free = Chart::new("Delaunay free volume", "v (disk areas)", "P(v)")
        .with_scales(Scale::Linear, Scale::Log10)
        .with_legend(LegendPos::TopRight)
        .with_grid(true);
    let n = by_tap.len();
    // At most six stored taps, evenly spread, the first and the last kept.
    let taps: Vec<u64> = by_tap.keys().copied().collect();
    let mut shown: Vec<u64> = if n <= 6 {
        taps.clone()
    } else {
        (0..6).map(|k| taps[k * (n - 1) / 5]).collect()
    };
    shown.dedup();
    let samples: Vec<(Vec<f64>, Vec<f64>)> = shown
        .iter()
        .map(|tap| {
            let parts: Vec<_> = by_tap[tap].iter().map(|&k| &structures[k]).collect();
            (
                parts
                    .iter()
                    .flat_map(|st| st.cells.iter().map(|c| c.shape_factor))
                    .collect(),
                parts
                    .iter()
                    .flat_map(|st| st.pores.iter().map(|p| p.free_volume))
                    .collect(),
            )
        })
        .collect();
    let zeta_bins = display_bins(&samples.iter().map(|s| s.0.as_slice()).collect::<Vec<_>>());
    let free_bins = display_bins(&samples.iter().map(|s| s.1.as_slice()).collect::<Vec<_>>());
    let mut zeta_max: f64 = 0.0;
    for (j, tap) in shown.iter().enumerate() {
        let parts: Vec<_> = by_tap[tap].iter().map(|&k| &structures[k]).collect();
        let pooled = summarize(&parts, &params);
        let colour = PALETTE[j % PALETTE.len()];
        let (zetas, vs) = &samples[j];
        if let Some(bins) = zeta_bins {
            let h = display_histogram(zetas, bins);
            zeta_max = h.iter().map(|p| p.1).fold(zeta_max, f64::max);
            zeta.push(Series::line(format!("tap {tap}"), h).with_color(colour));
        }
        if let Some(bins) = free_bins {
            free.push(
                Series::line(format!("tap {tap}"), display_histogram(vs, bins)).with_color(colour),
            );
        }
        let tail = pooled
            .free_volume_tail
            .as_ref()
            .map_or("no tail".to_string(), |t| {
                format!(
                    "v₀ = {} ({} triangles above {})",
                    pm(t.v0, t.v0_error),
                    t.samples,
                    t.from
                )
            });
        s.compare(
            format!("tap {tap} (point {first}, {} replicas pooled)", parts.len()),
            format!(
                "⟨ζ⟩ = {:.4}, ⟨v⟩ = {:.4}, bulk packing fraction {:.4}, {tail}",
                pooled.shape_factor_mean, pooled.free_volume_mean, pooled.packing_fraction
            ),
            "thesis: P(v) has an exponential tail; compare the shapes of figs. 5.x".to_string(),
        );
    }
    zeta.push(
        Series::line(
            "",
            vec![
                (6.0 / (std::f64::consts::PI * 3f64.sqrt()), 0.0),
                (
                    6.0 / (std::f64::consts::PI * 3f64.sqrt()),
                    zeta_max.max(1.0),
                ),
            ],
        )
        .with_color(Color::BLACK)
        .with_dash(Dash::Dotted),
    );
    s.chart(
        "tapping_shape_factor",
        "P(ζ) of the closed Voronoi cells at stored taps, pooled over replicas (unit area; \
         display bins, up to the 99.5th percentile); dotted: ζ of the regular hexagon, 6/(π√3).",
        zeta,
    );
    s.chart(
        "tapping_free_volume",
        "P(v) of the Delaunay free volumes (triangle area not covered by disks, in disk areas) \
         at stored taps, pooled over replicas (unit area; display bins, up to the 99.5th \
         percentile), log scale: the tail is exponential.",
        free,
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_histogram_has_unit_area_up_to_its_cut() {
        // Uniform values on [0, 1): density 1 in every bin, so the area shown is the range
        // shown (the pooled 99.5th percentile, here with v's first quarter counted twice).
        let v: Vec<f64> = (0..10_000).map(|k| k as f64 / 10_000.0).collect();
        let bins = display_bins(&[&v, &v[..2500]]).unwrap();
        assert_eq!(bins.2, 33, "√2500/1.5 bins");
        let h = display_histogram(&v, bins);
        assert_eq!(h.len(), 33);
        let area: f64 = h.iter().map(|p| p.1 * bins.1).sum();
        let range = bins.1 * bins.2 as f64;
        assert!(range > 0.99 && range < 1.0, "range {range}");
        assert!((area - range).abs() < 1e-3, "area {area}, range {range}");
        assert!(h.iter().all(|p| (p.1 - 1.0).abs() < 0.01), "{h:?}");
        assert!(display_bins(&[&[1.0]]).is_none());
    }
}
