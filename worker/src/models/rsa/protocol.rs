//! Desorption-probability protocols P_des (docs/rsa.md#protocols): their textual forms,
//! validation, and the run-time [`Schedule`] that both algorithms ask for the P_des of an
//! elementary step.
//!
//! Convention shared by both algorithms: the elementary step that starts after `m` attempts
//! (clock t = m/L) uses P_des(t, state), where the state is the lattice as it was at the start
//! of that step. The stepwise and density-controlled protocols hold their initial value until
//! the coverage first reaches `theta_start` (after some step n_s, clock t_s = n_s/L).
//!
//! Forms (numbers in Rust's `f64` syntax, probabilities in [0, 1]):
//! - `const:P` — P_des = P for all t;
//! - `step:P0..P1/DP@DT` — P0 until t_s, then one step of DP towards P1 every DT time units
//!   (P0 − k·DP on [t_s + k·DT, t_s + (k+1)·DT)), then P1 for ever; DP > 0 is a magnitude and
//!   must divide |P1 − P0|;
//! - `linear:P0..P1@T1+DT` — P0 for t ≤ T1, linear from P0 to P1 on (T1, T1 + DT), P1 after
//!   (DT = 0 is a jump at T1);
//! - `density` or `density:P1,P2,LAMBDA` or `density:P1,P2,LAMBDA,PI` — PI (default 0.060)
//!   until t_s, then max(P_min(θ), [`DENSITY_FLOOR`]) with P_min(θ) = P1 + P2·exp(−LAMBDA·θ)
//!   clamped to [0, 1], θ the current coverage (defaults: the thesis's fit P1 = −5.915e-2,
//!   P2 = 32.30, LAMBDA = 6.393).
//!
//! The floor: a fit P_min(θ) with P1 < 0 reaches 0 below θ = 1 (the thesis's constants at
//! θ ≈ 0.986), and P_des = 0 freezes the lattice for good (no dimer can leave, so no gap can be
//! closed). The protocol therefore never goes below [`DENSITY_FLOOR`] = 5·10^−4, half the
//! smallest P_des of the thesis's grid (0.001): P_des > 0 on the whole of [θ_start, 1].
//!
//! The thesis's P_min fit belongs to its own convention (`thesis`, the default). In the `text`
//! convention, P_min(θ) = 0.060 at θ ≈ 0.876, while constant P_des = 0.060 holds the coverage
//! near θ_eq = 0.829 (no overshoot): with θ_start above ≈ 0.84 the latch never fires and
//! `density` behaves as `const:0.06`; with θ_start lower, P_min(θ) exceeds the P_des whose
//! equilibrium coverage is θ, so the coverage runs down to where P_min clamps at 1
//! (θ ≈ 0.42). Constants refitted to a convention go in `density:P1,P2,LAMBDA`.

use std::fmt;

/// Thesis fit constant P_1 of P_min(θ) = P_1 + P_2·exp(−λθ) (§9.2.3).
pub const DENSITY_P1: f64 = -5.915e-2;
/// Thesis fit constant P_2 of P_min(θ).
pub const DENSITY_P2: f64 = 32.30;
/// Thesis fit constant λ of P_min(θ).
pub const DENSITY_LAMBDA: f64 = 6.393;
/// Initial P_des of the density-controlled protocol (§9.2.3).
pub const DENSITY_INITIAL: f64 = 0.060;
/// Smallest P_des of the density-controlled protocol once it has started: 5·10^−4, half the
/// lowest P_des of the thesis's grid (0.001). Keeps P_des > 0 where a fit with P_1 < 0 crosses
/// zero (the thesis's constants at θ ≈ 0.986).
pub const DENSITY_FLOOR: f64 = 5e-4;

/// A parsed desorption protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Protocol {
    /// P_des = `p` at all times.
    Constant {
        /// P_des, in [0, 1].
        p: f64,
    },
    /// Stepwise from `from` to `to`, `steps` equal steps, one every `every` time units after
    /// the coverage first reaches `theta_start`.
    Step {
        /// P_des before the start and during the first interval, in [0, 1].
        from: f64,
        /// Final P_des, in [0, 1], ≠ `from`.
        to: f64,
        /// Number of steps, |to − from|/ΔP (≥ 1).
        steps: u32,
        /// Interval Δt between steps (time units, > 0).
        every: f64,
    },
    /// `from` until `t1`, linear to `to` over `ramp` time units, then `to`.
    Linear {
        /// Initial P_des, in [0, 1].
        from: f64,
        /// Final P_des, in [0, 1].
        to: f64,
        /// Start of the ramp t_1 (time units, ≥ 0).
        t1: f64,
        /// Duration Δt of the ramp (time units, ≥ 0; 0 is a jump at t_1).
        ramp: f64,
    },
    /// `initial` until the coverage first reaches `theta_start`, then P_min(θ) clamped to
    /// [[`DENSITY_FLOOR`], 1].
    Density {
        /// P_1 of P_min(θ) = P_1 + P_2·exp(−λθ).
        p1: f64,
        /// P_2 of P_min(θ).
        p2: f64,
        /// λ of P_min(θ).
        lambda: f64,
        /// P_des before the start, in [0, 1].
        initial: f64,
    },
}

impl Protocol {
    /// The density-controlled protocol with the thesis's constants.
    pub const THESIS_DENSITY: Protocol = Protocol::Density {
        p1: DENSITY_P1,
        p2: DENSITY_P2,
        lambda: DENSITY_LAMBDA,
        initial: DENSITY_INITIAL,
    };

    /// Whether the protocol waits for the coverage to reach `theta_start`.
    pub fn uses_theta_start(&self) -> bool {
        matches!(self, Protocol::Step { .. } | Protocol::Density { .. })
    }

    /// Whether P_des depends on the clock (and not only on the state).
    pub fn depends_on_time(&self) -> bool {
        matches!(self, Protocol::Step { .. } | Protocol::Linear { .. })
    }
}

impl fmt::Display for Protocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Protocol::Constant { p } => write!(f, "const:{p}"),
            Protocol::Step {
                from,
                to,
                steps,
                every,
            } => {
                write!(
                    f,
                    "step:{from}..{to}/{}@{every}",
                    (to - from).abs() / f64::from(steps)
                )
            }
            Protocol::Linear { from, to, t1, ramp } => write!(f, "linear:{from}..{to}@{t1}+{ramp}"),
            Protocol::Density {
                p1,
                p2,
                lambda,
                initial,
            } => {
                write!(f, "density:{p1},{p2},{lambda},{initial}")
            }
        }
    }
}

fn number(s: &str, what: &str) -> Result<f64, String> {
    let s = s.trim();
    let x: f64 = s
        .parse()
        .map_err(|_| format!("{what}: `{s}` is not a number"))?;
    if !x.is_finite() {
        return Err(format!("{what}: `{s}` is not finite"));
    }
    Ok(x)
}

fn probability(s: &str, what: &str) -> Result<f64, String> {
    let x = number(s, what)?;
    if !(0.0..=1.0).contains(&x) {
        return Err(format!("{what} = {x} is not a probability in [0, 1]"));
    }
    Ok(x)
}

fn range(s: &str, form: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("expected `P0..P1` in `{form}`, got `{s}`"))?;
    Ok((probability(a, "P0")?, probability(b, "P1")?))
}

/// Parses a protocol string (forms in the module documentation). The error says what is wrong
/// in words fit for the user.
pub fn parse_protocol(s: &str) -> Result<Protocol, String> {
    let s = s.trim();
    let (kind, rest) = match s.split_once(':') {
        Some((k, r)) => (k.trim(), Some(r.trim())),
        None => (s, None),
    };
    let wrap = |e: String| format!("protocol `{s}`: {e}");
    match (kind, rest) {
        ("const", Some(r)) => Ok(Protocol::Constant {
            p: probability(r, "P").map_err(wrap)?,
        }),
        ("step", Some(r)) => parse_step(r).map_err(wrap),
        ("linear", Some(r)) => parse_linear(r).map_err(wrap),
        ("density", None) => Ok(Protocol::THESIS_DENSITY),
        ("density", Some(r)) => parse_density(r).map_err(wrap),
        ("const" | "step" | "linear", None) => {
            Err(wrap(format!("`{kind}` needs parameters after `:`")))
        }
        _ => Err(wrap(
            "unknown protocol; expected `const:P`, `step:P0..P1/DP@DT`, `linear:P0..P1@T1+DT` \
             or `density[:P1,P2,LAMBDA[,PI]]`"
                .into(),
        )),
    }
}

fn parse_step(r: &str) -> Result<Protocol, String> {
    const FORM: &str = "step:P0..P1/DP@DT";
    let (ps, every) = r
        .split_once('@')
        .ok_or_else(|| format!("expected `{FORM}`"))?;
    let (range_s, dp) = ps
        .split_once('/')
        .ok_or_else(|| format!("expected `{FORM}`"))?;
    let (from, to) = range(range_s, FORM)?;
    let dp = number(dp, "DP")?;
    let every = number(every, "DT")?;
    if dp == 0.0 {
        return Err("DP = 0: the protocol would never step".into());
    }
    if dp < 0.0 {
        return Err(format!(
            "DP = {dp} < 0: DP is the size of a step; the direction comes from P0..P1"
        ));
    }
    if from == to {
        return Err(format!(
            "P0 = P1 = {from}: nothing to step (use `const:{from}`)"
        ));
    }
    if every <= 0.0 {
        return Err(format!("DT = {every} must be > 0"));
    }
    let ratio = (to - from).abs() / dp;
    let steps = ratio.round();
    if (ratio - steps).abs() > 1e-6 * ratio.max(1.0) || steps < 1.0 {
        return Err(format!(
            "|P1 − P0| = {} is not a whole number of steps of DP = {dp} (ratio {ratio})",
            (to - from).abs()
        ));
    }
    if steps > f64::from(u32::MAX) {
        return Err(format!("{steps} steps is too many"));
    }
    Ok(Protocol::Step {
        from,
        to,
        steps: steps as u32,
        every,
    })
}

fn parse_linear(r: &str) -> Result<Protocol, String> {
    const FORM: &str = "linear:P0..P1@T1+DT";
    let (range_s, times) = r
        .split_once('@')
        .ok_or_else(|| format!("expected `{FORM}`"))?;
    let (from, to) = range(range_s, FORM)?;
    // T1 may be written with an exponent (`1e+1`), so split at the last `+` not part of one
    let split = times
        .char_indices()
        .rev()
        .find(|&(i, c)| c == '+' && i > 0 && !matches!(times.as_bytes()[i - 1], b'e' | b'E'))
        .map(|(i, _)| i)
        .ok_or_else(|| format!("expected `{FORM}`"))?;
    let t1 = number(&times[..split], "T1")?;
    let ramp = number(&times[split + 1..], "DT")?;
    if t1 < 0.0 {
        return Err(format!("T1 = {t1} must be ≥ 0"));
    }
    if ramp < 0.0 {
        return Err(format!("DT = {ramp} must be ≥ 0"));
    }
    Ok(Protocol::Linear { from, to, t1, ramp })
}

fn parse_density(r: &str) -> Result<Protocol, String> {
    let parts: Vec<&str> = r.split(',').collect();
    if parts.len() != 3 && parts.len() != 4 {
        return Err(format!(
            "expected `density:P1,P2,LAMBDA` or `density:P1,P2,LAMBDA,PI`, got {} values",
            parts.len()
        ));
    }
    let p1 = number(parts[0], "P1")?;
    let p2 = number(parts[1], "P2")?;
    let lambda = number(parts[2], "LAMBDA")?;
    let initial = match parts.get(3) {
        Some(s) => probability(s, "PI")?,
        None => DENSITY_INITIAL,
    };
    Ok(Protocol::Density {
        p1,
        p2,
        lambda,
        initial,
    })
}

/// P_min(θ) = P_1 + P_2·exp(−λθ), clamped to [0, 1].
#[inline]
pub fn p_min(p1: f64, p2: f64, lambda: f64, theta: f64) -> f64 {
    (p1 + p2 * (-lambda * theta).exp()).clamp(0.0, 1.0)
}

/// P_des of the started density-controlled protocol at coverage θ: P_min(θ), raised to
/// [`DENSITY_FLOOR`] where it falls below it (it never exceeds 1).
#[inline]
pub fn density_p_des(p1: f64, p2: f64, lambda: f64, theta: f64) -> f64 {
    p_min(p1, p2, lambda, theta).max(DENSITY_FLOOR)
}

/// The protocol of one lattice while it runs: the protocol, the lattice size, and when the
/// coverage first reached `theta_start` (for the protocols that wait for it).
#[derive(Debug, Clone)]
pub struct Schedule {
    protocol: Protocol,
    lattice: f64,
    /// Smallest dimer count with coverage 2·D/L ≥ θ_start.
    start_dimers: u64,
    /// Attempts n_s after which the coverage first reached θ_start.
    started_at: Option<u64>,
}

impl Schedule {
    /// The schedule of a fresh lattice of `lattice` sites.
    pub fn new(protocol: Protocol, lattice: u64, theta_start: f64) -> Self {
        let start_dimers = if protocol.uses_theta_start() {
            // smallest D with 2D ≥ θ_start·L (θ_start ∈ [0, 1])
            ((theta_start * lattice as f64) / 2.0).ceil().max(0.0) as u64
        } else {
            0
        };
        Self {
            protocol,
            lattice: lattice as f64,
            start_dimers,
            started_at: None,
        }
    }

    /// The protocol.
    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// Attempts after which the coverage first reached θ_start, if it has.
    pub fn started_at(&self) -> Option<u64> {
        self.started_at
    }

    /// Observes the state after `attempts` attempts (call initially and after every step that
    /// changes the dimer count).
    #[inline]
    pub fn observe(&mut self, attempts: u64, dimers: u64) {
        if self.started_at.is_none() && dimers >= self.start_dimers {
            self.started_at = Some(attempts);
        }
    }

    /// P_des if it is one constant for the whole run.
    #[inline]
    pub fn constant_p_des(&self) -> Option<f64> {
        match self.protocol {
            Protocol::Constant { p } => Some(p),
            _ => None,
        }
    }

    /// Whether P_des can change while the state stays fixed.
    #[inline]
    pub fn depends_on_time(&self) -> bool {
        match self.protocol {
            Protocol::Linear { .. } => true,
            Protocol::Step { .. } => self.started_at.is_some(),
            _ => false,
        }
    }

    /// P_des of the step that starts after `attempts` attempts with `dimers` dimers on the
    /// lattice. Weakly monotone in `attempts` at fixed state (all protocols are).
    #[inline]
    pub fn p_des(&self, attempts: u64, dimers: u64) -> f64 {
        match self.protocol {
            Protocol::Constant { p } => p,
            Protocol::Step {
                from,
                to,
                steps,
                every,
            } => match self.started_at {
                None => from,
                Some(n_s) => {
                    let elapsed = (attempts - n_s) as f64 / self.lattice;
                    let k = (elapsed / every).floor();
                    if k >= f64::from(steps) {
                        to
                    } else {
                        from + (to - from) * (k / f64::from(steps))
                    }
                }
            },
            Protocol::Linear { from, to, t1, ramp } => {
                let t = attempts as f64 / self.lattice;
                if t <= t1 {
                    from
                } else if t >= t1 + ramp {
                    to
                } else {
                    from + (to - from) * ((t - t1) / ramp)
                }
            }
            Protocol::Density {
                p1,
                p2,
                lambda,
                initial,
            } => match self.started_at {
                None => initial,
                Some(_) => density_p_des(p1, p2, lambda, 2.0 * dimers as f64 / self.lattice),
            },
        }
    }

    /// An upper bound of P_des over the steps starting after `from..=to` attempts at fixed
    /// state (exact maximum: P_des is monotone in the clock).
    #[inline]
    pub fn p_des_bound(&self, from: u64, to: u64, dimers: u64) -> f64 {
        if self.depends_on_time() {
            self.p_des(from, dimers).max(self.p_des(to, dimers))
        } else {
            self.p_des(from, dimers)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_forms_parse() {
        assert_eq!(
            parse_protocol("const:0.01"),
            Ok(Protocol::Constant { p: 0.01 })
        );
        assert_eq!(
            parse_protocol("step:0.05..0.01/0.005@25"),
            Ok(Protocol::Step {
                from: 0.05,
                to: 0.01,
                steps: 8,
                every: 25.0
            })
        );
        assert_eq!(
            parse_protocol("linear:0.05..0.01@12+1e+3"),
            Ok(Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 1000.0
            })
        );
        assert_eq!(parse_protocol("density"), Ok(Protocol::THESIS_DENSITY));
    }

    #[test]
    fn step_levels_hit_both_ends() {
        let mut s = Schedule::new(
            parse_protocol("step:0.05..0.01/0.005@10").unwrap(),
            100,
            0.5,
        );
        s.observe(0, 0);
        assert_eq!(s.p_des(500, 0), 0.05);
        s.observe(700, 25);
        assert_eq!(s.started_at(), Some(700));
        assert_eq!(s.p_des(700 + 999, 25), 0.05);
        assert!((s.p_des(700 + 1000, 25) - 0.045).abs() < 1e-15);
        assert_eq!(s.p_des(700 + 8000, 25), 0.01);
        assert_eq!(s.p_des(700 + 80_000, 25), 0.01);
    }

    #[test]
    fn density_p_des_stays_positive_up_to_full_coverage() {
        // the thesis's constants and those refitted to this model (figures/rsa/summary.txt)
        let refit = Protocol::Density {
            p1: -7.501808e-2,
            p2: 3.728280e-1,
            lambda: 1.638655,
            initial: 1.313725e-2,
        };
        for protocol in [Protocol::THESIS_DENSITY, refit] {
            let Protocol::Density { p1, p2, lambda, .. } = protocol else {
                unreachable!()
            };
            // the fit itself crosses zero below θ = 1 ...
            assert_eq!(p_min(p1, p2, lambda, 0.999), 0.0);
            // ... the protocol does not: P_des ≥ the floor on all of [θ_start, 1]
            let lattice = 1000u64;
            let mut s = Schedule::new(protocol, lattice, 0.87);
            s.observe(0, 0);
            s.observe(10_000, 435);
            assert_eq!(s.started_at(), Some(10_000));
            let mut prev = f64::INFINITY;
            for dimers in 435..=500 {
                let p = s.p_des(20_000, dimers);
                assert!(
                    (DENSITY_FLOOR..=1.0).contains(&p),
                    "θ = {}: {p}",
                    2 * dimers
                );
                assert!(p <= prev, "P_des must not rise with the coverage");
                prev = p;
            }
            assert_eq!(s.p_des(20_000, 500), DENSITY_FLOOR);
            // where the fit is above the floor it is used unchanged
            let theta = 0.9;
            let want = p_min(p1, p2, lambda, theta);
            assert!(want > DENSITY_FLOOR);
            assert_eq!(s.p_des(20_000, 450), want);
        }
    }
}
