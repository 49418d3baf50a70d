//! The numbers the thesis reports (docs/tapping.md#numbers-the-thesis-reports, docs/rsa.md and
//! the chapters they cite), as clearly labelled
//! reference data for the report's tables: they are shown beside a run's fitted values, never
//! used to compute anything and never tuned to. Each constant says where it comes from.

/// Table 4.2, ML fits of tapping MD: (ξ in %, τ_r of type A, τ_r of type B (taps), α of type A,
/// α of type B).
pub const TAPPING_ML_FITS: [(f64, f64, f64, f64, f64); 9] = [
    (0.1, 163.0, 95.0, 0.760, 0.690),
    (0.2, 78.0, 45.0, 0.860, 0.710),
    (0.3, 67.0, 32.0, 0.870, 0.740),
    (0.5, 42.0, 22.0, 0.878, 0.780),
    (0.7, 31.0, 17.0, 0.890, 0.815),
    (1.0, 26.0, 14.0, 0.900, 0.850),
    (2.0, 19.0, 10.0, 0.945, 0.890),
    (3.0, 17.0, 7.0, 0.956, 0.910),
    (5.0, 13.0, 5.0, 0.960, 0.950),
];

/// Steady-state densities of type A disks (ch. 4): (ξ in %, ρ).
pub const TAPPING_STEADY_DENSITY_A: [(f64, f64); 4] =
    [(1.0, 0.876), (2.0, 0.868), (3.0, 0.863), (5.0, 0.832)];

/// Initial packing height (ch. 4), in box heights.
pub const TAPPING_INITIAL_HEIGHT: f64 = 0.35;

/// Memory runs (ch. 6): the density both histories share at taps 30 and 39.
pub const TAPPING_MEMORY_DENSITY: f64 = 0.828;

/// The tapping row of table 4.2 for intensity `xi_percent` and type A (`type_a`) or B:
/// (τ_r, α), if the table has that ξ.
pub fn tapping_ml_fit(xi_percent: f64, type_a: bool) -> Option<(f64, f64)> {
    TAPPING_ML_FITS
        .iter()
        .find(|r| (r.0 - xi_percent).abs() < 1e-9)
        .map(|r| if type_a { (r.1, r.3) } else { (r.2, r.4) })
}

/// The thesis's steady density of type A at `xi_percent`, if it reports one.
pub fn tapping_steady_density(xi_percent: f64) -> Option<f64> {
    TAPPING_STEADY_DENSITY_A
        .iter()
        .find(|r| (r.0 - xi_percent).abs() < 1e-9)
        .map(|r| r.1)
}

/// Fractional model (eq. 8.1.30): the thesis's γ values and their orders α = γ/(1+γ):
/// (γ as text, α).
pub const FRACTIONAL_ORDERS: [(&str, f64); 5] = [
    ("3/7", 0.3),
    ("2/3", 0.4),
    ("1", 0.5),
    ("11/9", 0.55),
    ("3/2", 0.6),
];

/// Fig. 8.3.2: the density ρ_w both memory runs (γ = 3/2 and 11/9) reach at t_w.
pub const FRACTIONAL_MEMORY_RHO_W: f64 = 0.5624;

/// Fig. 8.3.2: the time t_w at which they reach it.
pub const FRACTIONAL_MEMORY_T_W: f64 = 1.654e4;

/// RSA (9.2, eq. 9.2.1): exponent γ of t_θ ∝ P_des^(−γ) at small P_des, and its error.
pub const RSA_T_THETA_EXPONENT: (f64, f64) = (0.892, 0.005);

/// RSA (9.2.3, fig. 9.2.3): the thesis's fit P_min(θ) = P_1 + P_2·exp(−λθ): (P_1, P_2, λ).
pub const RSA_P_MIN_FIT: (f64, f64, f64) = (-5.915e-2, 32.30, 6.393);

/// RSA (9.2.3): time saved by the density-controlled protocol against the best constant P_des
/// for θ ∈ (0.965, 0.985): from 29 % to 40 %.
pub const RSA_DENSITY_PROTOCOL_SAVING: (f64, f64) = (0.29, 0.40);

/// RSA (9.2.3): the coverage window of [`RSA_DENSITY_PROTOCOL_SAVING`].
pub const RSA_DENSITY_SAVING_WINDOW: (f64, f64) = (0.965, 0.985);

/// RSA (9.2.3): time saved by the density-controlled protocol for θ ∈ (0.93, 0.96): 25 %.
pub const RSA_DENSITY_PROTOCOL_SAVING_MID: f64 = 0.25;

/// RSA (9.2.3): the coverage window of [`RSA_DENSITY_PROTOCOL_SAVING_MID`].
pub const RSA_DENSITY_SAVING_WINDOW_MID: (f64, f64) = (0.93, 0.96);

/// RSA (ch. 9, fig. 9.2.1): the jamming coverage of dimers at P_des = 0.
pub const RSA_JAMMING: f64 = 0.8766;

/// RSA (9.2.2): the time t_1 ≈ 12 around which all θ(t) curves of fig. 9.2.1 cross, and the
/// coverage θ^(1) ≈ 0.8783 there.
pub const RSA_CROSSING: (f64, f64) = (12.0, 0.8783);

/// RSA (9.2, fig. 9.2.1): the window 15 ≲ t ≲ 500 in which P_des = 0.030 gives a higher
/// coverage than P_des = 0.010: (P_des ahead, P_des behind, t from, t to).
pub const RSA_HIGHER_P_AHEAD: (f64, f64, f64, f64) = (0.030, 0.010, 15.0, 500.0);

/// RSA (ch. 10, conclusions): P_des^B ≈ 0.10, the P_des above which the equilibrium coverage
/// is below the jamming coverage.
pub const RSA_P_B: f64 = 0.10;

/// RSA, table 9.2.1: equilibrium coverage θ_∞ per P_des, every row.
pub const RSA_EQUILIBRIUM_TABLE: [(f64, f64); 27] = [
    (0.0010, 0.9882),
    (0.0015, 0.9876),
    (0.0020, 0.9864),
    (0.0025, 0.9851),
    (0.0030, 0.9836),
    (0.0035, 0.9823),
    (0.0040, 0.9809),
    (0.0045, 0.9798),
    (0.0050, 0.9786),
    (0.0055, 0.9777),
    (0.0060, 0.9765),
    (0.0065, 0.9756),
    (0.0070, 0.9744),
    (0.0075, 0.9738),
    (0.0080, 0.9728),
    (0.0085, 0.9719),
    (0.0090, 0.9710),
    (0.0095, 0.9701),
    (0.0100, 0.9694),
    (0.0150, 0.9622),
    (0.0200, 0.9561),
    (0.0250, 0.9510),
    (0.0300, 0.9453),
    (0.0350, 0.9409),
    (0.0400, 0.9355),
    (0.0450, 0.9319),
    (0.0500, 0.9279),
];

/// The row of table 9.2.1 at `p_des`, if it has one.
pub fn rsa_equilibrium(p_des: f64) -> Option<f64> {
    RSA_EQUILIBRIUM_TABLE
        .iter()
        .find(|r| (r.0 - p_des).abs() < 1e-12)
        .map(|r| r.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookups_find_the_tables_rows_and_nothing_else() {
        assert_eq!(tapping_ml_fit(1.0, true), Some((26.0, 0.900)));
        assert_eq!(tapping_ml_fit(1.0, false), Some((14.0, 0.850)));
        assert_eq!(tapping_ml_fit(4.0, true), None);
        assert_eq!(tapping_steady_density(3.0), Some(0.863));
        assert_eq!(rsa_equilibrium(0.0095), Some(0.9701));
        assert_eq!(rsa_equilibrium(0.0012), None);
        // table 9.2.1 falls with P_des, row by row
        assert!(
            RSA_EQUILIBRIUM_TABLE
                .windows(2)
                .all(|w| w[0].0 < w[1].0 && w[0].1 > w[1].1)
        );
        // α = γ/(1+γ) holds for every listed γ (eq. 8.1.30).
        for (g, a) in FRACTIONAL_ORDERS {
            let (n, d) = g.split_once('/').unwrap_or((g, "1"));
            let gamma: f64 = n.parse::<f64>().unwrap() / d.parse::<f64>().unwrap();
            assert!((gamma / (1.0 + gamma) - a).abs() < 1e-12, "{g}");
        }
    }

    #[test]
    fn the_density_protocols_defaults_are_the_thesiss_fit() {
        use worker::models::rsa::protocol::{DENSITY_LAMBDA, DENSITY_P1, DENSITY_P2};
        assert_eq!(RSA_P_MIN_FIT, (DENSITY_P1, DENSITY_P2, DENSITY_LAMBDA));
    }
}
