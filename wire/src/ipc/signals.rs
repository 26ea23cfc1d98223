//! SIGINT and SIGTERM as a shutdown request: the handlers (installed through `signal-hook`)
//! only set atomics, which is async-signal-safe; the process loops poll
//! [`shutdown_requested`] and return normally, so logs are flushed and iceoryx2 resources are
//! released by their destructors. iceoryx2's own handler is disabled (see
//! [`super::Domain::join`]).

use super::error::IpcError;
use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock, Mutex};

/// Set by either signal.
static SHUTDOWN: LazyLock<Arc<AtomicBool>> = LazyLock::new(Arc::default);
/// The number of the last of the two signals that arrived (0: none).
static SIGNAL: LazyLock<Arc<AtomicUsize>> = LazyLock::new(Arc::default);
/// Whether the handlers are in place (installing twice would run each action twice).
static INSTALLED: Mutex<bool> = Mutex::new(false);

/// Installs the SIGINT and SIGTERM handlers once (later calls do nothing); the default action
/// of either signal (ending the process) no longer runs.
pub(crate) fn try_install_signal_handlers() -> Result<(), IpcError> {
    let mut installed = INSTALLED.lock().unwrap_or_else(|e| e.into_inner());
    if *installed {
        return Ok(());
    }
    for sig in [SIGINT, SIGTERM] {
        // Record the signal before raising the flag, so a loop that sees the flag can name it.
        signal_hook::flag::register_usize(sig, Arc::clone(&SIGNAL), sig as usize)
            .map_err(IpcError::Signals)?;
        signal_hook::flag::register(sig, Arc::clone(&SHUTDOWN)).map_err(IpcError::Signals)?;
    }
    *installed = true;
    Ok(())
}

/// Installs SIGINT and SIGTERM handlers that only set a flag (async-signal-safe); the process
/// loops poll [`shutdown_requested`] and return normally. Idempotent. Installing can only fail
/// for signals the OS forbids handling, which these two are not; [`super::Domain::join`]
/// reports such a failure as [`IpcError::Signals`].
pub fn install_signal_handlers() {
    // Ignoring the error is the behaviour this function has always had (it returns nothing);
    // `Domain::join` uses the fallible form.
    let _ = try_install_signal_handlers();
}

/// Whether SIGINT or SIGTERM arrived.
pub fn shutdown_requested() -> bool {
    SHUTDOWN.load(Ordering::Relaxed)
}

/// The signal that requested shutdown, by name.
pub fn shutdown_signal() -> &'static str {
    match SIGNAL.load(Ordering::Relaxed) {
        s if s == SIGINT as usize => "SIGINT",
        s if s == SIGTERM as usize => "SIGTERM",
        _ => "signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The only test of this crate that raises a signal: the flag it sets stays set.
    #[test]
    fn sigterm_requests_shutdown_and_is_named_without_ending_the_process() {
        install_signal_handlers();
        install_signal_handlers(); // idempotent: still one action per signal
        signal_hook::low_level::raise(SIGTERM).unwrap();
        assert!(shutdown_requested());
        assert_eq!(shutdown_signal(), "SIGTERM");
        signal_hook::low_level::raise(SIGINT).unwrap();
        assert_eq!(shutdown_signal(), "SIGINT");
    }
}
