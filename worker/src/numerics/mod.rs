//! Numerical methods: portable elementary functions, the Mittag-Leffler function on the negative real axis, Mittag-Leffler
//! waiting times, weighted nonlinear least-squares fits, and the intervals of fitted
//! parameters that hold for ensemble curves.

pub mod batches;
pub mod elementary;
pub mod fit;
pub mod intervals;
pub(crate) mod linalg;
pub mod mittag_leffler;
pub mod waiting_time;
