//! The Embree device: the factory of scenes and geometries.

use super::error::{self, EmbreeError};
use super::sys;
use std::ffi::{c_void, CString};
use std::ptr;
use std::sync::atomic::{AtomicIsize, Ordering};
use std::sync::Arc;

/// Configuration keys Embree's `rtcNewDevice` understands (Embree 3.13 and 4.x
/// `State::parse`). Embree silently ignores anything else, so a typo would go unnoticed;
/// [`Device::with_config`] rejects unknown keys instead.
const KNOWN_KEYS: &[&str] = &[
    "threads",
    "user_threads",
    "set_affinity",
    "affinity",
    "start_threads",
    "isa",
    "max_isa",
    "max_builder_isa",
    "frequency_level",
    "enable_selockmemoryprivilege",
    "hugepages",
    "ignore_config_files",
    "float_exceptions",
    "verbose",
    "benchmark",
    "quality",
    "scene_flags",
    "max_spatial_split_replications",
    "presplits",
    "tessellation_cache_size",
    "cache_size",
    "tri_accel",
    "tri_builder",
    "tri_traverser",
    "tri_accel_mb",
    "tri_builder_mb",
    "tri_traverser_mb",
    "accel",
    "builder",
    "traverser",
];

/// Owner of the `RTCDevice` handle and of the memory counter Embree reports into.
struct Inner {
    raw: sys::RTCDevice,
    /// Bytes Embree currently holds, from its memory monitor callback. Lives inside the
    /// `Arc` allocation, so its address (the callback's user pointer) never moves.
    memory: AtomicIsize,
    version: (u32, u32, u32),
}

// SAFETY: Embree's API is thread-safe for distinct objects and a device may be used from
// any thread (rtcNewDevice documentation); the handle is only a pointer to that object.
unsafe impl Send for Inner {}
// SAFETY: as above; the only interior state on our side is an atomic.
unsafe impl Sync for Inner {}

impl Drop for Inner {
    fn drop(&mut self) {
        // SAFETY: `raw` came from rtcNewDevice and this is the wrapper's only reference;
        // every scene and geometry of the wrapper holds an `Arc<Inner>`, so all of them
        // are gone (and released) before this runs.
        unsafe { sys::rtcReleaseDevice(self.raw) };
    }
}

/// An Embree device. Cheap to clone (shared handle); released when the last clone, scene
/// and geometry made from it are dropped.
#[derive(Clone)]
pub struct Device {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (a, b, c) = self.inner.version;
        write!(f, "Device(embree {a}.{b}.{c})")
    }
}

/// Memory monitor callback: keeps the device's byte counter current. Never unwinds.
unsafe extern "C" fn on_memory(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the address of `Inner::memory`, registered in `Device::with_config`
    // and valid until the device (which owns the callback registration) is released.
    let counter = unsafe { &*(user as *const AtomicIsize) };
    counter.fetch_add(bytes, Ordering::Relaxed);
    true
}

impl Device {
    /// A device with Embree's default configuration.
    pub fn new() -> Result<Self, EmbreeError> {
        Self::with_config("")
    }

    /// A device from an Embree configuration string such as `"threads=2,verbose=0"`.
    ///
    /// Keys are checked against the ones Embree documents; an unknown key, a key without
    /// `=value`, or an interior NUL byte is an error.
    pub fn with_config(config: &str) -> Result<Self, EmbreeError> {
        validate_config(config)?;
        let c_config = CString::new(config)
            .map_err(|_| EmbreeError::invalid_argument("device config contains a NUL byte"))?;
        // SAFETY: `c_config` is a NUL-terminated string that outlives the call.
        let raw = unsafe { sys::rtcNewDevice(c_config.as_ptr()) };
        if raw.is_null() {
            error::check(ptr::null_mut(), "rtcNewDevice")?;
            return Err(EmbreeError {
                code: sys::RTC_ERROR_UNKNOWN,
                message: "rtcNewDevice returned null".into(),
            });
        }
        let version = device_version(raw);
        let inner = Arc::new(Inner { raw, memory: AtomicIsize::new(0), version });
        let counter = &inner.memory as *const AtomicIsize as *mut c_void;
        // SAFETY: `raw` is live; `on_error` ignores its user pointer, and `counter` points
        // into the Arc allocation that owns `raw`, so it outlives the registration.
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw, Some(error::on_error), ptr::null_mut());
            sys::rtcSetDeviceMemoryMonitorFunction(raw, Some(on_memory), counter);
        }
        let device = Self { inner };
        device.check("rtcNewDevice")?;
        if version.0 != sys::RTC_VERSION_MAJOR {
            return Err(EmbreeError::invalid_argument(format!(
                "the Embree library is version {}.{}.{} but satrender was built against {} \
                 headers; rebuild (set EMBREE_DIR to pick the installation)",
                version.0,
                version.1,
                version.2,
                header_version()
            )));
        }
        Ok(device)
    }

    /// The library's version `(major, minor, patch)` (`RTC_DEVICE_PROPERTY_VERSION_*`).
    pub fn version(&self) -> (u32, u32, u32) {
        self.inner.version
    }

    /// Bytes Embree currently holds for this device's scenes (from its memory monitor).
    pub fn memory_in_use(&self) -> usize {
        self.inner.memory.load(Ordering::Relaxed).max(0) as usize
    }

    pub(crate) fn raw(&self) -> sys::RTCDevice {
        self.inner.raw
    }

    /// Collects the error of the last call on this thread, if any.
    pub(crate) fn check(&self, what: &str) -> Result<(), EmbreeError> {
        error::check(self.inner.raw, what)
    }

    /// Whether two handles refer to the same device.
    pub fn same_as(&self, other: &Device) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }
}

/// The version of the headers the bindings were generated from, e.g. `"3.13.5"`.
pub fn header_version() -> &'static str {
    let s = sys::RTC_VERSION_STRING;
    std::str::from_utf8(&s[..s.len().saturating_sub(1)]).unwrap_or("?")
}

fn device_version(raw: sys::RTCDevice) -> (u32, u32, u32) {
    let get = |p| {
        // SAFETY: `raw` is a live device; reading a version property has no preconditions.
        unsafe { sys::rtcGetDeviceProperty(raw, p) }.max(0) as u32
    };
    (
        get(sys::RTC_DEVICE_PROPERTY_VERSION_MAJOR),
        get(sys::RTC_DEVICE_PROPERTY_VERSION_MINOR),
        get(sys::RTC_DEVICE_PROPERTY_VERSION_PATCH),
    )
}

/// Checks `key=value[,key=value...]` against [`KNOWN_KEYS`].
fn validate_config(config: &str) -> Result<(), EmbreeError> {
    for item in config.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some((key, value)) = item.split_once('=') else {
            return Err(EmbreeError::invalid_argument(format!(
                "device config item {item:?} is not key=value"
            )));
        };
        let key = key.trim();
        if !KNOWN_KEYS.contains(&key) {
            return Err(EmbreeError::invalid_argument(format!(
                "unknown Embree device config key {key:?} (Embree would silently ignore it); \
                 known keys: {}",
                KNOWN_KEYS.join(", ")
            )));
        }
        if value.trim().is_empty() {
            return Err(EmbreeError::invalid_argument(format!(
                "device config key {key:?} has no value"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn creates_default_device_of_the_header_major_version() {
        let d = Device::new().unwrap();
        assert_eq!(d.version().0, sys::RTC_VERSION_MAJOR);
        assert!(header_version().starts_with(&sys::RTC_VERSION_MAJOR.to_string()));
    }

    #[test]
    fn accepts_known_config_keys() {
        let d = Device::with_config("threads=1, verbose=0,set_affinity=0").unwrap();
        assert_eq!(d.memory_in_use(), 0);
    }

    #[test]
    fn rejects_unknown_config_key_with_message() {
        let e = Device::with_config("threads=1,thraeds=2").unwrap_err();
        assert_eq!(e.code, EmbreeError::INVALID_ARGUMENT);
        assert!(e.to_string().contains("\"thraeds\""), "{e}");
    }

    #[test]
    fn rejects_malformed_config() {
        assert!(Device::with_config("threads").is_err());
        assert!(Device::with_config("threads=").is_err());
        assert!(Device::with_config("threads=1\0").is_err());
    }
}
