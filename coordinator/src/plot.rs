//! Plots (SVG and PNG). PLACEHOLDER.
