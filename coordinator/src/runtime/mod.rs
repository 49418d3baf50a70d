//! The runtime of a run: the plan of work units and the ledger that commits them (into the
//! exact accumulators of [`runfile::domain::accumulate`]), the transports to the workers, and the
//! run loop.
//!
//! - [`ledger`]: work units, leases, checkpoints and the exact commit of samples;
//! - [`memory`]: what a run needs in memory, against the machine's (absurd sizes are refused);
//! - [`transport`]: worker processes over iceoryx2 ([`transport::IpcHub`]), or in-process
//!   workers for tests;
//! - [`run_loop`]: the coordinator's loop: hands out units, ingests batches, reports progress;
//! - [`target`]: the stopping rule of a `--target-sem` run (units accepted in order);
//! - [`watchdog`]: stall detection (a silent worker that holds work is killed and replaced).

pub mod ledger;
pub mod memory;
pub mod run_loop;
pub mod target;
pub mod transport;
pub mod watchdog;
