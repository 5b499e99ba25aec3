//! volsky: atmospheric scattering and volumetric light for flight simulators
//! and other large outdoor scenes, after Tan et al. 2020, "Adaptive volumetric
//! light and atmospheric scattering". The library knows nothing about
//! windows: the CLI and viewer both drive [`Renderer`].
//!
//! A frame, in the order of [`frame::Renderer::render`]: the optical depth
//! table (when the atmosphere changes), the sun's shadow map, the scene pass
//! (terrain colour + distance), the volumetric pass, the composite.

pub mod atmosphere;
pub mod baselines;
pub mod bench;
pub mod composite;
pub mod constants;
pub mod error;
pub mod far;
pub mod frame;
pub mod gpu;
pub mod near;
pub mod params;
pub mod probe;
pub mod reference;
pub mod resources;
pub mod rng;
pub mod scene;
pub mod shaders;
pub mod sweep;
pub mod world;

pub use error::{Error, ParamError, Result};
pub use frame::{Frame, FrameStats, Method, NearStats, RenderOptions, Renderer, WorkCounts};
pub use gpu::Context;
pub use params::Scene;
