//! Numerical methods: portable elementary functions, the Mittag-Leffler function on the negative real axis, Mittag-Leffler
//! waiting times, and weighted nonlinear least-squares fits.

pub mod elementary;
pub mod fit;
pub mod mittag_leffler;
pub mod waiting_time;
