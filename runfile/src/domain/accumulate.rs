//! Exact, order-independent ensemble accumulators.
//!
//! Values arrive as integer quanta (see `worker::models::Observable`). Per bin we keep the
//! count n, Σq (i128) and Σq² (u128), all exact, so merging in any order, for any worker count
//! or unit size, gives the same bits. The standard error comes from the exact integer
//! numerator n·Σq² − (Σq)² (256-bit), so there is no cancellation.

use proto::wire::ABSENT;

/// Largest |q| accepted: keeps Σq² exact in u128 for up to 2^27 realizations.
pub const MAX_QUANTUM: i64 = 1 << 50;

/// Per-bin exact sums of one observable. Its serde form (the run file's `/sums` channel) keeps
/// every integer exact: JSON integers of any size.
#[derive(
    Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
pub struct BinSums {
    /// Number of values per bin.
    pub n: Vec<u64>,
    /// Σq per bin.
    pub sum: Vec<i128>,
    /// Σq² per bin.
    pub sum_sq: Vec<u128>,
}

/// A value out of the exactly representable range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("value {value} in bin {bin} is outside the exact range ±2^50")]
pub struct OutOfRange {
    /// Bin index.
    pub bin: usize,
    /// The offending quantum.
    pub value: i64,
}

/// Ensemble statistics of one bin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BinStats {
    /// Mean, in quanta.
    pub mean: f64,
    /// Standard error of the mean, in quanta (NaN for n < 2).
    pub sem: f64,
    /// Number of values.
    pub n: u64,
}

impl BinSums {
    /// Zeroed sums over `bins` bins.
    pub fn new(bins: usize) -> Self {
        Self {
            n: vec![0; bins],
            sum: vec![0; bins],
            sum_sq: vec![0; bins],
        }
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.n.len()
    }

    /// Whether there are no bins.
    pub fn is_empty(&self) -> bool {
        self.n.is_empty()
    }

    /// Adds `values` to bins `first..first + values.len()`; [`ABSENT`] values are skipped.
    pub fn add(&mut self, first: usize, values: &[i64]) -> Result<(), OutOfRange> {
        if first + values.len() > self.len() {
            return Err(OutOfRange {
                bin: first + values.len() - 1,
                value: 0,
            });
        }
        for (i, &q) in values.iter().enumerate() {
            if q == ABSENT {
                continue;
            }
            if !(-MAX_QUANTUM..=MAX_QUANTUM).contains(&q) {
                return Err(OutOfRange {
                    bin: first + i,
                    value: q,
                });
            }
            let b = first + i;
            self.n[b] += 1;
            self.sum[b] += i128::from(q);
            self.sum_sq[b] += (i128::from(q) * i128::from(q)) as u128;
        }
        Ok(())
    }

    /// Adds another accumulator of the same shape (exact, commutative, associative).
    pub fn merge(&mut self, other: &BinSums) {
        for b in 0..self.len() {
            self.n[b] += other.n[b];
            self.sum[b] += other.sum[b];
            self.sum_sq[b] += other.sum_sq[b];
        }
    }

    /// Mean and standard error of bin `b`, in quanta.
    pub fn stats(&self, b: usize) -> BinStats {
        let n = self.n[b];
        if n == 0 {
            return BinStats {
                mean: f64::NAN,
                sem: f64::NAN,
                n,
            };
        }
        let mean = ratio_to_f64(self.sum[b], u128::from(n));
        if n < 2 {
            return BinStats {
                mean,
                sem: f64::NAN,
                n,
            };
        }
        // n·Σq² − (Σq)² ≥ 0, exact in 256 bits.
        let a = mul_wide(u128::from(n), self.sum_sq[b]);
        let s = self.sum[b].unsigned_abs();
        let c = mul_wide(s, s);
        let num = sub_wide(a, c);
        // sem² = num / (n²(n−1))
        let den = (n as f64) * (n as f64) * ((n - 1) as f64);
        let sem = (wide_to_f64(num) / den).sqrt();
        BinStats { mean, sem, n }
    }
}

/// a/b correctly rounded enough for reporting (b > 0): integer part and remainder separately.
fn ratio_to_f64(a: i128, b: u128) -> f64 {
    let neg = a < 0;
    let ua = a.unsigned_abs();
    let q = ua / b;
    let r = ua % b;
    let v = q as f64 + (r as f64) / (b as f64);
    if neg { -v } else { v }
}

/// 128×128 → 256-bit product as (high, low).
fn mul_wide(a: u128, b: u128) -> (u128, u128) {
    let (a1, a0) = (a >> 64, a & u128::from(u64::MAX));
    let (b1, b0) = (b >> 64, b & u128::from(u64::MAX));
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 64) + (p01 & u128::from(u64::MAX)) + (p10 & u128::from(u64::MAX));
    let lo = (p00 & u128::from(u64::MAX)) | (mid << 64);
    let hi = p11 + (p01 >> 64) + (p10 >> 64) + (mid >> 64);
    (hi, lo)
}

fn sub_wide(a: (u128, u128), b: (u128, u128)) -> (u128, u128) {
    let (lo, borrow) = a.1.overflowing_sub(b.1);
    let hi = a.0 - b.0 - u128::from(borrow);
    (hi, lo)
}

fn wide_to_f64(x: (u128, u128)) -> f64 {
    x.0 as f64 * 2f64.powi(128) + x.1 as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_multiply_matches_u128_where_it_fits_and_splits_beyond() {
        assert_eq!(mul_wide(3, 5), (0, 15));
        let (hi, lo) = mul_wide(u128::MAX, u128::MAX); // (2^128−1)² = 2^256 − 2^129 + 1
        assert_eq!(lo, 1);
        assert_eq!(hi, u128::MAX - 1);
    }

    #[test]
    fn mean_and_sem_are_exact_for_known_sets() {
        let mut s = BinSums::new(1);
        for q in [1, 2, 3, 4] {
            s.add(0, &[q]).unwrap();
        }
        let st = s.stats(0);
        assert_eq!(st.mean, 2.5);
        // sample variance 5/3, sem = sqrt(5/12)
        assert!(
            (st.sem - (5.0f64 / 12.0).sqrt()).abs() < 1e-15,
            "sem {}",
            st.sem
        );
    }

    #[test]
    fn no_cancellation_with_a_large_offset() {
        // values 2^49 + {0, 1}: float sums of squares would lose the variance entirely
        let base = 1i64 << 49;
        let mut s = BinSums::new(1);
        for i in 0..1000 {
            s.add(0, &[base + (i % 2)]).unwrap();
        }
        let st = s.stats(0);
        let want = (0.25f64 * 1000.0 / 999.0 / 1000.0).sqrt();
        assert!(
            (st.sem / want - 1.0).abs() < 1e-12,
            "sem {} want {want}",
            st.sem
        );
    }

    #[test]
    fn merge_order_does_not_change_a_bit() {
        let mut parts: Vec<BinSums> = (0..7)
            .map(|k| {
                let mut s = BinSums::new(3);
                s.add(0, &[k, -k * 3, ABSENT]).unwrap();
                s.add(2, &[k * k]).unwrap();
                s
            })
            .collect();
        let mut a = BinSums::new(3);
        for p in &parts {
            a.merge(p);
        }
        parts.reverse();
        let mut b = BinSums::new(3);
        for p in &parts {
            b.merge(p);
        }
        assert_eq!(a, b);
        assert_eq!(a.n, vec![7, 7, 7]);
    }

    #[test]
    fn out_of_range_values_are_refused() {
        let mut s = BinSums::new(2);
        assert!(s.add(1, &[MAX_QUANTUM + 1]).is_err());
        assert!(s.add(1, &[0, 0]).is_err());
    }
}
