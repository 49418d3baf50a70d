//! Elementary functions written out — `ln`, `exp` and `sin` on [0, π] — so that the waiting-time
//! kernel gives the same bits on every platform (the platform's libm picks its own variant at
//! run time) and so that a loop over them is branch-free and vectorises.
//!
//! `ln` and `exp` follow the classic argument reductions of Sun's fdlibm (W. Kahan, K. C. Ng):
//! ln(2^k·m) = k·ln 2 + 2·atanh((m−1)/(m+1)) with m in [√½, √2), and exp(y) = 2^k·e^r with
//! |r| ≤ ln2/2 and a rational form of e^r; their minimax coefficients are fdlibm's. Both are
//! within one ulp of the exact value (tested against `f64::ln`, `f64::exp`).

use std::f64::consts::PI;

const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // ln 2 with its last 32 bits zero
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // ln 2 − LN2_HI
/// 2^52 as a double: `from_bits(2^52-bits | n) − 2^52` is n, exactly, for n < 2^52.
const TWO52: f64 = 4_503_599_627_370_496.0;
/// 1.5·2^52: adding and subtracting it rounds a double of magnitude < 2^51 to an integer.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// ln(x) for a positive normal finite x, within one ulp. (No check of the domain: a caller
/// passes uniforms in (0, 1) or positive ratios of sines.)
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    // 2/3, 2/5, 2/7, … adjusted (minimax on s² ≤ 0.0295), as bit patterns
    const LG: [f64; 7] = [
        f64::from_bits(0x3fe5_5555_5555_5593),
        f64::from_bits(0x3fd9_9999_9997_fa04),
        f64::from_bits(0x3fd2_4924_9422_9359),
        f64::from_bits(0x3fcc_71c5_1d8e_78af),
        f64::from_bits(0x3fc7_4664_96cb_03de),
        f64::from_bits(0x3fc3_9a09_d078_c69f),
        f64::from_bits(0x3fc2_f112_df3e_5244),
    ];
    let bits = x.to_bits();
    // the biased exponent, as a double (exact: it is below 2^11)
    let biased = f64::from_bits(TWO52.to_bits() | (bits >> 52)) - TWO52;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let big = m > std::f64::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let k = biased - if big { 1022.0 } else { 1023.0 };
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG[1] + w * (LG[3] + w * LG[5]));
    let t2 = z * (LG[0] + w * (LG[2] + w * (LG[4] + w * LG[6])));
    let r = t2 + t1;
    k * LN2_HI - ((hfsq - (s * (hfsq + r) + k * LN2_LO)) - f)
}

/// e^y for any finite y, within one ulp where the result is normal; +∞ above ≈ 709.78, 0
/// below ≈ −745 (gradual underflow between).
#[inline(always)]
pub fn exp(y: f64) -> f64 {
    // 1/6, −1/360, 1/15120, … adjusted (minimax on |r| ≤ ln2/2), as bit patterns
    const P: [f64; 5] = [
        f64::from_bits(0x3fc5_5555_5555_553e),
        f64::from_bits(0xbf66_c16c_16be_bd93),
        f64::from_bits(0x3f11_566a_af25_de2c),
        f64::from_bits(0xbebb_bd41_c5d2_6bf1),
        f64::from_bits(0x3e66_3769_72be_a4d0),
    ];
    const INV_LN2: f64 = std::f64::consts::LOG2_E;
    // beyond ±1400 the result is 0 or ∞ anyway; inside, k = round(y/ln 2) splits into two
    // halves of magnitude ≤ 1010 whose powers of two are normal
    let y = y.clamp(-1400.0, 1400.0);
    let shifted = y * INV_LN2 + ROUND;
    let kf = shifted - ROUND;
    let ki = (shifted.to_bits() as i64).wrapping_sub(ROUND.to_bits() as i64);
    let hi = y - kf * LN2_HI;
    let lo = kf * LN2_LO;
    let r = hi - lo;
    let t = r * r;
    let c = r - t * (P[0] + t * (P[1] + t * (P[2] + t * (P[3] + t * P[4]))));
    let er = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    let k1 = ki >> 1;
    let k2 = ki - k1;
    let p1 = f64::from_bits(((k1 + 1023) as u64) << 52);
    let p2 = f64::from_bits(((k2 + 1023) as u64) << 52);
    er * p1 * p2
}

/// sin(x) for 0 ≤ x ≤ π: reflected onto [0, π/2] with a two-part π (so values near π keep
/// their relative accuracy), then the Taylor series through x^21, whose truncation error on
/// [0, π/2] is below 2e-18. Accurate to a few ulp (tested against `f64::sin`).
#[inline(always)]
pub fn sin_0_pi(x: f64) -> f64 {
    const PI_LO: f64 = 1.224_646_799_147_353_2e-16; // π − f64(π)
    const C: [f64; 10] = [
        -0.166_666_666_666_666_66,
        0.008_333_333_333_333_333,
        -0.000_198_412_698_412_698_4,
        2.755_731_922_398_589_3e-6,
        -2.505_210_838_544_172e-8,
        1.605_904_383_682_161_3e-10,
        -7.647_163_731_819_816e-13,
        2.811_457_254_345_520_6e-15,
        -8.220_635_246_624_33e-18,
        1.957_294_106_339_126_3e-20,
    ];
    let y = if x > std::f64::consts::FRAC_PI_2 {
        (PI - x) + PI_LO
    } else {
        x
    };
    let y2 = y * y;
    let mut p = C[9];
    for &c in C[..9].iter().rev() {
        p = p * y2 + c;
    }
    y + y * y2 * p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two positive finite doubles.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// A fixed sequence of doubles spread over `lo..hi` on a log scale.
    fn log_spread(lo: f64, hi: f64, n: u32) -> impl Iterator<Item = f64> {
        let (a, b) = (lo.ln(), hi.ln());
        (0..=n).map(move |i| (a + (b - a) * f64::from(i) / f64::from(n)).exp())
    }

    #[test]
    fn ln_is_within_one_ulp_of_libm() {
        let mut worst = 0;
        let xs = log_spread(1e-300, 1e300, 400_000)
            .chain(log_spread(0.5, 2.0, 400_000))
            .chain([
                1.0,
                2.0,
                0.5,
                f64::MIN_POSITIVE,
                f64::MAX,
                1.0 + f64::EPSILON,
            ]);
        for x in xs {
            worst = worst.max(ulps(ln(x).abs(), x.ln().abs()));
        }
        assert!(worst <= 1, "worst {worst} ulp");
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn exp_is_within_one_ulp_of_libm_and_saturates() {
        let mut worst = 0;
        for i in 0..=800_000 {
            let y = -708.0 + 1417.0 * f64::from(i) / 800_000.0;
            worst = worst.max(ulps(exp(y), y.exp()));
        }
        assert!(worst <= 1, "worst {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert_eq!(exp(5000.0), f64::INFINITY);
        assert_eq!(exp(-5000.0), 0.0);
        let sub = exp(-740.0);
        assert!(
            sub > 0.0 && (sub / (-740.0f64).exp() - 1.0).abs() < 1e-10,
            "{sub:e}"
        );
    }

    #[test]
    fn sin_matches_libm_to_a_few_ulp_over_zero_to_pi() {
        let mut worst = 0.0f64;
        for i in 1..200_000 {
            let x = PI * f64::from(i) / 200_000.0;
            let rel = (sin_0_pi(x) - x.sin()).abs() / x.sin();
            worst = worst.max(rel);
        }
        for x in [1e-300, 1e-20, 1e-8, PI - 1e-9] {
            let rel = (sin_0_pi(x) - x.sin()).abs() / x.sin();
            worst = worst.max(rel);
        }
        assert!(worst < 1e-15, "worst relative difference {worst:e}");
    }
}
