//! The stopping rule of a `--target-sem` or `--target-fit` run: per point, units are accepted
//! in realization order, and the point stops at the first prefix of accepted units whose
//! ensemble of the target observable meets the target (or at its cap): its largest standard
//! error over the bins ≤ the target, or the intervals of the Mittag-Leffler law fitted to it
//! ([`fit_state`]) as narrow as the target asks.
//!
//! Workers finish units in any order. A unit that commits ahead of the point's next unit in
//! order is held here, not merged, until every unit before it is accepted; each accepted unit
//! is merged into the ledger's ensembles ([`Ledger::merge_unit`]) and the rule is evaluated on
//! the new prefix. When it holds, the units after the prefix are dropped ([`Ledger::drop_from`]):
//! pending ones are never run, leased and held ones are thrown away. So the stopping point,
//! and every bit of the ensembles, depend only on the master seed, the target, the cap and the
//! unit size — not on the worker count, the completion order, dead workers or a resume (which
//! feeds the killed run's accepted units back through [`Stopper::restored`] in order).
//!
//! Memory: the held units are those committed ahead of the slowest unit in order, each with
//! its exact sums (at most `min(unit size, 16)` accumulators per observable).

use crate::runtime::ledger::{Committed, Ledger, LedgerError, Unit};
use runfile::domain::accumulate::BinSums;
use runfile::domain::target::{FitTarget, TargetSem};
use runfile::records::{ParamStop, TargetRecord};
use std::collections::BTreeMap;
use worker::models::{Observable, Plan};
use worker::numerics::fit::{Curve, FitOptions, Law, fit};
use worker::numerics::intervals::{Group, Status, jackknife};

/// Why a target could not be applied to a plan.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("point {point} ({label}) has no observable `{observable}` for the target standard error")]
pub struct UnknownObservable {
    /// The point.
    pub point: u32,
    /// Its label.
    pub label: String,
    /// The name asked for.
    pub observable: String,
}

/// The largest standard error over the bins of `obs` in `sums`, in its physical unit: over the
/// bins that hold a value; `None` when a bin holds a single value (its error is unknown) or no
/// bin holds any. Computed as the ensemble table computes each bin's `sem`
/// ([`BinSums::stats`] times |quantum|), so it is the largest `sem` that `inspect` prints.
pub fn max_sem(obs: &Observable, sums: &BinSums) -> Option<f64> {
    let mut max: Option<f64> = None;
    for b in 0..sums.len() {
        let s = sums.stats(b);
        match s.n {
            0 => continue,
            1 => return None,
            _ => {
                let sem = s.sem * obs.quantum.abs();
                if !sem.is_finite() {
                    return None;
                }
                max = Some(max.map_or(sem, |m: f64| m.max(sem)));
            }
        }
    }
    max
}

/// A fit target on an ensemble: the Mittag-Leffler law fitted to the ensemble curve of `obs`
/// (bins with a finite, positive standard error, inside the target's window), and the
/// jackknife over the batches `batches` (their exact counts per bin); per parameter named by
/// the target its estimate, status and 68 % half-width, and whether it meets the target
/// (determined — an estimate on a bound has a one-sided interval, no two-sided precision —
/// and no wider than allowed). Nothing is met while the
/// curve cannot be fitted (too few bins or realizations): every parameter then reads
/// undetermined.
pub fn fit_state(
    obs: &Observable,
    sums: &BinSums,
    batches: &[BinSums],
    target: &FitTarget,
) -> Vec<ParamStop> {
    let q = obs.quantum.abs();
    let rows: Vec<usize> = (0..sums.len())
        .filter(|&b| {
            let s = sums.stats(b);
            let t = obs.axis.get(b).copied().unwrap_or(f64::NAN);
            s.sem.is_finite() && s.sem > 0.0 && s.mean.is_finite() && t > 0.0
        })
        .collect();
    let t: Vec<f64> = rows.iter().map(|&b| obs.axis[b]).collect();
    let y: Vec<f64> = rows
        .iter()
        .map(|&b| obs.value(sums.stats(b).mean))
        .collect();
    let sigma: Vec<f64> = rows.iter().map(|&b| sums.stats(b).sem * q).collect();
    let curve = Curve {
        t: &t,
        y: &y,
        sigma: &sigma,
    };
    let defaults = FitOptions::default();
    let options = FitOptions {
        from: target.from.unwrap_or(defaults.from),
        to: target.to.unwrap_or(defaults.to),
        ..defaults
    };
    let law = Law::MittagLeffler;
    let intervals = fit(law, &curve, &options).ok().map(|full| {
        let (means, counts): (Vec<Vec<f64>>, Vec<Vec<f64>>) = batches
            .iter()
            .map(|g| {
                rows.iter()
                    .map(|&b| {
                        let s = g.stats(b);
                        (obs.value(s.mean), s.n as f64)
                    })
                    .unzip()
            })
            .unzip();
        let groups: Vec<Group> = means
            .iter()
            .zip(&counts)
            .map(|(m, c)| Group { mean: m, count: c })
            .collect();
        jackknife(law, &curve, &groups, &options, &full)
    });
    target
        .params
        .iter()
        .map(|want| {
            let got = intervals
                .as_ref()
                .and_then(|i| i.params.iter().find(|p| p.name == want.name));
            match got {
                Some(p) => {
                    let half_width = (p.interval_68[1] - p.interval_68[0]) / 2.0;
                    // a one-sided interval (at bound) is no two-sided precision
                    let settled = p.status == Status::Determined;
                    ParamStop {
                        name: want.name.clone(),
                        value: Some(p.value),
                        status: p.status.word().to_string(),
                        half_width: (settled && half_width.is_finite()).then_some(half_width),
                        allowed: Some(want.allowed(p.value)),
                        met: settled && half_width <= want.allowed(p.value),
                    }
                }
                None => ParamStop {
                    name: want.name.clone(),
                    value: None,
                    status: Status::Undetermined.word().to_string(),
                    half_width: None,
                    allowed: (!want.relative).then_some(want.half_width),
                    met: false,
                },
            }
        })
        .collect()
}

/// The default target observable of a point: its model's first relaxing observable (the
/// first one when none relaxes).
pub fn default_observable(observables: &[Observable]) -> Option<&'static str> {
    observables
        .iter()
        .find(|o| o.relaxes)
        .or_else(|| observables.first())
        .map(|o| o.name)
}

/// One point's progress towards its target.
#[derive(Debug)]
struct PointStop {
    label: String,
    observable: Observable,
    /// Index of the observable among the point's.
    index: usize,
    /// The first realization of the next unit to accept.
    next: u64,
    /// The end of the point's realizations (its cap).
    end: u64,
    /// Units committed ahead of `next`, by first realization.
    held: BTreeMap<u64, Committed>,
    /// Realizations the point may use.
    cap: u64,
    units: u64,
    realizations: u64,
    sem: Option<f64>,
    /// A fit target's parameters at the last evaluation.
    fit: Vec<ParamStop>,
    stopped: bool,
    reached: bool,
}

/// The stopping rule of a run, over its ledger.
#[derive(Debug)]
pub struct Stopper {
    target: TargetSem,
    points: Vec<PointStop>,
}

impl Stopper {
    /// The rule `target` for `plan`, whose units are `units` (in realization order per point).
    pub fn new(plan: &Plan, target: &TargetSem, units: &[Unit]) -> Result<Self, UnknownObservable> {
        let mut points = Vec::with_capacity(plan.points.len());
        for (p, spec) in plan.points.iter().enumerate() {
            let observables = worker::models::observables(spec);
            let index = observables
                .iter()
                .position(|o| o.name == target.observable)
                .ok_or_else(|| UnknownObservable {
                    point: p as u32,
                    label: spec.label.clone(),
                    observable: target.observable.clone(),
                })?;
            let mine = units.iter().filter(|u| u.point as usize == p);
            let start = mine.clone().map(|u| u.first_realization).min().unwrap_or(0);
            let end = mine
                .map(|u| u.first_realization + u.realizations)
                .max()
                .unwrap_or(0);
            points.push(PointStop {
                label: spec.label.clone(),
                observable: observables[index].clone(),
                index,
                next: start,
                end,
                held: BTreeMap::new(),
                cap: end - start,
                units: 0,
                realizations: 0,
                sem: None,
                fit: Vec::new(),
                stopped: start >= end,
                reached: false,
            });
        }
        Ok(Self {
            target: target.clone(),
            points,
        })
    }

    /// Units committed ahead of their turn, held until the units before them are in.
    pub fn held(&self) -> usize {
        self.points.iter().map(|p| p.held.len()).sum()
    }

    /// A unit the ledger has just restored (and merged) from a killed run's file: it must be
    /// the point's next unit in order (a target run's file holds only accepted units, in
    /// order). The rule is evaluated on the new prefix.
    pub fn restored(&mut self, ledger: &mut Ledger, unit: &Unit) -> Result<(), LedgerError> {
        let p = &mut self.points[unit.point as usize];
        if p.stopped || unit.first_realization != p.next {
            return Err(LedgerError::Malformed {
                unit: unit.id,
                reason: format!(
                    "a kept unit of point {} starts at realization {} where the target run \
                     continues at {} (its units must be a prefix in order)",
                    unit.point, unit.first_realization, p.next
                ),
            });
        }
        Self::advance(&self.target, p, ledger, unit.point, unit.realizations);
        Ok(())
    }

    /// A unit the ledger committed (not merged, [`Ledger::defer_merge`]): returns the units
    /// accepted now, in order, each merged into the ledger's ensembles (the caller logs
    /// them). A unit of a point that has stopped is thrown away.
    pub fn offer(&mut self, ledger: &mut Ledger, c: Committed) -> Vec<Committed> {
        let point = c.unit.point;
        let p = &mut self.points[point as usize];
        let mut accepted = Vec::new();
        if p.stopped {
            return accepted;
        }
        p.held.insert(c.unit.first_realization, c);
        while let Some(c) = p.held.remove(&p.next) {
            ledger.merge_unit(point, &c.sums);
            Self::advance(&self.target, p, ledger, point, c.unit.realizations);
            accepted.push(c);
            if p.stopped {
                p.held.clear();
                break;
            }
        }
        accepted
    }

    /// Counts an accepted unit of `realizations` at point `point` and evaluates the rule on
    /// the prefix; when it holds, drops the rest of the point.
    fn advance(
        target: &TargetSem,
        p: &mut PointStop,
        ledger: &mut Ledger,
        point: u32,
        realizations: u64,
    ) {
        p.next += realizations;
        p.units += 1;
        p.realizations += realizations;
        let ensemble = ledger.ensemble(point as usize, p.index);
        p.sem = max_sem(&p.observable, ensemble);
        p.reached = match (&target.fit, target.sem) {
            (Some(fit), _) => {
                let batches = &ledger.batches()[point as usize][p.index];
                p.fit = fit_state(&p.observable, ensemble, batches, fit);
                p.fit.iter().all(|q| q.met)
            }
            (None, Some(sem)) => p.sem.is_some_and(|s| s <= sem),
            (None, None) => false,
        };
        if p.reached || p.next >= p.end {
            p.stopped = true;
            let dropped = ledger.drop_from(point, p.next);
            tracing::info!(
                point,
                realizations = p.realizations,
                sem = p.sem,
                reached = p.reached,
                dropped,
                fit = ?p.fit,
                "target run: point stopped"
            );
        }
    }

    /// Where each point stopped (or stands, for a run that has not ended).
    pub fn records(&self) -> Vec<TargetRecord> {
        self.points
            .iter()
            .enumerate()
            .map(|(i, p)| TargetRecord {
                point: i as u32,
                label: p.label.clone(),
                observable: self.target.observable.clone(),
                target_sem: self.target.sem,
                cap: p.cap,
                realizations: p.realizations,
                units: p.units,
                sem: p.sem,
                reached: p.reached,
                fit: self.target.fit.as_ref().map(|_| p.fit.clone()),
            })
            .collect()
    }
}
