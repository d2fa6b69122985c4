//! `footprint serve`: one process, one device, many requests.
//!
//! Each line on standard input is one JSON request; each gets exactly one JSON line back on
//! standard output, in order. A bad request — malformed JSON, a bad scene, a missing file,
//! even a bug — answers with an error and the service goes on; a device failure also drops the
//! engine, which is made again for the next request. End of input ends the service (exit 0).
//!
//! Request: `{"id": any, "command": "render" | "validate", "scene": PATH | {inline scene},
//! "base_dir": DIR (for inline scenes' relative files; default the working directory),
//! "output": PNG, "linear": NPY, "stats": JSON, "frames": N, "width": W, "height": H}`; every
//! output is optional; `width` and `height` replace the scene's output size (as `render
//! --width/--height` do).
//! Response: `{"id", "ok": true, "stats": {...}}` or `{"id", "ok": false, "exit_code": 2 | 3,
//! "error": {...}, "message": "the lines the one-shot program would print"}`.

use crate::job::{self, Outputs, SceneSource};
use footprint_cpu::prepare::Phases;
use footprint_scene::error::Failure;
use serde::Deserialize;
use serde_json::{json, Value};
use std::io::{BufRead, Write};
use std::path::PathBuf;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    #[serde(default)]
    id: Value,
    #[serde(default)]
    command: Command,
    scene: Value,
    base_dir: Option<PathBuf>,
    output: Option<PathBuf>,
    linear: Option<PathBuf>,
    stats: Option<PathBuf>,
    #[serde(default = "one")]
    frames: u32,
    width: Option<u32>,
    height: Option<u32>,
}

fn one() -> u32 {
    1
}

#[derive(Deserialize, Default, PartialEq)]
#[serde(rename_all = "snake_case")]
enum Command {
    #[default]
    Render,
    Validate,
}

struct Service {
    session: job::Session,
    requests: u64,
}

impl Service {
    fn handle(&mut self, line: &str) -> Value {
        let request: Request = match serde_json::from_str(line) {
            Ok(r) => r,
            Err(e) => return failure(Value::Null, &Failure::bad("<request>", "", format!("malformed request: {e}"))),
        };
        let id = request.id.clone();
        match self.run(&request) {
            Ok(stats) => json!({"id": id, "ok": true, "stats": stats}),
            Err(f) => {
                self.session.after_failure(&f);
                failure(id, &f)
            }
        }
    }

    fn run(&mut self, r: &Request) -> Result<Value, Failure> {
        self.requests += 1;
        let mut phases = Phases::default();
        let name;
        let source = match &r.scene {
            Value::String(path) => SceneSource::File(std::path::Path::new(path)),
            inline @ Value::Object(_) => {
                name = format!("<request {}>", if r.id.is_null() { self.requests.to_string() } else { r.id.to_string() });
                SceneSource::Inline {
                    text: inline.to_string(),
                    base_dir: r.base_dir.clone().unwrap_or_else(|| PathBuf::from(".")),
                    name: name.clone(),
                }
            }
            _ => return Err(Failure::bad("<request>", "/scene", "must be a scene file's path or a scene object")),
        };
        let size = (r.width.is_some() || r.height.is_some()).then_some((r.width, r.height));
        let (name, mut prepared) = job::read_scene_sized(&source, size, &mut self.session.images, &mut phases)?;
        if r.command == Command::Validate {
            return Ok(json!({"scene": name, "valid": true}));
        }
        job::bake_for_drawing(&name, &mut prepared, &mut phases)?;
        if !(1..=footprint_scene::limits::MAX_FRAMES).contains(&r.frames) {
            return Err(Failure::bad(
                "<request>",
                "/frames",
                format!("{} is outside 1..={}", r.frames, footprint_scene::limits::MAX_FRAMES),
            ));
        }
        let outs = Outputs { png: r.output.clone(), linear: r.linear.clone(), stats: r.stats.clone() };
        outs.check()?;
        let engine = self.session.engine(&mut phases)?;
        job::render_to_files(engine, &name, &prepared, &outs, r.frames, &mut phases)
    }
}

fn failure(id: Value, f: &Failure) -> Value {
    json!({"id": id, "ok": false, "exit_code": f.exit_code(), "error": f.to_json(), "message": f.to_string()})
}

/// Run the service until end of input.
pub fn serve(adapter: Option<String>) -> i32 {
    // In the service a panic answers one request instead of ending the process.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("internal error (a bug in footprint): {info}");
    }));
    let mut service = Service { session: job::Session::new(adapter), requests: 0 };
    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        if line.trim().is_empty() {
            continue;
        }
        let response = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| service.handle(&line))) {
            Ok(r) => r,
            Err(_) => {
                service.session.drop_engine();
                failure(Value::Null, &Failure::Device("internal error (a bug in footprint); the request was dropped".into()))
            }
        };
        // A client that went away ends the service quietly.
        if writeln!(stdout, "{response}").and_then(|_| stdout.flush()).is_err() {
            break;
        }
    }
    0
}
