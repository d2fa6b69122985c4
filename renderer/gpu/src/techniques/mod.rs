//! One folder per technique, each with its pipelines and passes; its WGSL is in the mirrored
//! `wgsl/<technique>/` folder.

pub mod antialiasing;
pub mod bake;
pub mod bc1;
pub mod filtering;
pub mod mipgen;
pub mod multipass;
pub mod projection;
pub mod texgen;
