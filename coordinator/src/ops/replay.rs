//! `granular replay`: re-runs one realization from its seed and checks it against the file.

use crate::ops::error::OpError;
use runfile::domain::input::InputError;
use runfile::records::finite;
use runfile::view::RunView;
use serde::Serialize;
use worker::models::{self, SeriesVec};

/// `granular replay --json`: one replayed realization. Fields in alphabetical order (the
/// document's order since it was first printed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayDocument {
    /// The replay's digest, 16 lowercase hex digits; `null` when only `steps` steps were
    /// re-run.
    pub digest: Option<String>,
    /// The point's label.
    pub label: String,
    /// The digest logged in the file, 16 lowercase hex digits.
    pub logged_digest: String,
    /// Whether the replay reproduces the file (digest, or every re-run step's values).
    pub matches: bool,
    /// With `--steps`: each value that differs from the file's step records.
    pub mismatches: Vec<String>,
    /// The point index.
    pub point: u32,
    /// The realization index.
    pub realization: u64,
    /// The re-run series, one per observable.
    pub series: Vec<ReplaySeries>,
    /// With `--snapshot-every`: the snapshots the replay stored, as the run file stores them
    /// (tapping: `{realization, tap, width, diameter, centres}`); `[]` otherwise.
    pub snapshots: Vec<serde_json::Value>,
    /// Steps re-run (`--steps`, at most the realization's own), or `null` for the whole
    /// realization.
    pub steps: Option<u64>,
    /// The `--steps` asked for, when more than the realization has (then `steps` is all it
    /// has); `null` otherwise.
    pub steps_requested: Option<u64>,
}

/// One observable's series of a [`ReplayDocument`] (non-finite values as `null`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplaySeries {
    /// The bin positions (or step indices).
    pub axis: Vec<Option<f64>>,
    /// The axis' name (`t`, `theta`, `tap`).
    pub axis_name: String,
    /// The observable's name.
    pub observable: String,
    /// The realization's values, in the observable's physical unit.
    pub values: Vec<Option<f64>>,
}

/// One replayed realization.
pub struct Replay {
    /// Point index.
    pub point: u32,
    /// Point label.
    pub label: String,
    /// Realization index.
    pub realization: u64,
    /// Digest logged in the file.
    pub logged: u64,
    /// Digest of the replay (`None` when only the first `steps` steps were re-run).
    pub digest: Option<u64>,
    /// Steps re-run, when not the whole realization.
    pub steps: Option<u64>,
    /// The `--steps` asked for, when more than the realization has (`steps` is then all it
    /// has).
    pub steps_requested: Option<u64>,
    /// Values of the re-run steps that differ from the file's step records.
    pub mismatches: Vec<String>,
    /// Per observable: name, axis name, axis, values.
    pub series: Vec<(String, String, Vec<f64>, Vec<f64>)>,
    /// Snapshots added by `--snapshot-every`, as JSON.
    pub snapshots: Vec<serde_json::Value>,
}

/// A replay's sink: the series, and the blobs (snapshots) that [`SeriesVec`] drops.
#[derive(Default)]
struct Collected {
    series: SeriesVec,
    blobs: Vec<Vec<u8>>,
}

impl models::SampleSink for Collected {
    fn samples(&mut self, observable: u32, first_bin: u32, values: &[i64]) {
        self.series.samples(observable, first_bin, values);
    }

    fn blob(&mut self, _step: u64, bytes: &[u8]) {
        self.blobs.push(bytes.to_vec());
    }
}

impl Replay {
    /// Whether the replay reproduces the logged digest.
    pub fn matches(&self) -> bool {
        match self.digest {
            Some(d) => d == self.logged,
            None => self.mismatches.is_empty(),
        }
    }

    /// The `replay --json` document.
    pub fn document(&self) -> ReplayDocument {
        ReplayDocument {
            digest: self.digest.map(|d| format!("{d:016x}")),
            label: self.label.clone(),
            logged_digest: format!("{:016x}", self.logged),
            matches: self.matches(),
            mismatches: self.mismatches.clone(),
            point: self.point,
            realization: self.realization,
            series: self
                .series
                .iter()
                .map(|(name, axis_name, axis, values)| ReplaySeries {
                    axis: axis.iter().map(|&x| finite(x)).collect(),
                    axis_name: axis_name.clone(),
                    observable: name.clone(),
                    values: values.iter().map(|&x| finite(x)).collect(),
                })
                .collect(),
            snapshots: self.snapshots.clone(),
            steps: self.steps,
            steps_requested: self.steps_requested,
        }
    }

    /// Text form.
    pub fn describe(&self) -> String {
        let verdict = if self.matches() { "ok" } else { "MISMATCH" };
        let mut s = match (self.digest, self.steps) {
            (Some(d), _) => format!(
                "point {} ({}), realization {}\ndigest {d:016x} (file: {:016x}) {verdict}\n",
                self.point, self.label, self.realization, self.logged
            ),
            (None, k) => format!(
                "point {} ({}), realization {}\nfirst {} steps{} against the file's records: {verdict}\n",
                self.point,
                self.label,
                self.realization,
                k.unwrap_or(0),
                match self.steps_requested {
                    Some(r) => format!(
                        " (all the realization has: --steps {r} asked for more, and only these \
                         exist)"
                    ),
                    None => String::new(),
                }
            ),
        };
        if !self.snapshots.is_empty() {
            let taps: Vec<String> = self
                .snapshots
                .iter()
                .map(|s| s["tap"].to_string())
                .collect();
            s.push_str(&format!(
                "{} snapshots added (taps {}); `--json` gives their disk centres\n",
                self.snapshots.len(),
                taps.join(", ")
            ));
        }
        for (name, axis_name, axis, values) in &self.series {
            s.push_str(&format!("\n{name}\n{axis_name:>14} {:>20}\n", "value"));
            for (a, v) in axis.iter().zip(values) {
                s.push_str(&format!("{a:>14.6e} {v:>20.15}\n"));
            }
        }
        s
    }
}

/// Re-runs one realization and compares its digest with the file's; with `steps`, re-runs
/// only its first `steps` steps (records 0..=steps) and compares them with the file's step
/// records, value by value. With `snapshot_every`, the replay also stores a snapshot every
/// that many steps (a model whose seed does not hold them: tapping, stream v2), which the
/// run itself may not have.
pub fn replay(
    view: &RunView,
    point: u32,
    realization: u64,
    steps: Option<u64>,
    snapshot_every: Option<u64>,
) -> Result<Replay, OpError> {
    let realizations = view
        .plan
        .points
        .get(point as usize)
        .ok_or_else(|| {
            InputError(format!(
                "--point {point} does not exist (the run has points 0 to {})",
                view.plan.points.len().saturating_sub(1)
            ))
        })?
        .realizations;
    if realization >= realizations {
        return Err(InputError(format!(
            "--realization {realization} does not exist (point {point} has realizations 0 to {})",
            realizations.saturating_sub(1)
        ))
        .into());
    }
    let mut plan = view.plan.clone();
    if let Some(k) = snapshot_every {
        let spec = &mut plan.points[point as usize];
        spec.model = spec
            .model
            .with_snapshots(k)
            .map_err(|e| InputError(format!("--snapshot-every: {e}")))?;
    }
    let spec = &plan.points[point as usize];
    let logged = view
        .file
        .units
        .iter()
        .find(|u| {
            u.point == point
                && (u.first_realization..u.first_realization + u.realizations)
                    .contains(&realization)
        })
        .map(|u| u.digests[(realization - u.first_realization) as usize])
        .ok_or(OpError::NotCommitted { point, realization })?;
    let mut out = Collected::default();
    let obs = models::observables(spec);
    let mut steps = steps;
    let mut steps_requested = None;
    let (digest, mismatches) = match steps {
        None => (
            Some(worker::service::run_with_digest(
                &plan,
                point as usize,
                realization,
                &mut out,
            )?),
            Vec::new(),
        ),
        Some(mut k) => {
            if !spec.model.step_records() {
                return Err(InputError(format!(
                    "--steps: the {} model has no step records; replay the whole realization",
                    spec.model.name()
                ))
                .into());
            }
            // a step-record model's axis is its steps 0..=K (step 0: the initial state)
            let own = obs
                .first()
                .map_or(0, |o| o.axis.len().saturating_sub(1) as u64);
            if k > own {
                steps_requested = Some(k);
                k = own;
            }
            let rng = models::realization_rng(&plan, spec, realization);
            spec.model
                .run_steps(spec.bins.as_ref(), rng, k + 1, &mut out)?;
            steps = Some(k);
            (
                None,
                step_mismatches(view, point, realization, &obs, &out.series),
            )
        }
    };
    let snapshots = out
        .blobs
        .iter()
        .map(|b| spec.model.blob_json(b))
        .collect::<Result<Vec<_>, _>>()?;
    let series = out
        .series
        .0
        .iter()
        .map(|(o, values)| {
            let ob = &obs[*o as usize];
            let phys = ob.physical(values);
            (
                ob.name.to_string(),
                ob.axis_name.to_string(),
                ob.axis.clone(),
                phys,
            )
        })
        .collect();
    Ok(Replay {
        point,
        label: spec.label.clone(),
        realization,
        logged,
        digest,
        steps,
        steps_requested,
        mismatches,
        series,
        snapshots,
    })
}

/// Where a re-run's values differ from the file's step records of the same realization.
fn step_mismatches(
    view: &RunView,
    point: u32,
    realization: u64,
    obs: &[models::Observable],
    out: &SeriesVec,
) -> Vec<String> {
    let mut bad = Vec::new();
    for (o, values) in &out.0 {
        let ob = &obs[*o as usize];
        for (k, x) in ob.physical(values).iter().enumerate() {
            let stored = view.file.records.iter().find(|r| {
                r.point == point
                    && r.kind == "step"
                    && r.value["realization"] == realization
                    && r.value["step"] == k as u64
            });
            let y = stored.and_then(|r| r.value[ob.name].as_f64());
            if y.map(f64::to_bits) != Some(x.to_bits()) {
                let file = y.map_or_else(|| "no value".to_string(), |y| y.to_string());
                bad.push(format!("{} at step {k}: replay {x}, file {file}", ob.name));
            }
        }
    }
    bad
}
