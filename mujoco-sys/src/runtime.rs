//! Process-global MuJoCo state: version check, error and warning handlers, the load lock.
//!
//! # Error handling strategy
//!
//! MuJoCo 2.2 reports fatal problems through `mju_error`, which by default prints the message and
//! calls `exit()`. A user handler (`mju_user_error`) may replace it, but MuJoCo assumes that the
//! handler does not return (code after `mju_error` is not written to continue), and a Rust panic
//! must not unwind through C frames. The choices made here:
//!
//! 1. **Prevent**: the safe layer validates every input before it reaches MuJoCo (ids in range,
//!    buffer lengths, joint types, finite and non-negative parameters), so the error paths of the
//!    functions it calls cannot be triggered through this API. Model compilation errors do not go
//!    through the handler at all: `mj_loadXML` installs its own handlers during compilation and
//!    returns `NULL` with the message in a buffer, which becomes [`Error::Load`].
//! 2. **Last resort**: the installed error handler writes `MuJoCo fatal error: <message>` to stderr
//!    and calls [`std::process::abort`]. It never returns into MuJoCo, never unwinds and never
//!    exits silently with a success-looking status. (A `setjmp`/`longjmp` recovery would need a C
//!    shim and leaves MuJoCo's internal stack in an undefined state, so it was not used.)
//!
//! Warnings raised through `mju_warning` (for example the first `mjWARN_BADQACC` of an `mjData`)
//! are appended to a bounded process-global list, read with [`take_warnings`]. Per-`Data` warning
//! counters are read with [`Data::warning_count`](crate::Data::warning_count).
//!
//! # Threads
//!
//! The handlers are installed once per process. Model loading uses process-global state inside
//! MuJoCo (the last parsed XML, the compiler swapping the handlers), so every load is serialised
//! by one global mutex.

use std::collections::VecDeque;
use std::ffi::CStr;
use std::io::Write;
use std::os::raw::c_char;
use std::sync::{Mutex, MutexGuard, OnceLock};

use crate::error::{Error, Result};
use crate::ffi;

/// Maximum number of warning messages kept; older ones are dropped.
pub const MAX_STORED_WARNINGS: usize = 256;

static WARNINGS: Mutex<VecDeque<String>> = Mutex::new(VecDeque::new());
static LOAD_LOCK: Mutex<()> = Mutex::new(());
static INIT: OnceLock<Result<()>> = OnceLock::new();

fn lock_ignoring_poison<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    match m.lock() {
        Ok(g) => g,
        Err(poisoned) => poisoned.into_inner(),
    }
}

fn message_text(msg: *const c_char) -> String {
    if msg.is_null() {
        return String::from("(no message)");
    }
    // SAFETY: MuJoCo passes a NUL-terminated message buffer valid for the duration of the call.
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned()
}

extern "C" fn on_mujoco_error(msg: *const c_char) {
    let text = message_text(msg);
    let mut err = std::io::stderr().lock();
    let _ = writeln!(
        err,
        "MuJoCo fatal error: {text} (MuJoCo cannot continue after an error; aborting the process)"
    );
    let _ = err.flush();
    std::process::abort();
}

extern "C" fn on_mujoco_warning(msg: *const c_char) {
    let text = message_text(msg);
    let mut list = lock_ignoring_poison(&WARNINGS);
    if list.len() == MAX_STORED_WARNINGS {
        list.pop_front();
    }
    list.push_back(text);
}

/// The MuJoCo version the bindings were generated for (`mjVERSION_HEADER`, 222 for 2.2.2).
pub const HEADER_VERSION: i32 = ffi::mjVERSION_HEADER as i32;

/// The version number of the MuJoCo library loaded at run time (`mj_version()`, 222 for 2.2.2).
pub fn library_version() -> i32 {
    // SAFETY: mj_version has no preconditions.
    unsafe { ffi::mj_version() }
}

/// The version string of the loaded library (`mj_versionString()`, e.g. "2.2.2").
pub fn library_version_string() -> String {
    // SAFETY: returns a pointer to a static NUL-terminated string.
    message_text(unsafe { ffi::mj_versionString() })
}

/// Checks the library version against the header and installs the error and warning handlers.
///
/// Called by every model load; idempotent. Returns [`Error::VersionMismatch`] when the run-time
/// library differs from the header the bindings were generated from.
///
/// ```
/// mujoco_sys::init().expect("MuJoCo 2.2.2 is installed");
/// assert_eq!(mujoco_sys::library_version(), mujoco_sys::HEADER_VERSION);
/// ```
pub fn init() -> Result<()> {
    INIT.get_or_init(|| {
        let library = library_version();
        if library != HEADER_VERSION {
            return Err(Error::VersionMismatch {
                header: HEADER_VERSION,
                library,
            });
        }
        let _guard = lock_ignoring_poison(&LOAD_LOCK);
        // SAFETY: the handler pointers are process-global; they are written once, under the
        // load lock, before any model exists.
        unsafe {
            ffi::mju_user_error = Some(on_mujoco_error);
            ffi::mju_user_warning = Some(on_mujoco_warning);
        }
        Ok(())
    })
    .clone()
}

/// Removes and returns the warning messages MuJoCo raised since the last call (oldest first).
pub fn take_warnings() -> Vec<String> {
    lock_ignoring_poison(&WARNINGS).drain(..).collect()
}

/// Holds the global load lock (see the module documentation).
pub(crate) fn load_lock() -> MutexGuard<'static, ()> {
    lock_ignoring_poison(&LOAD_LOCK)
}
