//! SIGINT and SIGTERM as a stop request.
//!
//! [`install_handlers`] makes the first SIGINT or SIGTERM set a process-wide request instead of
//! killing the process: the episode loop polls [`requested`] at every physics step, finishes
//! its MCAP log and writes its summary with the outcome `interrupted`; a sweep starts no more
//! runs. A second signal ends the process at once (exit 130 / 143), for a shutdown that hangs.
//!
//! Without [`install_handlers`] (a library user, a test) nothing changes: [`requested`] stays
//! `None` and signals keep their default action.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Set by the first SIGINT / SIGTERM (arms the immediate exit on the second one).
static STOPPING: AtomicBool = AtomicBool::new(false);
/// The signal number of the last stop signal, 0 before any.
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// A signal that asked the process to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopSignal {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM (`kill`, a batch system's time limit).
    Terminate,
}

impl StopSignal {
    /// `SIGINT` or `SIGTERM`.
    pub fn name(self) -> &'static str {
        match self {
            StopSignal::Interrupt => "SIGINT",
            StopSignal::Terminate => "SIGTERM",
        }
    }

    /// The conventional exit status of a process stopped by this signal: 128 + its number
    /// (130 for SIGINT, 143 for SIGTERM).
    pub fn exit_code(self) -> u8 {
        let n = match self {
            StopSignal::Interrupt => libc::SIGINT,
            StopSignal::Terminate => libc::SIGTERM,
        };
        (128 + n) as u8
    }
}

/// Routes SIGINT and SIGTERM to the stop request (see the module docs). Call once, early in
/// `main`.
pub fn install_handlers() -> std::io::Result<()> {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // Order matters: the exit is armed by the flag that the handler after it sets, so the
        // first signal only sets the flags and the second one exits.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, &STOPPING)?;
        signal_hook::flag::register_usize(sig, &SIGNAL, sig as usize)?;
        signal_hook::flag::register(sig, &STOPPING)?;
    }
    Ok(())
}

/// The stop request, if a SIGINT or SIGTERM has arrived since [`install_handlers`].
pub fn requested() -> Option<StopSignal> {
    match SIGNAL.load(Ordering::SeqCst) as i32 {
        libc::SIGINT => Some(StopSignal::Interrupt),
        libc::SIGTERM => Some(StopSignal::Terminate),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_follow_the_shell_convention() {
        assert_eq!(StopSignal::Interrupt.exit_code(), 130);
        assert_eq!(StopSignal::Terminate.exit_code(), 143);
        assert_eq!(requested(), None);
    }
}
