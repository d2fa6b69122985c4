//! footprint's scene format: the types a scene file deserialises into, their names, vocabulary
//! and JSON Schema (`format`), parsing and checking (`check`), the limits every input is held
//! to, and the errors that report a bad input. No GPU: tools that only read scenes need nothing
//! else.

mod format;
pub use format::*;

pub mod check;
pub mod error;
pub mod limits;
pub mod transform;
pub mod uses;
