//! `granular-worker`: started by the coordinator, one per core. Not meant to be run by hand.
fn main() {}
