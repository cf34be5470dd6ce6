//! Stopping a long run on SIGINT or SIGTERM without losing its work.
//!
//! An oedometer run checkpoints every `checkpoint_every` steps, a deposit every 10 minutes; killed
//! between two checkpoints a run loses the steps since the last one (tens of minutes on a large
//! sample). With [`install`] in force, the first SIGINT (Ctrl-C) or SIGTERM only raises a flag; the run
//! writes a checkpoint after its current step (a deposit's Rapier fall: when the fall ends), its
//! summary, and ends with status 128 + the signal number, as a shell reports a killed command. A
//! `--resume` then continues exactly (a checkpoint at any step is an exact restart point). A second
//! signal ends the process at once.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// Raised by the first SIGINT or SIGTERM once [`install`] has run.
static STOP: AtomicBool = AtomicBool::new(false);
/// The signal that raised [`STOP`] (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    // Only async-signal-safe work here: two atomic stores and signal(2).
    SIGNAL.store(signal, Ordering::SeqCst);
    STOP.store(true, Ordering::SeqCst);
    // SAFETY: signal(2) is async-signal-safe; the default disposition makes a second signal end the
    // process at once.
    unsafe {
        libc::signal(signal, libc::SIG_DFL);
    }
}

/// Catches SIGINT and SIGTERM from now on and returns the flag they raise.
pub fn install() -> &'static AtomicBool {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores atomics and restores the default disposition.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
    &STOP
}

/// The signal caught since [`install`], if any: (number, name).
pub fn caught() -> Option<(i32, &'static str)> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        libc::SIGINT => Some((libc::SIGINT, "SIGINT")),
        libc::SIGTERM => Some((libc::SIGTERM, "SIGTERM")),
        other => Some((other, "a signal")),
    }
}
