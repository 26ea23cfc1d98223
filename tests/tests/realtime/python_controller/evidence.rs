//! What the takeover test reads besides the plant's log and answer table: every answer the
//! example published (a watcher on the command service), and quantiles of its timings.

use super::*;

/// The `p`-quantile of `v` (sorted here), in microseconds.
pub(super) fn quantile_us(v: &mut [u64], p: f64) -> f64 {
    v.sort_unstable();
    v[((v.len() - 1) as f64 * p).round() as usize] as f64 / 1e3
}

/// Every command published on a domain while it runs, as `(controller_id, tick, publish_ns)`:
/// the plant's log keeps the stamps of the applied command only, this sees every answer of the
/// example, also those that came too late to be applied.
pub(super) struct CommandWatch {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Vec<(u64, u64, u64)>>>,
}

impl CommandWatch {
    pub(super) fn start(domain: &str) -> Self {
        let (domain, stop) = (domain.to_string(), Arc::new(AtomicBool::new(false)));
        let (ready, started) = mpsc::channel();
        let stopped = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let d = Domain::join_quietly(&domain, "python-test-watch").expect("joining");
            let sub = ipc::subscriber(&d.command_service().expect("command service"), "watch")
                .expect("a command subscriber");
            ready.send(()).expect("the test waits");
            let mut seen = Vec::new();
            loop {
                let last = stopped.load(Ordering::Relaxed);
                while let Some(c) = sub.receive().expect("receiving commands") {
                    seen.push((c.controller_id, c.tick, c.publish_ns));
                }
                if last {
                    return seen;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        });
        started
            .recv_timeout(WAIT)
            .expect("the command watcher started");
        Self {
            stop,
            thread: Some(thread),
        }
    }

    pub(super) fn finish(mut self) -> Vec<(u64, u64, u64)> {
        self.stop.store(true, Ordering::Relaxed);
        let thread = self.thread.take().expect("running");
        thread.join().expect("the command watcher")
    }
}

impl Drop for CommandWatch {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
