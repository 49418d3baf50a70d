//! The science of `granular`, as a library: the models (each realization writes its binned
//! observables to a [`models::SampleSink`]), the numerics they and the fits rest on, and the
//! worker loop that runs units received over iceoryx2.
#![deny(missing_docs)]

pub mod analysis;
pub mod models;
pub mod numerics;
pub mod service;
pub mod structure;
pub mod uniform;
