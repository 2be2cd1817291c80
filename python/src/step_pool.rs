//! [`StepPool`]: persistent threads that each run one block of a batch's work while the calling
//! thread runs the first block itself.
//!
//! A vector environment is stepped with gaps in between: the caller's policy and Python's own
//! work run between two steps. A pool whose workers fall asleep in those gaps, with the caller
//! asleep while they work, pays for waking them one after another. Here the caller steps its own
//! block, so only the other blocks' threads need waking, and each of them first polls for
//! [`SPIN_BEFORE_PARK`], so that back-to-back steps never wake a sleeping thread at all. Every
//! poll yields the core, so that a worker sharing one core with the caller lets it run.
//! docs/PYTHON.md measures it against the rayon pool it replaced
//! (`benches/python_vector_threads.py`).

use std::any::Any;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker polls before it parks: longer than Python's own work between two
/// steps of a tight loop, short enough that a caller's slower work between steps (a policy's
/// forward pass) does not keep a core busy for nothing.
const SPIN_BEFORE_PARK: Duration = Duration::from_micros(100);

/// The generation that tells a worker to exit.
const STOP: u64 = u64::MAX;

/// Threads that each own a `W` and run `run` on it when asked.
pub(crate) struct StepPool<W: Send + Default + 'static> {
    workers: Vec<Worker<W>>,
    generation: u64,
}

/// One thread of the pool and what it shares with the caller.
struct Worker<W> {
    shared: Arc<Shared<W>>,
    handle: Option<JoinHandle<()>>,
}

/// A worker's work, and the two generations that hand it back and forth: the caller may touch
/// `work` only while `finished` equals the last generation it requested.
struct Shared<W> {
    work: Mutex<W>,
    requested: AtomicU64,
    finished: AtomicU64,
    parked: AtomicBool,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

impl<W: Send + Default + 'static> StepPool<W> {
    /// A pool of `threads` worker threads (besides the caller's), each running `run` on its work.
    pub(crate) fn new(threads: usize, run: fn(&mut W)) -> std::io::Result<Self> {
        let mut workers = Vec::with_capacity(threads);
        for k in 0..threads {
            let shared = Arc::new(Shared {
                work: Mutex::new(W::default()),
                requested: AtomicU64::new(0),
                finished: AtomicU64::new(0),
                parked: AtomicBool::new(false),
                panic: Mutex::new(None),
            });
            let mine = Arc::clone(&shared);
            let handle = std::thread::Builder::new().name(format!("d2pc-step-{k}")).spawn(move || serve(&mine, run))?;
            workers.push(Worker { shared, handle: Some(handle) });
        }
        Ok(Self { workers, generation: 0 })
    }

    /// Threads that step, the caller's included.
    pub(crate) fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Hands each worker its work (`load`, in worker order), runs `own` on the calling thread
    /// meanwhile, waits for the workers and takes their results back (`unload`, in worker order).
    /// A panic in a worker or in `own` is resumed here once every worker has finished.
    pub(crate) fn run(&mut self, mut load: impl FnMut(&mut W), own: impl FnOnce(), mut unload: impl FnMut(&mut W)) {
        for worker in &self.workers {
            load(&mut lock(&worker.shared.work));
        }
        self.generation += 1;
        for worker in &self.workers {
            worker.shared.requested.store(self.generation, Ordering::SeqCst);
            if worker.shared.parked.load(Ordering::SeqCst) {
                worker.thread().unpark();
            }
        }
        let own_result = catch_unwind(AssertUnwindSafe(own));
        for worker in &self.workers {
            wait_until(|| worker.shared.finished.load(Ordering::Acquire) == self.generation);
        }
        let mut panic = own_result.err();
        for worker in &self.workers {
            unload(&mut lock(&worker.shared.work));
            panic = panic.or_else(|| lock(&worker.shared.panic).take());
        }
        if let Some(payload) = panic {
            resume_unwind(payload);
        }
    }
}

impl<W> Worker<W> {
    fn thread(&self) -> &std::thread::Thread {
        self.handle.as_ref().expect("a running worker has its handle").thread()
    }
}

impl<W: Send + Default + 'static> Drop for StepPool<W> {
    fn drop(&mut self) {
        for worker in &mut self.workers {
            worker.shared.requested.store(STOP, Ordering::SeqCst);
            worker.thread().unpark();
            if let Some(handle) = worker.handle.take() {
                // A worker catches its panics, so joining cannot fail but for an abort.
                let _ = handle.join();
            }
        }
    }
}

/// A worker's loop: wait for a new generation (spinning, then parked), run, report.
fn serve<W>(shared: &Shared<W>, run: fn(&mut W)) {
    let mut seen = 0;
    loop {
        let generation = next_request(shared, seen);
        if generation == STOP {
            return;
        }
        seen = generation;
        if let Err(payload) = catch_unwind(AssertUnwindSafe(|| run(&mut lock(&shared.work)))) {
            *lock(&shared.panic) = Some(payload);
        }
        shared.finished.store(generation, Ordering::Release);
    }
}

/// The first requested generation other than `seen`: polls for [`SPIN_BEFORE_PARK`], yielding
/// the core between polls (on a core it shares with the caller, the caller runs), then parks.
/// The caller stores the generation before it reads `parked`, and the worker sets `parked`
/// before it reads the generation again (all sequentially consistent), so a request is never
/// missed: either the worker sees it, or the caller sees the worker parked and unparks it.
fn next_request<W>(shared: &Shared<W>, seen: u64) -> u64 {
    let start = Instant::now();
    loop {
        let generation = shared.requested.load(Ordering::Acquire);
        if generation != seen {
            return generation;
        }
        if start.elapsed() < SPIN_BEFORE_PARK {
            std::thread::yield_now();
            continue;
        }
        shared.parked.store(true, Ordering::SeqCst);
        if shared.requested.load(Ordering::SeqCst) == seen {
            std::thread::park();
        }
        shared.parked.store(false, Ordering::SeqCst);
    }
}

/// Polls until `done`, yielding the core between polls (a worker on the same core needs it).
fn wait_until(done: impl Fn() -> bool) {
    while !done() {
        std::thread::yield_now();
    }
}

/// The lock's guard, also after a panic while it was held (the panic is reported separately).
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}
