//! footprint's GPU side, on wgpu: the device (`device`), small GPU utilities (`util`), the
//! bind-group layout vocabulary, the scene's enums as wgpu's (`to_wgpu`), the engine that draws a prepared frame and keeps what later frames reuse, and one
//! folder per technique under `techniques/`.

mod bind_layout;
pub mod device;
pub mod engine;
pub mod techniques;
mod to_wgpu;
pub mod util;

#[cfg(test)]
mod test_support;
#[cfg(test)]
mod wgsl_tests;
