//! The granular run file: one MCAP file per run segment, written while the run goes and
//! readable even when the run was killed half way. A crate of its own so that any program can
//! write and read run files (and the exact sums they store) without the coordinator's command
//! line and iceoryx2 runtime; the coordinator writes them, `inspect`, `fit`, `report` and
//! `merge` read them (docs/file-format.md).
//!
//! Below the file's modules, [`domain`] holds the types every layer of the coordinator uses:
//! checked numbers, shards, fixed fit parameters and fit targets, input errors, and the exact
//! accumulators of binned samples ([`domain::accumulate::BinSums`], which the runtime fills and
//! the file stores).
//!
//! # Layout
//!
//! Every file starts with a metadata record named [`RUN_METADATA`] (`run`) whose string fields
//! are `config` (the full validated config as compact JSON), `master_seed` (decimal),
//! `program_version`, `protocol_version` (decimal), `run_id`, `started` and `command_line`.
//! All messages are JSON (`message_encoding` `json`) in zstd chunks. Each message is one Rust
//! type that derives both `Serialize` and `schemars::JsonSchema`, and its channel's
//! `jsonschema` schema (draft 2020-12) is derived from that type ([`message_schema`]), so the
//! schema cannot drift from the messages; where a channel names its own fields (an ensemble's
//! axis, a step record's observables) they are added to the derived schema by name. Schema
//! names: `granular.Unit`, `granular.Trace`, `granular.EnsembleBin.<axis_name>`,
//! `granular.Sums`, `granular.UnitSums`, `granular.<model>.<kind>`.
//!
//! | topic | one message per | message | log_time |
//! | --- | --- | --- | --- |
//! | `/units` | committed unit | [`UnitRecord`] (digests as 16-digit lowercase hex strings) | ns since run start, from the caller |
//! | `/trace/p<point>` | realization | [`TraceMessage`] `{"realization": r, "values": [..]}` | realization index |
//! | `/ensemble/p<point>/<observable>` | bin | [`EnsembleBinMessage`] `{"<axis_name>": x, "mean": m, "sem": s, "n": n}` | bin index (the channel's message count) |
//! | `/<model>/p<point>/step` | step of a realization | [`StepRecord`] `{"realization", "step", "<observable>": x, …}` | step index |
//! | `/<model>/p<point>/snapshot` | stored blob | [`SnapshotRecord`] `{"realization", …the model's fields}` | step index |
//! | `/sums` | (point, observable), at the end | [`SumsRecord`]: the exact integer sums of the ensemble and of its 16 batches (`n`, `sum`, `sum_sq` per bin, JSON integers of any size) | message index |
//! | `/unit_sums` | committed unit, just before its `/units` record | [`UnitSumsRecord`]: the unit's exact sums per observable and batch | ns since run start |
//!
//! | `/checkpoint` | checkpoint of a realization in progress (flushed at once) | [`crate::records::CheckpointRecord`]: the realization's samples and blobs since its previous checkpoint, and the model state (hex) | ns since run start |
//!
//! | `/unit_progress` | every K completed realizations of a unit not yet committed (`--checkpoint-every K`; flushed) | [`crate::records::UnitProgress`]: the unit's exact sums, digests, traces and blobs so far | ns since run start |
//!
//! | `/target` | point of a `--target-sem` run, at the end | [`TargetRecord`]: where and why the point stopped (realizations and units of its prefix, the cap, the target and the standard error reached) | message index |
//!
//! `/checkpoint` is what `granular resume` continues a killed run's realizations in progress
//! from (a realization's records from step 0 on, chained by their steps, hold all it sent
//! before its last checkpoint). It is in the run file itself, not beside it: one file is the
//! whole run (copied, merged and resumed as one), a checkpoint is durable once its chunk is
//! flushed, exactly as a unit is, and a kill at any moment leaves a file whose checkpoints up
//! to the last whole chunk read back. Every checkpoint is kept (no rewriting in place): for
//! N = 1000 disks a checkpoint is ≈ 16 kB after compression (the centres do not compress), so
//! at the tapping default of one per 20 taps it adds about half to the step records' size
//! (`scripts/bench/bench_checkpoint.sh`).
//!
//! `/unit_sums` is what `granular resume` keeps of a killed run's committed units; `/sums` is
//! what `granular merge` adds up: means and errors are derived from it, so a merge
//! of shard files is bit-identical to the run they split.
//!
//! Channel metadata: `/trace/…` carries `point`, `label`, `axis_name` and `axis` (the bin axis
//! as a JSON array, stored once instead of in every message); `/ensemble/…` carries `point`,
//! `label`, `observable` and `axis_name`. In Foxglove's plot panel, plot
//! `/ensemble/p0/density.mean` against the x-axis path `/ensemble/p0/density.t`
//! ("path (accumulated)"). An ensemble's log_time is its bin index, so its messages sit at
//! the very start of the timeline: they are not events in time, and this keeps their order
//! fixed and unique within the channel.
//!
//! JSON has no NaN or infinity: a non-finite float is written as `null` and read back as NaN.
//! Finite floats survive exactly (shortest round-trip printing, exact parsing).
//!
//! Later metadata records (e.g. `timing`, `fits`) are written with
//! [`RunWriter::write_metadata`].
//!
//! # Truncation
//!
//! [`RunWriter::write_unit`] ends the current chunk and flushes the file after each unit, so a
//! file cut short by a kill holds every unit whose `write_unit` returned. [`read_run`] scans
//! the file linearly (it does not need the summary), validates each chunk's CRC before using
//! anything in it, and stops cleanly where the file ends early: a partial chunk is dropped
//! whole. [`RunFile::complete`] tells whether the file was finished.
//!
//! # Modules
//!
//! - [`records`]: the message types of every channel, their topics and JSON forms;
//! - [`schema`]: the channels' JSON Schemas, derived from those types;
//! - [`config`]: the run's settings as the file stores them;
//! - [`writer`]: [`writer::RunWriter`], which writes a run file while the run goes;
//! - [`reader`]: [`reader::read_run`], which reads a file back (a damaged or cut file too);
//! - [`view`]: [`view::RunView`], a run read back with its plan, for the operations;
//! - [`error`]: the error of reading and writing, [`error::McapLogError`];
//! - [`lock`]: [`lock::RunLock`], the exclusive lock of a run file held while it is run or resumed;
//! - [`state`]: [`state::RunState`], running, interrupted, finished or damaged, for every reader.

#![deny(missing_docs)]

pub mod config;
pub mod domain;
pub mod error;
pub mod lock;
pub mod reader;
pub mod records;
pub mod schema;
pub mod state;
pub mod view;
pub mod writer;

#[cfg(test)]
mod tests;
