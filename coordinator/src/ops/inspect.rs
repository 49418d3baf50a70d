//! `granular inspect`: what a run file holds, as a table or a JSON document.

use crate::ops::ensemble_table as report;
use crate::ops::execution::BATCH_MEANS;
use runfile::reader::SeriesDocument;
use runfile::view::RunView;
use serde::Serialize;
use std::collections::BTreeMap;

/// `granular inspect --json`: the [`runfile::reader::RunDocument`] of the Python
/// package's `python -m granular --json` plus completeness, unit count and metadata. Fields in alphabetical order (the
/// document's order since it was first printed; the scripts read it by name).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InspectDocument {
    /// Checkpoints of realizations in progress in the file (`/checkpoint`).
    pub checkpoints: usize,
    /// Whether the file was finished (false: cut short by a kill).
    pub complete: bool,
    /// The run's validated config.
    pub config: serde_json::Value,
    /// Every metadata record by name (`timing`, `resume`, `merge`, `fits`, …), except `run`
    /// (its fields are `config` and the run's identity), `batch_means` and `observables`.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Whether `points` are the curves of the committed units of a run not finished.
    pub partial: bool,
    /// The ensemble series, sorted by (point, observable): a finished run's, else its
    /// committed units' (`partial`).
    pub points: Vec<SeriesDocument>,
    /// `running`, `interrupted` or `finished` ([`runfile::state`]).
    pub state: runfile::state::RunState,
    /// Where each point of a `--target-sem` run stopped (`/target`); absent for other runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<Vec<runfile::records::TargetRecord>>,
    /// Units committed.
    pub units: usize,
}

/// The `inspect --json` document.
pub fn document(view: &RunView) -> InspectDocument {
    let run = view.file.inspect_json();
    InspectDocument {
        checkpoints: view.file.checkpoints.len(),
        complete: view.file.complete,
        config: run.config,
        metadata: view
            .file
            .metadata
            .iter()
            .filter(|(k, _)| {
                *k != "run" && *k != BATCH_MEANS && *k != runfile::records::OBSERVABLES_METADATA
            })
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect(),
        partial: view.partial(),
        points: run.points,
        state: view.state,
        target: (!view.file.target.is_empty()).then(|| view.file.target.clone()),
        units: view.file.units.len(),
    }
}

/// Keeps only the curves of `point` and of `observable` (`inspect --point P --observable O`);
/// a point or an observable the run does not have is bad input, the allowed ones named.
pub fn select(
    view: &mut RunView,
    point: Option<u32>,
    observable: Option<&str>,
) -> Result<(), runfile::domain::input::InputError> {
    use runfile::domain::input::InputError;
    let points = view.plan.points.len();
    if let Some(p) = point
        && p as usize >= points
    {
        return Err(InputError(format!(
            "--point {p} does not exist (the run has points 0 to {})",
            points.saturating_sub(1)
        )));
    }
    if let Some(o) = observable {
        let mut names: Vec<&str> = Vec::new();
        for p in &view.plan.points {
            for ob in worker::models::observables(p) {
                if !names.contains(&ob.name) {
                    names.push(ob.name);
                }
            }
        }
        if !names.contains(&o) {
            return Err(InputError(format!(
                "--observable {o}: the run has no such observable (it has {})",
                names.join(", ")
            )));
        }
    }
    view.file.ensembles.retain(|e| {
        point.is_none_or(|p| e.point == p) && observable.is_none_or(|o| e.observable == o)
    });
    Ok(())
}

/// `inspect --format csv`: one row per point, observable and bin, at full precision (the
/// shortest text that reads back as the same number; empty where not finite).
pub fn csv(view: &RunView) -> String {
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x}")
        } else {
            String::new()
        }
    };
    let quote = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    let mut s = String::from("point,label,observable,axis_name,axis,mean,sem,n\n");
    for e in &view.file.ensembles {
        for r in &e.rows {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                e.point,
                quote(&e.label),
                e.observable,
                e.axis_name,
                num(r.axis),
                num(r.mean),
                num(r.sem),
                r.n
            ));
        }
    }
    s
}

/// `inspect` text: config, points, full ensemble tables.
pub fn describe(view: &RunView, path: &std::path::Path) -> String {
    let m = &view.file.meta;
    let mut s = format!(
        "run {} (granular {}{}, protocol {}), master seed {}\nstate: {}{}\ncommand: {}\nunits committed: {}\n",
        m.run_id,
        m.program_version,
        m.source_revision
            .as_deref()
            .map_or(String::new(), |r| format!(" at {r}")),
        m.protocol_version,
        m.master_seed,
        view.state,
        match view.state_line(path) {
            l if l.is_empty() => String::new(),
            l => format!(" — {l}"),
        },
        m.command_line,
        view.file.units.len()
    );
    if !view.file.checkpoints.is_empty() {
        s.push_str(&format!(
            "checkpoints of realizations in progress: {}\n",
            view.file.checkpoints.len()
        ));
    }
    s.push_str("\npoints:\n");
    for (i, p) in view.plan.points.iter().enumerate() {
        s.push_str(&format!(
            "  {i}: {} — {} realizations, {}\n      {}\n",
            p.label,
            p.realizations,
            match &p.bins {
                Some(b) => format!("{} bins on [{}, {}]", b.count, b.t_min, b.t_max),
                None => "one value per step".to_string(),
            },
            serde_json::to_string(&p.model).unwrap_or_default()
        ));
    }
    for e in &view.file.ensembles {
        let rows: Vec<report::Row> = e
            .rows
            .iter()
            .map(|r| report::Row {
                axis: r.axis,
                mean: r.mean,
                sem: r.sem,
                n: r.n,
            })
            .collect();
        s.push_str(&format!(
            "\npoint {}: {} — {}\n",
            e.point, e.label, e.observable
        ));
        s.push_str(&report::table(&e.axis_name, &rows, None, None));
    }
    if !view.file.target.is_empty() {
        s.push_str(&crate::ops::execution::target_summary(&view.file.target));
    } else if let Ok(c) = runfile::config::StoredConfig::read(&view.file.meta.config)
        && let Some(t) = c.target
    {
        s.push_str(&format!(
            "\ntarget: {} (the run has not ended: no stop recorded)\n",
            t.describe()
        ));
    }
    if let Some(t) = view.file.metadata.get("timing") {
        s.push_str("\ntiming:\n");
        for (k, v) in t {
            s.push_str(&format!("  {k:<22} {v}\n"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::replay::Replay;
    use runfile::reader::SeriesDocument;

    fn keys(v: &serde_json::Value) -> Vec<&str> {
        v.as_object()
            .expect("an object")
            .keys()
            .map(String::as_str)
            .collect()
    }

    /// The `--json` documents the scripts read (`python -m granular`, `tapping_table.py`, the bench
    /// scripts): their field names, in their printed order.
    #[test]
    fn json_documents_keep_their_field_names_and_order() {
        let series = SeriesDocument {
            axis: vec![Some(1.0), None],
            axis_name: "t".into(),
            label: "gamma=1".into(),
            mean: vec![Some(0.5), Some(0.25)],
            n: vec![3, 3],
            observable: "density".into(),
            point: 0,
            sem: vec![None, Some(0.1)],
        };
        let inspect = InspectDocument {
            checkpoints: 1,
            complete: false,
            config: serde_json::json!({"plan": {}}),
            metadata: BTreeMap::from([("timing".to_string(), BTreeMap::new())]),
            partial: true,
            points: vec![series],
            state: runfile::state::RunState::Interrupted,
            target: None,
            units: 2,
        };
        let text = serde_json::to_string(&inspect).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            keys(&v),
            [
                "checkpoints",
                "complete",
                "config",
                "metadata",
                "partial",
                "points",
                "state",
                "units"
            ]
        );
        assert_eq!(
            keys(&v["points"][0]),
            [
                "axis",
                "axis_name",
                "label",
                "mean",
                "n",
                "observable",
                "point",
                "sem"
            ]
        );
        assert!(
            text.contains(r#""axis":[1.0,null]"#),
            "non-finite as null: {text}"
        );
        // a serde_json map sorts its keys: the typed document prints as the untyped one did
        assert_eq!(text, serde_json::to_string(&v).unwrap());

        let replay = Replay {
            point: 1,
            label: "p".into(),
            realization: 5,
            logged: 0xabc,
            digest: Some(0xabc),
            steps: None,
            steps_requested: None,
            mismatches: Vec::new(),
            series: vec![("density".into(), "t".into(), vec![1.0], vec![f64::NAN])],
            snapshots: Vec::new(),
        };
        let text = serde_json::to_string(&replay.document()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(text, serde_json::to_string(&v).unwrap());
        assert_eq!(v["digest"], "0000000000000abc");
        assert_eq!(v["matches"], true);
        assert_eq!(v["series"][0]["values"][0], serde_json::Value::Null);
        assert_eq!(
            keys(&v["series"][0]),
            ["axis", "axis_name", "observable", "values"]
        );
    }
}
