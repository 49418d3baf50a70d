//! The Mittag-Leffler function E_α(−x) on the negative real axis, 0 < α ≤ 1, x ≥ 0.
//!
//! PLACEHOLDER: delegates to a plain power series / exact cases until the composite method of
//! the numerics issue lands. Do not rely on accuracy beyond x ≈ 2.

/// E_α(−x) for 0 < α ≤ 1 and x ≥ 0.
pub fn ml_neg(alpha: f64, x: f64) -> f64 {
    if alpha == 1.0 {
        return (-x).exp();
    }
    // series Σ (−x)^k / Γ(αk+1): temporary
    let mut sum = 0.0;
    let mut k = 0.0f64;
    loop {
        let term = (-x).powf(k) / gamma(alpha * k + 1.0);
        sum += term;
        if term.abs() < 1e-17 * sum.abs().max(1e-300) || k > 400.0 {
            break;
        }
        k += 1.0;
    }
    sum
}

fn gamma(z: f64) -> f64 {
    // Lanczos (g = 7, n = 9); temporary
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if z < 0.5 {
        std::f64::consts::PI / ((std::f64::consts::PI * z).sin() * gamma(1.0 - z))
    } else {
        let z = z - 1.0;
        let mut x = G[0];
        for (i, g) in G.iter().enumerate().skip(1) {
            x += g / (z + i as f64);
        }
        let t = z + 7.5;
        (2.0 * std::f64::consts::PI).sqrt() * t.powf(z + 0.5) * (-t).exp() * x
    }
}
