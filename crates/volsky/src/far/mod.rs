//! The far level (the paper's low-level pipeline, ES + VFC): epipolar
//! sampling around the sun, refinement at depth breaks, per-slice 1D min-max
//! trees over the shadow map, growing-step ray march, unwarp to the screen.

pub mod epipolar;
pub mod minmax;
