//! The bake's threads: the work split into fixed contiguous ranges, one a core, with progress
//! reported while they run.

use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs `f(i)` for i in 0..count on every core, in fixed contiguous ranges, reporting
/// progress; the results come back in index order.
pub(super) fn parallel<T: Send + Default + Clone>(
    count: usize,
    what: &str,
    progress: &dyn Fn(&str, f32),
    f: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(count.max(1));
    let mut out = vec![T::default(); count];
    let done = AtomicUsize::new(0);
    let chunk = count.div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(chunk)
            .enumerate()
            .map(|(c, slots)| {
                let (f, done) = (&f, &done);
                s.spawn(move || {
                    for (k, slot) in slots.iter_mut().enumerate() {
                        *slot = f(c * chunk + k);
                        done.fetch_add(1, Ordering::Relaxed);
                    }
                })
            })
            .collect();
        while handles.iter().any(|h| !h.is_finished()) {
            progress(what, done.load(Ordering::Relaxed) as f32 / count.max(1) as f32);
            // Short: a small bake drawn in a render should not wait long for its last poll.
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    });
    progress(what, 1.0);
    out
}
