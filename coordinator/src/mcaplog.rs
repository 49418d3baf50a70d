//! The MCAP run log. PLACEHOLDER.
