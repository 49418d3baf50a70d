//! Log-spaced time bins (docs/fractional.md#time-bins): `M` bins with edges
//! `t_m = t_min·(t_max/t_min)^((m−1)/M)`, `m = 1..M+1`, shared by every model whose observable
//! is a function of time.

use serde::{Deserialize, Serialize};

/// `count` log-spaced bins between `t_min` and `t_max` (both > 0, `t_min < t_max`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogBins {
    /// Left edge of the first bin (model time units), > 0.
    pub t_min: f64,
    /// Right edge of the last bin, > `t_min`.
    pub t_max: f64,
    /// Number of bins, ≥ 1.
    pub count: u32,
}

impl LogBins {
    /// Edge `m` for `m = 0..=count` (edge 0 is `t_min`, edge `count` is `t_max`).
    pub fn edge(&self, m: u32) -> f64 {
        if m == 0 {
            return self.t_min;
        }
        if m == self.count {
            return self.t_max;
        }
        self.t_min * (self.t_max / self.t_min).powf(f64::from(m) / f64::from(self.count))
    }

    /// All `count + 1` edges.
    pub fn edges(&self) -> Vec<f64> {
        (0..=self.count).map(|m| self.edge(m)).collect()
    }

    /// Geometric centre of bin `m` (`0..count`): the time at which the `point` estimator samples.
    pub fn centre(&self, m: u32) -> f64 {
        (self.edge(m) * self.edge(m + 1)).sqrt()
    }

    /// All `count` geometric centres.
    pub fn centres(&self) -> Vec<f64> {
        (0..self.count).map(|m| self.centre(m)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_are_log_spaced_and_hit_the_ends() {
        let b = LogBins {
            t_min: 1.0,
            t_max: 1e4,
            count: 4,
        };
        let e = b.edges();
        assert_eq!(e.len(), 5);
        assert_eq!(e[0], 1.0);
        assert_eq!(e[4], 1e4);
        for (m, want) in [(1, 10.0), (2, 100.0), (3, 1000.0)] {
            assert!((e[m] / want - 1.0).abs() < 1e-14, "edge {m} = {}", e[m]);
        }
        assert!((b.centre(0) - 10f64.sqrt()).abs() < 1e-12);
    }
}
