//! Embree's error reporting turned into `Result`.
//!
//! Embree reports errors in two ways: a per-thread error code (`rtcGetDeviceError`, which
//! also clears it) and a device error callback that receives a message. The wrapper
//! installs [`on_error`] on every device; it stores the message in a thread-local slot,
//! because Embree calls it on the thread whose API call failed. [`check`] runs after
//! every fallible call and combines the two into an [`EmbreeError`].

use super::sys;
use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr};

/// An error reported by Embree or by the wrapper's own checks.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("embree error {code} ({}): {message}", code_name(*code))]
pub struct EmbreeError {
    /// Embree's `RTCError` code (the wrapper's own checks use the code Embree would
    /// have used, usually `RTC_ERROR_INVALID_ARGUMENT` = 2).
    pub code: u32,
    /// Embree's message, or the wrapper's description of what it rejected.
    pub message: String,
}

impl EmbreeError {
    /// `RTC_ERROR_INVALID_ARGUMENT` (2).
    pub const INVALID_ARGUMENT: u32 = sys::RTC_ERROR_INVALID_ARGUMENT;
    /// `RTC_ERROR_INVALID_OPERATION` (3).
    pub const INVALID_OPERATION: u32 = sys::RTC_ERROR_INVALID_OPERATION;

    /// An argument the wrapper rejected before Embree saw it.
    pub(crate) fn invalid_argument(message: impl Into<String>) -> Self {
        Self { code: Self::INVALID_ARGUMENT, message: message.into() }
    }

    /// Embree's name of this error code (`"RTC_ERROR_INVALID_ARGUMENT"`, ...).
    pub fn code_name(&self) -> &'static str {
        code_name(self.code)
    }
}

fn code_name(code: u32) -> &'static str {
    match code {
        sys::RTC_ERROR_NONE => "RTC_ERROR_NONE",
        sys::RTC_ERROR_UNKNOWN => "RTC_ERROR_UNKNOWN",
        sys::RTC_ERROR_INVALID_ARGUMENT => "RTC_ERROR_INVALID_ARGUMENT",
        sys::RTC_ERROR_INVALID_OPERATION => "RTC_ERROR_INVALID_OPERATION",
        sys::RTC_ERROR_OUT_OF_MEMORY => "RTC_ERROR_OUT_OF_MEMORY",
        sys::RTC_ERROR_UNSUPPORTED_CPU => "RTC_ERROR_UNSUPPORTED_CPU",
        sys::RTC_ERROR_CANCELLED => "RTC_ERROR_CANCELLED",
        _ => "unknown RTCError",
    }
}

thread_local! {
    /// The message of the last error Embree reported on this thread, not yet collected.
    static LAST_MESSAGE: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// The device error callback (`RTCErrorFunction`). Must not unwind into C: it only
/// copies the message into a thread-local slot.
pub(crate) unsafe extern "C" fn on_error(
    _user: *mut c_void,
    _code: sys::RTCError,
    msg: *const c_char,
) {
    let text = if msg.is_null() {
        String::new()
    } else {
        // SAFETY: Embree passes a NUL-terminated string valid for the duration of the call.
        unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned()
    };
    // `try_with` fails only during thread teardown; losing the message then is harmless.
    let _ = LAST_MESSAGE.try_with(|slot| {
        if let Ok(mut slot) = slot.try_borrow_mut() {
            *slot = Some(text);
        }
    });
}

/// Collects the error Embree recorded on this thread for `device` (null: errors of
/// device creation), clearing it. `what` names the call, for the message.
pub(crate) fn check(device: sys::RTCDevice, what: &str) -> Result<(), EmbreeError> {
    // SAFETY: `device` is a live device handle or null, both accepted by rtcGetDeviceError.
    let code = unsafe { sys::rtcGetDeviceError(device) };
    let message = LAST_MESSAGE.try_with(|s| s.borrow_mut().take()).ok().flatten();
    if code == sys::RTC_ERROR_NONE {
        return Ok(());
    }
    let message = match message {
        Some(m) if !m.is_empty() => format!("{what}: {m}"),
        _ => format!("{what} failed"),
    };
    Err(EmbreeError { code, message })
}
