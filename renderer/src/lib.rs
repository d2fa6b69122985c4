//! footprint: a texturing renderer that measures itself.

pub mod engine;
pub mod error;
pub mod gpu;
pub mod load;
pub mod mesh;
pub mod mipgen;
pub mod output;
pub mod job;
pub mod render;
pub mod scene;
pub mod serve;
pub mod texture;

#[cfg(test)]
mod wgsl_tests;
