//! Round trips, truncation, damage and schema checks of the run file.

use super::error::*;
use super::reader::*;
use super::records::*;
use super::schema::*;
use super::writer::*;
use mcap::Writer;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

fn temp_path(tag: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!(
        "granular-mcaplog-{}-{n}-{tag}.mcap",
        std::process::id()
    ))
}

fn meta() -> RunMeta {
    RunMeta {
        config: json!({"model": "fractional", "alpha": 0.1 + 0.2, "points": [1, 2.5e-300],
                       "name": "ünïcode \"quoted\""}),
        master_seed: u64::MAX - 12345,
        program_version: "0.1.0".into(),
        protocol_version: 1,
        run_id: "run-42".into(),
        started: "2026-12-13T20:00:00Z".into(),
        command_line: "granular run --config c.toml".into(),
        source_revision: Some("v0-test".into()),
    }
}

fn unit(i: u64) -> UnitRecord {
    UnitRecord {
        unit: i,
        point: (i % 2) as u32,
        label: format!("p{}", i % 2),
        first_realization: i * 3,
        realizations: 3,
        worker: 7,
        lease: 100 + i,
        wall_ns: 1_000_000 * i,
        digests: vec![u64::MAX - i, i, 0x0123_4567_89ab_cdef ^ i],
    }
}

fn tricky(i: usize) -> f64 {
    let xs = [
        0.1 + 0.2,
        1.0 / 3.0,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -0.0,
        123_456_789.123_456_79,
        std::f64::consts::PI * 1e-7,
        2.0f64.powi(53) + 2.0,
    ];
    xs[i % xs.len()] * if i.is_multiple_of(2) { 1.0 } else { -1.0 }
}

fn rows(k: usize) -> Vec<EnsembleRow> {
    (0..k)
        .map(|i| EnsembleRow {
            axis: i as f64 * 0.1,
            mean: tricky(i),
            sem: if i == 0 {
                f64::NAN
            } else {
                tricky(i + 3).abs()
            },
            n: 10 + i as u64,
        })
        .collect()
}

fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn round_trip_everything() {
    let path = temp_path("roundtrip");
    let m = meta();
    let mut w = RunWriter::create(&path, &m).unwrap();
    let axis: Vec<f64> = (0..5).map(|i| i as f64 * 0.25).collect();
    for r in 0..3u64 {
        let values: Vec<f64> = (0..5).map(|i| tricky(i + r as usize)).collect();
        w.write_trace(1, "p1", r, "t", &axis, &values).unwrap();
    }
    w.write_trace(0, "p0", 9, "t", &axis, &[f64::INFINITY, 1.0, 2.0, 3.0, 4.0])
        .unwrap();
    for i in 0..4 {
        w.write_unit(&unit(i), 10 + i).unwrap();
    }
    w.write_ensemble(1, "p1", "density", "t", &rows(7)).unwrap();
    w.write_ensemble(0, "p0", "density", "t", &rows(3)).unwrap();
    w.write_ensemble(0, "p0", "angle", "theta", &rows(4))
        .unwrap();
    let timing: BTreeMap<String, String> = [("wall_s".to_string(), "1.5".to_string())]
        .into_iter()
        .collect();
    w.write_metadata("timing", timing.clone()).unwrap();
    let big = crate::domain::accumulate::BinSums {
        n: vec![u64::MAX, 0],
        sum: vec![i128::MIN + 1, -(1 << 100)],
        sum_sq: vec![u128::MAX, (1 << 127) + 3],
    };
    let sums = SumsRecord {
        point: 1,
        observable: "density".into(),
        ensemble: big.clone(),
        batches: vec![big.clone(), crate::domain::accumulate::BinSums::new(2)],
    };
    w.write_sums(&sums).unwrap();
    assert!(w.write_metadata("run", BTreeMap::new()).is_err());
    w.finish().unwrap();

    let f = read_run(&path).unwrap();
    assert!(f.complete);
    assert_eq!(f.meta, m);
    assert_eq!(f.metadata["timing"], timing);
    assert_eq!(f.sums, vec![sums], "128-bit sums survive exactly");
    assert_eq!(
        f.metadata["run"]["master_seed"],
        (u64::MAX - 12345).to_string()
    );
    assert_eq!(f.units, (0..4).map(unit).collect::<Vec<_>>());
    let keys: Vec<_> = f
        .ensembles
        .iter()
        .map(|s| (s.point, s.observable.as_str()))
        .collect();
    assert_eq!(keys, [(0, "angle"), (0, "density"), (1, "density")]);
    let s = &f.ensembles[2];
    assert_eq!((s.label.as_str(), s.axis_name.as_str()), ("p1", "t"));
    assert_eq!(f.ensembles[0].axis_name, "theta");
    for (got, want) in s.rows.iter().zip(rows(7)) {
        assert!(same_f64(got.axis, want.axis) && same_f64(got.mean, want.mean));
        assert!(
            same_f64(got.sem, want.sem) && got.n == want.n,
            "{got:?} vs {want:?}"
        );
    }
    assert_eq!(s.rows.len(), 7);
    assert_eq!(f.traces.len(), 4);
    assert_eq!((f.traces[2].point, f.traces[2].realization), (1, 2));
    for (i, v) in f.traces[2].values.iter().enumerate() {
        assert!(same_f64(*v, tricky(i + 2)));
    }
    assert!(
        f.traces[3].values[0].is_nan(),
        "non-finite reads back as NaN"
    );
    assert_eq!(f.trace_axes.len(), 2);
    assert_eq!(f.trace_axes[0].axis, axis);
    let doc = serde_json::to_value(f.inspect_json()).unwrap();
    assert_eq!(doc["config"], m.config);
    assert_eq!(doc["points"][0]["sem"][0], Value::Null);
    assert_eq!(doc["points"][2]["n"].as_array().unwrap().len(), 7);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn truncated_file_keeps_committed_units() {
    let path = temp_path("full");
    let mut w = RunWriter::create(&path, &meta()).unwrap();
    let mut committed = Vec::new();
    for i in 0..5 {
        w.write_unit(&unit(i), i).unwrap();
        committed.push(std::fs::metadata(&path).unwrap().len());
    }
    // Some uncommitted trace data, then the end of the run.
    w.write_trace(0, "p0", 0, "t", &[0.0, 1.0], &[1.0, 2.0])
        .unwrap();
    w.write_ensemble(0, "p0", "density", "t", &rows(3)).unwrap();
    w.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();

    // Cut right after each commit, and a few bytes into the next chunk.
    for (k, &at) in committed.iter().enumerate() {
        for extra in [0u64, 1, 9, 30] {
            let end = (at + extra) as usize;
            let cut = temp_path("cut");
            std::fs::write(&cut, &bytes[..end]).unwrap();
            let f = read_run(&cut).unwrap();
            assert!(!f.complete);
            assert_eq!(
                f.units,
                (0..=k as u64).map(unit).collect::<Vec<_>>(),
                "cut at {end}"
            );
            std::fs::remove_file(&cut).unwrap();
        }
    }
    // Cut anywhere: a prefix of the units, never an error, while `run` is in.
    let first = committed[0] as usize;
    for end in (first..bytes.len()).step_by(7) {
        let cut = temp_path("cut");
        std::fs::write(&cut, &bytes[..end]).unwrap();
        let f = read_run(&cut).unwrap();
        assert!(!f.complete);
        assert!(f.units.len() <= 5);
        assert_eq!(
            f.units,
            (0..f.units.len() as u64).map(unit).collect::<Vec<_>>()
        );
        std::fs::remove_file(&cut).unwrap();
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn damage_inside_a_finished_file_is_an_error() {
    let path = temp_path("damaged");
    let mut w = RunWriter::create(&path, &meta()).unwrap();
    for i in 0..3 {
        w.write_unit(&unit(i), i).unwrap();
    }
    w.finish().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let c = &summary.chunk_indexes[1];
    // The last byte of the chunk's compressed records.
    bytes[(c.chunk_start_offset + c.chunk_length - 1) as usize] ^= 0x55;
    std::fs::write(&path, &bytes).unwrap();
    let e = read_run(&path).unwrap_err();
    assert!(matches!(e, McapLogError::Damaged { .. }), "{e:?}");
    assert!(e.to_string().contains("is damaged"), "{e}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn refuses_to_overwrite() {
    let path = temp_path("exists");
    std::fs::write(&path, b"precious").unwrap();
    match RunWriter::create(&path, &meta()) {
        Err(McapLogError::Exists(p)) => assert_eq!(p, path),
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("overwrote an existing file"),
    }
    assert_eq!(std::fs::read(&path).unwrap(), b"precious");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_run_file_appears_only_with_its_run_record_and_a_leftover_staging_file_is_replaced() {
    let path = temp_path("staged");
    let staging = staging_path(&path);
    // What a kill between creating and flushing used to leave: a file without its run record.
    std::fs::write(&staging, b"\x89MCAP0\r\n").unwrap();
    let w = RunWriter::create(&path, &meta()).unwrap();
    assert!(
        !staging.exists(),
        "the staging name is gone once the file has its name"
    );
    // Read while the writer is still open, as a kill at this point would leave it.
    let f = read_run(&path).unwrap();
    assert_eq!(f.meta, meta());
    assert!(!f.complete);
    drop(w);
    // Refused creation leaves neither the staging name nor a changed file.
    let before = std::fs::read(&path).unwrap();
    assert!(matches!(
        RunWriter::create(&path, &meta()),
        Err(McapLogError::Exists(_))
    ));
    assert!(!staging.exists());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn rejects_bad_arguments_and_non_runs() {
    let path = temp_path("bad");
    let mut w = RunWriter::create(&path, &meta()).unwrap();
    let mut u = unit(0);
    u.digests.pop();
    assert!(matches!(
        w.write_unit(&u, 0),
        Err(McapLogError::InvalidArgument(_))
    ));
    assert!(w.write_trace(0, "p0", 0, "t", &[0.0], &[]).is_err());
    assert!(w.write_ensemble(0, "p0", "x", "mean", &rows(1)).is_err());
    w.finish().unwrap();
    let f = read_run(&path).unwrap();
    assert!(f.units.is_empty() && f.complete);
    std::fs::remove_file(&path).unwrap();

    let plain = temp_path("plain");
    let mut wr = Writer::new(BufWriter::new(File::create(&plain).unwrap())).unwrap();
    wr.finish().unwrap();
    drop(wr);
    assert!(matches!(read_run(&plain), Err(McapLogError::NotARun(_))));
    std::fs::remove_file(&plain).unwrap();
}

/// A structural check of `value` against the JSON Schema `schema` (its `$ref`s resolved in
/// `root`'s `$defs`): `type` (one or a list), `anyOf`, an object's `required` fields and
/// its property names (none outside `properties` unless `additionalProperties` allows
/// them), each property's and array item's schema, `minimum`, and `pattern` for the two
/// patterns the schemas use (16 lowercase hex digits; lowercase hex bytes). Enough to catch a schema that does
/// not describe its messages; not a full validator.
fn check(root: &Value, schema: &Value, value: &Value, at: &str) -> Result<(), String> {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r
            .strip_prefix("#/$defs/")
            .ok_or_else(|| format!("{at}: unsupported $ref {r}"))?;
        let def = root
            .pointer(&format!("/$defs/{name}"))
            .ok_or_else(|| format!("{at}: $ref {r} not in $defs"))?;
        return check(root, def, value, at);
    }
    if let Some(any) = schema.get("anyOf").and_then(Value::as_array)
        && !any.iter().any(|s| check(root, s, value, at).is_ok())
    {
        return Err(format!("{at}: {value} matches no anyOf branch"));
    }
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => return Err(format!("{at}: bad `type` {t}")),
        };
        let is = |t: &str| match t {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "string" => value.is_string(),
            "boolean" => value.is_boolean(),
            "null" => value.is_null(),
            "number" => value.is_number(),
            // integers beyond 64 bits parse as floats here: integral ones count
            "integer" => {
                value.is_i64() || value.is_u64() || value.as_f64().is_some_and(|x| x.fract() == 0.0)
            }
            _ => false,
        };
        if !types.iter().any(|t| is(t)) {
            return Err(format!("{at}: {value} is not of type {t}"));
        }
    }
    if let (Some(min), Some(x)) = (
        schema.get("minimum").and_then(Value::as_f64),
        value.as_f64(),
    ) && x < min
    {
        return Err(format!("{at}: {x} < minimum {min}"));
    }
    if let (Some(p), Some(text)) = (
        schema.get("pattern").and_then(Value::as_str),
        value.as_str(),
    ) {
        let digits = text
            .chars()
            .all(|c| c.is_ascii_digit() || ('a'..='f').contains(&c));
        let hex = match p {
            "^[0-9a-f]{16}$" => text.len() == 16 && digits,
            "^([0-9a-f]{2})*$" => text.len() % 2 == 0 && digits,
            _ => panic!("{at}: a pattern this check does not know: {p}"),
        };
        if !hex {
            return Err(format!("{at}: {text:?} does not match {p}"));
        }
    }
    if let Value::Object(fields) = value {
        let empty = serde_json::Map::new();
        let props = schema
            .get("properties")
            .and_then(Value::as_object)
            .unwrap_or(&empty);
        if let Some(req) = schema.get("required").and_then(Value::as_array) {
            for r in req.iter().filter_map(Value::as_str) {
                if !fields.contains_key(r) {
                    return Err(format!("{at}: required field `{r}` missing"));
                }
            }
        }
        for (k, v) in fields {
            let here = format!("{at}.{k}");
            match (props.get(k), schema.get("additionalProperties")) {
                (Some(s), _) => check(root, s, v, &here)?,
                (None, Some(Value::Bool(false))) => {
                    return Err(format!("{at}: field `{k}` is not in the schema"));
                }
                (None, Some(s @ Value::Object(_))) => check(root, s, v, &here)?,
                (None, _) => {}
            }
        }
    }
    if let (Value::Array(items), Some(s)) = (value, schema.get("items")) {
        for (i, v) in items.iter().enumerate() {
            check(root, s, v, &format!("{at}[{i}]"))?;
        }
    }
    Ok(())
}

fn step(realization: u64, step: u64) -> PointRecord {
    PointRecord::Step(StepRecord {
        realization,
        step,
        observables: [
            ("density".to_string(), Some(0.8 + step as f64 * 1e-3)),
            ("coordination".to_string(), None),
        ]
        .into_iter()
        .collect(),
    })
}

/// A tapping packing snapshot, as the model's blob type serializes it.
fn snapshot(realization: u64) -> PointRecord {
    let snap = worker::models::tapping::model::Snapshot {
        tap: 3,
        diameter: 1.0,
        width: 12.5,
        centres: vec![[0.5, 0.5], [1.5, 0.5]],
    };
    let Value::Object(body) = serde_json::to_value(snap).unwrap() else {
        unreachable!("a struct serializes to an object")
    };
    PointRecord::Snapshot(SnapshotRecord {
        realization,
        body,
        body_schema: worker::models::ModelSpec::Tapping(Default::default()).blob_schema(),
    })
}

/// A file with a message on every kind of channel, written through [`RunWriter`].
fn every_channel(path: &Path) {
    let mut w = RunWriter::create(path, &meta()).unwrap();
    let axis = [1.0, 2.0, 4.0];
    w.write_trace(0, "p0", 4, "t", &axis, &[0.5, f64::NAN, -0.0])
        .unwrap();
    w.write_ensemble(0, "p0", "density", "t", &rows(3)).unwrap();
    w.write_ensemble(0, "p0", "angle", "theta", &rows(2))
        .unwrap();
    w.write_record("tapping", 1, "xi=1", 0, &step(2, 0))
        .unwrap();
    w.write_record("tapping", 1, "xi=1", 1, &step(2, 1))
        .unwrap();
    w.write_record("tapping", 1, "xi=1", 1, &snapshot(2))
        .unwrap();
    let big = crate::domain::accumulate::BinSums {
        n: vec![u64::MAX, 0],
        sum: vec![i128::MIN + 1, -(1 << 100)],
        sum_sq: vec![u128::MAX, 3],
    };
    w.write_unit_sums(
        &UnitSumsRecord {
            point: 0,
            first_realization: 0,
            realizations: 3,
            sums: vec![vec![Some(big.clone()), None]],
        },
        5,
    )
    .unwrap();
    w.write_unit(&unit(0), 6).unwrap();
    let blob = crate::records::Blob {
        realization: 4,
        step: 2,
        bytes: vec![0, 255, 16],
    };
    w.write_checkpoint(
        &crate::records::CheckpointRecord {
            point: 1,
            realization: 4,
            from_step: 0,
            step: 3,
            digest: 0x0123_4567_89ab_cdef,
            state: vec![1, 2, 250],
            values: vec![(0, 0, vec![5, -6]), (1, 2, vec![i64::MIN])],
            blobs: vec![blob.clone()],
        },
        7,
    )
    .unwrap();
    w.write_unit_progress(
        &crate::records::UnitProgress {
            point: 0,
            first_realization: 0,
            realizations: 10,
            next_realization: 2,
            digests: vec![1, u64::MAX],
            compute_ns: 12,
            sums: vec![vec![None, Some(crate::domain::accumulate::BinSums::new(2))]],
            traces: vec![(0, vec![(0, vec![1, 2])])],
            blobs: vec![blob],
        },
        8,
    )
    .unwrap();
    w.write_worker_event(
        &crate::records::WorkerEvent {
            worker: 1,
            event: crate::records::WorkerEventKind::Stalled,
            silent_s: Some(2.5),
            limit_s: Some(2.0),
            units_returned: 1,
            description: "killed after 2.5 s without progress".into(),
        },
        9,
    )
    .unwrap();
    w.write_sums(&SumsRecord {
        point: 0,
        observable: "density".into(),
        ensemble: big.clone(),
        batches: vec![big, crate::domain::accumulate::BinSums::new(2)],
    })
    .unwrap();
    w.finish().unwrap();
}

#[test]
fn every_message_validates_against_its_channels_derived_schema() {
    let path = temp_path("schemas");
    every_channel(&path);
    let bytes = std::fs::read(&path).unwrap();
    let mut seen: BTreeMap<String, (String, usize)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        let s: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(
            s["$schema"], "https://json-schema.org/draft/2020-12/schema",
            "{}",
            schema.name
        );
        assert_eq!(s["type"], "object", "{}", schema.name);
        let msg: Value = serde_json::from_slice(&m.data).unwrap();
        if let Err(e) = check(&s, &s, &msg, &m.channel.topic) {
            panic!("{}: {e}\nschema {s}\nmessage {msg}", schema.name);
        }
        seen.entry(m.channel.topic.clone())
            .or_insert((schema.name.clone(), 0))
            .1 += 1;
    }
    let names: Vec<(&str, &str)> = seen
        .iter()
        .map(|(t, (n, _))| (t.as_str(), n.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("/checkpoint", "granular.Checkpoint"),
            ("/ensemble/p0/angle", "granular.EnsembleBin.theta"),
            ("/ensemble/p0/density", "granular.EnsembleBin.t"),
            ("/sums", "granular.Sums"),
            ("/tapping/p1/snapshot", "granular.tapping.snapshot"),
            ("/tapping/p1/step", "granular.tapping.step"),
            ("/trace/p0", "granular.Trace"),
            ("/unit_progress", "granular.UnitProgress"),
            ("/unit_sums", "granular.UnitSums"),
            ("/units", "granular.Unit"),
            ("/workers", "granular.WorkerEvent"),
        ],
        "every channel kind, under the schema names old readers know"
    );
    assert_eq!(seen["/ensemble/p0/density"].1, 3);
    assert_eq!(seen["/tapping/p1/step"].1, 2);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn the_schema_check_rejects_messages_that_do_not_fit() {
    let unit_schema = serde_json::to_value(message_schema::<UnitRecord>()).unwrap();
    let good = serde_json::to_value(unit(3)).unwrap();
    assert_eq!(check(&unit_schema, &unit_schema, &good, "u"), Ok(()));
    let mut no_digests = good.clone();
    no_digests.as_object_mut().unwrap().remove("digests");
    assert!(check(&unit_schema, &unit_schema, &no_digests, "u").is_err());
    let mut bad_digest = good.clone();
    bad_digest["digests"][0] = json!("12345");
    assert!(check(&unit_schema, &unit_schema, &bad_digest, "u").is_err());
    let mut bad_type = good;
    bad_type["wall_ns"] = json!("soon");
    assert!(check(&unit_schema, &unit_schema, &bad_type, "u").is_err());

    let bin = serde_json::to_value(ensemble_schema("t")).unwrap();
    let mut required: Vec<&str> = bin["required"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    required.sort_unstable();
    assert_eq!(required, ["mean", "n", "sem", "t"]);
    let no_mean = json!({"t": 1.5, "sem": null, "n": 4});
    assert!(check(&bin, &bin, &no_mean, "bin").is_err());
    let ok = json!({"t": 1.5, "mean": 0.7, "sem": null, "n": 4});
    assert_eq!(check(&bin, &bin, &ok, "bin"), Ok(()));
    let other_axis = json!({"theta": 1.5, "mean": 0.7, "sem": null, "n": 4});
    assert!(check(&bin, &bin, &other_axis, "bin").is_err());
    let negative_n = json!({"t": 1.5, "mean": 0.7, "sem": 0.1, "n": -4});
    assert!(check(&bin, &bin, &negative_n, "bin").is_err());

    let PointRecord::Step(s) = step(0, 0) else {
        unreachable!()
    };
    let schema = serde_json::to_value(PointRecord::Step(s.clone()).schema("tapping")).unwrap();
    let mut missing = serde_json::to_value(&s).unwrap();
    missing.as_object_mut().unwrap().remove("density");
    assert!(check(&schema, &schema, &missing, "step").is_err());

    let PointRecord::Snapshot(snap) = snapshot(1) else {
        unreachable!()
    };
    let schema =
        serde_json::to_value(PointRecord::Snapshot(snap.clone()).schema("tapping")).unwrap();
    let good = serde_json::to_value(&snap).unwrap();
    assert_eq!(check(&schema, &schema, &good, "snapshot"), Ok(()));
    for field in ["realization", "tap", "centres"] {
        let mut missing = good.clone();
        missing.as_object_mut().unwrap().remove(field);
        assert!(
            check(&schema, &schema, &missing, "snapshot").is_err(),
            "{field}"
        );
    }
    let mut flat = good.clone();
    flat["centres"] = json!([0.5, 0.5]);
    assert!(
        check(&schema, &schema, &flat, "snapshot").is_err(),
        "centres are pairs"
    );

    let sums = serde_json::to_value(message_schema::<SumsRecord>()).unwrap();
    let bad = json!({"point": 0, "observable": "density",
                     "ensemble": {"n": [1], "sum": [0.5], "sum_sq": [1]}, "batches": []});
    assert!(
        check(&sums, &sums, &bad, "sums").is_err(),
        "a fractional sum"
    );
}

#[test]
fn messages_keep_their_json_form() {
    // the bytes old readers (the Python package, older granular) parse
    let axis_first = serde_json::to_string(&EnsembleBinMessage {
        axis: BTreeMap::from([("theta".to_string(), Some(0.25))]),
        mean: Some(-0.0),
        sem: None,
        n: 7,
    })
    .unwrap();
    assert_eq!(axis_first, r#"{"theta":0.25,"mean":-0.0,"sem":null,"n":7}"#);
    let trace = serde_json::to_string(&TraceMessage {
        realization: 2,
        values: finite_slice(&[1.0, f64::INFINITY]),
    })
    .unwrap();
    assert_eq!(trace, r#"{"realization":2,"values":[1.0,null]}"#);
    let u = serde_json::to_value(unit(1)).unwrap();
    assert_eq!(u["digests"][1], "0000000000000001");
}
