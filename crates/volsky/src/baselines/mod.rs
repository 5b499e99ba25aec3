//! The paper's baselines. For now: brute force (per-pixel ray march with a
//! shadow-map test at every step), which is also the GPU ground truth.

pub mod brute;
