//! footprint's scene format: the types a scene file deserialises into (`format`), their names,
//! vocabulary and JSON Schema (`vocabulary`), parsing and checking (`check`), the limits every
//! input is held to, and the errors that report a bad input. No GPU: tools that only read
//! scenes need nothing else.

mod format;
pub use format::*;
mod vocabulary;
pub use vocabulary::*;

pub mod check;
pub mod error;
pub mod gltf_file;
pub mod limits;
pub mod transform;
pub mod uses;
