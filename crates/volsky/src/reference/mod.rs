//! The CPU reference: an f64 twin of every WGSL function (same names, same
//! argument order), and a brute-force renderer of the same integral with
//! shadow-map or exact (ray-cast) visibility. This is the ground truth that
//! tests and benchmarks compare GPU images with.

pub mod ali;
pub mod atmosphere;
pub mod math;
pub mod media;
pub mod media_scattering;
pub mod multi_order;
pub mod multiple_scattering;
pub mod noise;
pub mod ray;
pub mod render;
pub mod shadow;
pub mod single_scattering;
pub mod spectral;
pub mod surface;
pub mod tonemap;
