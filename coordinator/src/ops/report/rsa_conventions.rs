//! The chapter-9 report's comparison of the two conventions (docs/rsa.md#conventions): the
//! jamming coverages, the equilibrium coverages of the constant points, P_des^B, and their
//! curves side by side at the P_des both conventions ran.

use crate::ops::report::page::{Section, pm, spread};
use crate::ops::report::thesis_reference as thesis;
use plot::{Chart, Color, Dash, LegendPos, PALETTE, Scale, Series};
use worker::analysis::rsa::{RsaPoint, constants, p_at_equilibrium};
use worker::models::rsa::{Convention, equilibrium_coverage, jamming_coverage};

/// The legend label of a constant P_des.
pub fn p_label(p: f64) -> String {
    format!("P_{{des}} = {p}")
}

/// The two conventions side by side: θ(t) at the constant P_des both have, and the numbers
/// whose difference is the point (jamming, θ_∞ against table 9.2.1, P_des^B).
pub fn side_by_side(thesis_pts: &[&RsaPoint], text_pts: &[&RsaPoint]) -> Section {
    let mut s = Section::new("The two conventions side by side (thesis numbers against both)");
    let (ct, cx) = (constants(thesis_pts), constants(text_pts));
    let common: Vec<(f64, &RsaPoint, &RsaPoint)> = ct
        .iter()
        .filter_map(|(p, a)| {
            cx.iter()
                .find(|(q, _)| (q - p).abs() < 1e-12)
                .map(|(_, b)| (*p, *a, *b))
        })
        .collect();
    let (jt, jx) = (
        jamming_coverage(Convention::Thesis),
        jamming_coverage(Convention::Text),
    );
    s.compare(
        "jamming coverage, P_des = 0",
        format!("thesis convention: exact {jt:.6}; text convention: exact {jx:.6}"),
        format!("thesis: {}", thesis::RSA_JAMMING),
    );
    for (p, a, b) in &common {
        let entry = |pt: &RsaPoint| pt.late().map_or("–".into(), |l| pm(l.theta, l.sem));
        let reference = thesis::rsa_equilibrium(*p)
            .map_or("not in table 9.2.1".into(), |v| format!("table 9.2.1: {v}"));
        s.compare(
            format!("θ at the last bin, P_des = {p}"),
            format!(
                "thesis convention: {}; text convention: {} (exact θ_eq {:.4})",
                entry(a),
                entry(b),
                equilibrium_coverage(Convention::Text, *p).unwrap_or(f64::NAN)
            ),
            reference,
        );
    }
    let pb = |c: Convention, consts: &[(f64, &RsaPoint)]| {
        p_at_equilibrium(c, consts, jamming_coverage(c)).map_or("–".into(), |(p, e)| {
            if e > 0.0 { pm(p, e) } else { format!("{p:.4}") }
        })
    };
    s.compare(
        "P_des^B: θ_eq(P_des) = θ_jam",
        format!(
            "thesis convention: {}; text convention: {}",
            pb(Convention::Thesis, &ct),
            pb(Convention::Text, &cx)
        ),
        format!("thesis: ≈ {}", thesis::RSA_P_B),
    );
    let (t_min, t_max) = common
        .iter()
        .flat_map(|(_, a, b)| a.coverage.iter().chain(&b.coverage).map(|r| r.0))
        .fold((f64::INFINITY, 0.0f64), |acc, t| {
            (acc.0.min(t), acc.1.max(t))
        });
    let mut chart = Chart::new(
        "The two conventions: θ(t) at equal P_{des}",
        "t (attempts per site)",
        "θ(t)",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_legend(LegendPos::BottomRight)
    .with_grid(true);
    for (k, (p, a, b)) in spread(&common, PALETTE.len()).into_iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        chart.push(
            Series::line(
                format!("{}, thesis", p_label(p)),
                a.coverage.iter().map(|r| (r.0, r.1)).collect(),
            )
            .with_color(colour),
        );
        chart.push(
            Series::line(
                format!("{}, text", p_label(p)),
                b.coverage.iter().map(|r| (r.0, r.1)).collect(),
            )
            .with_color(colour)
            .with_dash(Dash::Dashed),
        );
    }
    if t_max > 0.0 {
        for (name, j, dash) in [
            ("θ_{jam}, thesis convention", jt, Dash::Dotted),
            ("θ_{jam}, text convention", jx, Dash::DashDot),
        ] {
            chart.push(
                Series::line(name, vec![(t_min, j), (t_max, j)])
                    .with_color(Color::BLACK)
                    .with_dash(dash),
            );
        }
    }
    if !common.is_empty() {
        s.chart(
            "rsa_conventions",
            "Mean coverage θ(t) at the same constant P_des in the two conventions: solid, \
             `thesis` (adsorption tries both directions, a dimer leaves at rate P_des); dashed, \
             `text` (one direction, a dimer leaves at rate 2·P_des); the two exact jamming \
             coverages.",
            chart,
        );
    }
    s
}
