//! `footprint._footprint`, the native half of the Python package `footprint`: the engine of
//! the service (`footprint::job::Session`) in the Python process, NumPy arrays in and out.
//!
//! The Python half (`renderer/python/footprint/__init__.py`) turns dicts and paths into JSON
//! text and arrays; this module reads, checks and renders them with the code the program runs
//! (`footprint::job`), with the GIL released while it works.

mod textures;

use footprint::job::{self, PreparedScenes, SceneSource, Session};
use footprint_cpu::output;
use footprint_cpu::prepare::Phases;
use footprint_scene::error::Failure;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray3};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};
use textures::ArrayTexture;

create_exception!(
    _footprint,
    SceneError,
    PyValueError,
    "A scene (or a file it names, or an argument) is wrong. `problems` is a list of (JSON pointer, message); `file` names the scene."
);
create_exception!(
    _footprint,
    GpuError,
    PyRuntimeError,
    "The device failed (no adapter, a driver error, a lost device); the next call gets a fresh device."
);
create_exception!(
    _footprint,
    InternalError,
    PyRuntimeError,
    "A bug in footprint (a Rust panic), caught: the call failed, the renderer stays usable with a fresh device."
);

/// What one `Engine` keeps: the service's session, the textures registered by name and the
/// scenes prepared by earlier calls.
struct State {
    session: Session,
    registered: HashMap<String, ArrayTexture>,
    scenes: PreparedScenes,
}

/// One device and all of the engine's caches (pipelines, textures, targets, decoded images),
/// like `footprint serve`. Calls from several threads take turns.
#[pyclass(frozen, module = "footprint._footprint")]
struct Engine {
    state: Mutex<State>,
    /// Frames drawn by this renderer, counted as each is done: another thread reads it while a
    /// call renders, without waiting for the call's lock.
    frames_drawn: AtomicU64,
}

/// What a render gives back to Python: the sRGB image, the linear image if asked, the stats
/// if asked.
type Frame = (Vec<u8>, (usize, usize), Option<Vec<f32>>, Option<serde_json::Value>);

/// How a render call ended, carried out of the GIL-free section.
enum Outcome {
    Drawn(Frame),
    /// Python's signal check raised (Ctrl-C) after this many of the call's frames.
    Interrupted(PyErr, u32),
}

/// The sRGB image, the linear one if asked for, the stats dict if asked for, as Python sees them.
type Images<'py> = (Bound<'py, PyArray3<u8>>, Option<Bound<'py, PyArray3<f32>>>, Option<Bound<'py, PyAny>>);

impl Engine {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic is caught inside the lock (`render`), so a poisoned lock holds a consistent
        // state; its engine was dropped.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// `work` on the state, as every call that reaches the engine runs (with the GIL released):
    /// a failure drops the engine when the device may be broken; a panic is caught, drops the
    /// engine (its state is unknown) and becomes `Caught::Panic`, and the lock stays usable.
    fn guarded<T>(&self, work: impl FnOnce(&mut State) -> Result<T, Failure>) -> Result<T, Caught> {
        let mut state = self.lock();
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&mut state))) {
            Ok(r) => {
                if let Err(f) = &r {
                    state.session.after_failure(f);
                }
                r.map_err(Caught::Failure)
            }
            Err(panic) => {
                state.session.drop_engine();
                Err(Caught::Panic(panic_message(panic)))
            }
        }
    }
}

#[pymethods]
impl Engine {
    #[new]
    #[pyo3(signature = (adapter=None))]
    fn new(adapter: Option<String>) -> Engine {
        let state = State { session: Session::new(adapter), registered: HashMap::new(), scenes: PreparedScenes::default() };
        Engine { state: Mutex::new(state), frames_drawn: AtomicU64::new(0) }
    }

    /// Frames this renderer has drawn, over all calls, each counted once it is done.
    #[getter]
    fn frames_drawn(&self) -> u64 {
        self.frames_drawn.load(Ordering::Relaxed)
    }

    /// Scenes this renderer has read, checked and loaded: a call that repeats a scene, or
    /// changes only its camera, takes the one prepared before and adds none.
    #[getter]
    fn scenes_prepared(&self, py: Python<'_>) -> u64 {
        py.detach(|| self.lock().scenes.made())
    }

    /// Register `array` as the texture `name` (scenes name it with `{"array": name}`).
    fn texture(&self, py: Python<'_>, name: String, array: &Bound<'_, PyAny>, srgb: bool) -> PyResult<()> {
        let texture = textures::from_array(array, srgb).map_err(|e| bad_array(py, &name, e))?;
        // The lock is taken without the GIL: a render holding it takes the GIL between frames.
        py.detach(|| self.lock().registered.insert(name, texture));
        Ok(())
    }

    /// Render a scene: `path` (a file; relative paths from its folder unless `base_dir` is
    /// given) or `text` (JSON; relative paths from `base_dir`, default the working folder), with
    /// `arrays` the call's own textures by name. Returns (srgb, linear or None, stats dict or
    /// None). Between frames, with the GIL taken for a moment, Python's signal check runs:
    /// Ctrl-C stops the call after the frame in progress, with its exception's `frames_drawn`.
    /// `panic_after_frame` is for tests only: a panic there, inside the engine's frame loop,
    /// exercises the recovery every call has (`Renderer._panic_for_tests`).
    #[pyo3(signature = (*, path=None, text=None, name, base_dir, arrays, frames, linear, stats, panic_after_frame=None))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        path: Option<PathBuf>,
        text: Option<String>,
        name: String,
        base_dir: Option<PathBuf>,
        arrays: HashMap<String, (Bound<'py, PyAny>, bool)>,
        frames: u32,
        linear: bool,
        stats: bool,
        panic_after_frame: Option<u32>,
    ) -> PyResult<Images<'py>> {
        let mut call = HashMap::new();
        for (key, (array, srgb)) in &arrays {
            call.insert(key.clone(), textures::from_array(array, *srgb).map_err(|e| bad_array(py, key, e))?);
        }
        let outcome = py.detach(|| {
            self.guarded(|state| {
                // Reading the scene file is part of `parse`, as in the program.
                let mut phases = Phases::default();
                let text = match (path, text) {
                    (Some(path), None) => {
                        let (name, text, folder) = phases.time("parse", || read_scene_file(&path))?;
                        (name, text, base_dir.unwrap_or(folder))
                    }
                    (None, Some(text)) => (name, text, base_dir.unwrap_or_else(|| PathBuf::from("."))),
                    _ => return Err(Failure::Device("render takes a path or a text".into())),
                };
                let mut interrupted = None;
                let mut after_frame = |n: u32| {
                    self.frames_drawn.fetch_add(1, Ordering::Relaxed);
                    if panic_after_frame == Some(n) {
                        panic!("a panic asked for after frame {n} (Renderer._panic_for_tests)");
                    }
                    match Python::attach(|py| py.check_signals()) {
                        Ok(()) => ControlFlow::Continue(()),
                        Err(e) => {
                            interrupted = Some((e, n));
                            ControlFlow::Break(())
                        }
                    }
                };
                let frame = render_frame(state, phases, text, &call, frames, linear, stats, &mut after_frame)?;
                Ok(match frame {
                    Some(frame) => Outcome::Drawn(frame),
                    None => {
                        let (e, n) = interrupted.expect("the engine stops only when the watcher says so");
                        Outcome::Interrupted(e, n)
                    }
                })
            })
        });
        let (srgb, (h, w), lin, st) = match outcome.map_err(|c| c.into_py_err(py))? {
            Outcome::Drawn(frame) => frame,
            Outcome::Interrupted(e, drawn) => return Err(stopped(py, e, drawn, frames)),
        };
        // Ctrl-C during the last frame or the readback: the frame is done; raise now.
        py.check_signals()?;
        let srgb = PyArray1::from_vec(py, srgb).reshape([h, w, 4])?;
        let lin = lin.map(|v| PyArray1::from_vec(py, v).reshape([h, w, 4])).transpose()?;
        let st = st.map(|v| to_python(py, &v)).transpose()?;
        Ok((srgb, lin, st))
    }
}

/// The signal check's exception (KeyboardInterrupt for Ctrl-C) of a call stopped after
/// `drawn` of its `frames` frames: it carries `frames_drawn` and says so in a note.
fn stopped(py: Python<'_>, err: PyErr, drawn: u32, frames: u32) -> PyErr {
    let value = err.value(py);
    // Setting an attribute or a note on a fresh exception instance cannot fail.
    let _ = value.setattr("frames_drawn", drawn);
    let _ = value.call_method1("add_note", (format!("footprint: the render stopped after frame {drawn} of {frames}"),));
    err
}

/// The scene file's text, name and folder, read as the program reads it.
fn read_scene_file(path: &std::path::Path) -> Result<(String, String, PathBuf), Failure> {
    let name = path.display().to_string();
    let text = footprint_scene::limits::read_regular_file(path, footprint_scene::limits::MAX_SCENE_FILE_BYTES)
        .and_then(|b| String::from_utf8(b).map_err(|e| format!("the scene is not UTF-8 text: {e}")))
        .map_err(|e| Failure::bad(&name, "", e))?;
    Ok((name, text, path.parent().map(std::path::Path::to_owned).unwrap_or_default()))
}

/// Read, check and render one scene with the session's engine, as `footprint serve` does,
/// array textures put in place of the placeholders `textures::substitute` made; `None` when
/// `after_frame` stopped it. A scene prepared by an earlier call (the same, or differing only
/// in its camera) is taken as it was prepared (`PreparedScenes`).
#[allow(clippy::too_many_arguments)]
fn render_frame(
    state: &mut State,
    mut phases: Phases,
    (name, text, base_dir): (String, String, PathBuf),
    call: &HashMap<String, ArrayTexture>,
    frames: u32,
    linear: bool,
    want_stats: bool,
    after_frame: &mut dyn FnMut(u32) -> ControlFlow<()>,
) -> Result<Option<Frame>, Failure> {
    let (text, placed) = phases.time("parse", || textures::substitute(&name, text, call, &state.registered))?;
    let arrays: String = placed.iter().map(|(texture, array)| format!("{texture}={}:srgb={};", array.key, array.srgb)).collect();
    let images = &mut state.session.images;
    let prepared = state.scenes.get_or_make((&name, &text, &base_dir, &arrays), &mut phases, |phases| {
        let source = SceneSource::Inline { text: text.clone(), base_dir: base_dir.clone(), name: name.clone() };
        let (_, mut prepared) = job::read_scene(&source, images, phases)?;
        textures::place(&name, &mut prepared, placed)?;
        job::bake_for_drawing(&name, &mut prepared, phases)?;
        Ok(prepared)
    })?;
    if !(1..=footprint_scene::limits::MAX_FRAMES).contains(&frames) {
        return Err(Failure::bad(&name, "", format!("frames={frames} is outside 1..={}", footprint_scene::limits::MAX_FRAMES)));
    }
    let engine = state.session.engine(&mut phases)?;
    let Some(frame) = engine.render_watched(&name, prepared, &mut phases, frames, after_frame)? else {
        return Ok(None);
    };
    let srgb = phases.time("encode", || output::picture_rgba8(prepared.scene.output.view, &frame.half));
    let size = (frame.height as usize, frame.width as usize);
    let linear = linear.then(|| frame.linear());
    let stats = want_stats.then(|| job::frame_stats(frame.stats, &name, frame.width, frame.height, prepared, &phases));
    Ok(Some((srgb, size, linear, stats)))
}

/// The stats as the Python objects `json.loads` makes of their JSON text (the same dict, keys in
/// the same order), without the text: integers stay `int`, other numbers are `float`.
fn to_python<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::types::{PyDict, PyList};
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, None, f) => f.unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => pyo3::types::PyString::new(py, s).into_any(),
        Value::Array(items) => PyList::new(py, items.iter().map(|v| to_python(py, v)).collect::<PyResult<Vec<_>>>()?)?.into_any(),
        Value::Object(fields) => {
            let dict = PyDict::new(py);
            for (k, v) in fields {
                dict.set_item(k, to_python(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// Why a render failed, carried out of the GIL-free section.
enum Caught {
    Failure(Failure),
    Panic(String),
}

impl Caught {
    fn into_py_err(self, py: Python<'_>) -> PyErr {
        match self {
            Caught::Failure(Failure::BadInput { file, problems }) => {
                let message = Failure::BadInput { file: file.clone(), problems: problems.clone() }.to_string();
                let err = SceneError::new_err(message);
                let pairs: Vec<(String, String)> = problems.into_iter().map(|p| (p.pointer, p.message)).collect();
                let value = err.value(py);
                // Setting attributes on a fresh exception instance cannot fail.
                let _ = value.setattr("problems", pairs);
                let _ = value.setattr("file", file);
                err
            }
            Caught::Failure(Failure::Device(m)) => GpuError::new_err(m),
            Caught::Panic(m) => InternalError::new_err(format!("internal error (a bug in footprint): {m}")),
        }
    }
}

fn panic_message(panic: Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

fn bad_array(py: Python<'_>, name: &str, message: String) -> PyErr {
    Caught::Failure(Failure::bad("<arrays>", format!("/textures/{}", footprint_scene::error::pointer_token(name)), message)).into_py_err(py)
}

/// The PNG the program writes for an sRGB image (H×W×4 uint8): the same encoder, the same bytes.
#[pyfunction]
fn png_bytes(py: Python<'_>, srgb: numpy::PyReadonlyArray3<'_, u8>) -> PyResult<pyo3::Py<pyo3::types::PyBytes>> {
    let shape = srgb.shape();
    if shape[2] != 4 {
        return Err(PyValueError::new_err(format!("an sRGB image is H×W×4, not {shape:?}")));
    }
    let texels = srgb.as_array().iter().copied().collect::<Vec<u8>>();
    let bytes = output::png_bytes(shape[1] as u32, shape[0] as u32, &texels).map_err(PyValueError::new_err)?;
    Ok(pyo3::types::PyBytes::new(py, &bytes).unbind())
}

/// The `.npy` file the program writes for a linear image (H×W×4 float32): the same bytes.
#[pyfunction]
fn npy_bytes(py: Python<'_>, linear: numpy::PyReadonlyArray3<'_, f32>) -> PyResult<pyo3::Py<pyo3::types::PyBytes>> {
    let shape = linear.shape();
    if shape[2] != 4 {
        return Err(PyValueError::new_err(format!("a linear image is H×W×4, not {shape:?}")));
    }
    let values = linear.as_array().iter().copied().collect::<Vec<f32>>();
    Ok(pyo3::types::PyBytes::new(py, &output::npy_bytes(shape[1] as u32, shape[0] as u32, &values)).unbind())
}

/// The `footprint` command line with `args` (the program's name first); returns its exit code.
/// The process becomes the program: its panic hook and signal handlers are installed.
#[pyfunction]
fn cli_main(py: Python<'_>, args: Vec<String>) -> i32 {
    py.detach(|| footprint::main(args))
}

#[pymodule]
fn _footprint(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Engine>()?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("GpuError", py.get_type::<GpuError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add_function(wrap_pyfunction!(png_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(npy_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    Ok(())
}
