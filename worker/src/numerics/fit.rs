//! Weighted nonlinear least-squares fits of relaxation laws (SPEC §5). PLACEHOLDER until the
//! numerics issue lands.
