//! Errors are data: a bad input is a list of problems, each with the file and JSON path.

use std::fmt;

/// One thing wrong with an input, at a JSON pointer (`/materials/ground/shading`).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub pointer: String,
    pub message: String,
}

impl Problem {
    pub fn new(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Problem { pointer: pointer.into(), message: message.into() }
    }
}

/// Why the program stops; each kind has its exit code.
#[derive(Debug)]
pub enum Failure {
    /// The scene, a file it names, or the arguments are wrong (exit 2).
    BadInput { file: String, problems: Vec<Problem> },
    /// No usable device, a driver error or an internal error (exit 3).
    Device(String),
}

impl Failure {
    pub fn bad(file: &str, pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Failure::BadInput { file: file.to_owned(), problems: vec![Problem::new(pointer, message)] }
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::BadInput { .. } => 2,
            Failure::Device(_) => 3,
        }
    }

    /// A JSON form for the service and the harness.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Failure::BadInput { file, problems } => serde_json::json!({
                "kind": "bad_input",
                "file": file,
                "problems": problems.iter().map(|p| serde_json::json!({
                    "pointer": p.pointer, "message": p.message})).collect::<Vec<_>>(),
            }),
            Failure::Device(m) => serde_json::json!({"kind": "device", "message": m}),
        }
    }
}

impl fmt::Display for Failure {
    /// One line per problem: `FILE: /json/pointer: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::BadInput { file, problems } => {
                for (i, p) in problems.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    // The empty pointer is the whole document: no pointer is printed.
                    if p.pointer.is_empty() {
                        write!(f, "{file}: {}", p.message)?;
                    } else {
                        write!(f, "{file}: {}: {}", p.pointer, p.message)?;
                    }
                }
                Ok(())
            }
            Failure::Device(m) => write!(f, "error: {m}"),
        }
    }
}

/// Escape one JSON pointer token (RFC 6901).
pub fn pointer_token(s: &str) -> String {
    s.replace('~', "~0").replace('/', "~1")
}
