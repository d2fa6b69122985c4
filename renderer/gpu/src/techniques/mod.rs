//! One folder per technique, each with its pipelines and passes; its WGSL is in the mirrored
//! `wgsl/<technique>/` folder.

pub mod antialiasing;
pub mod bc1;
pub mod mipgen;
pub mod projection;
