//! The Embree device and its errors.

use std::ffi::{CStr, c_char, c_void};
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::{Arc, Mutex};

use embree4_sys as sys;

/// An error reported by Embree, or by a callback that Embree ran.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmbreeError {
    /// Embree returned an error code; `message` is what its error callback said.
    #[error("embree: {message} (error code {code})")]
    Api {
        /// The `RTCError` value.
        code: u32,
        /// Embree's message, or the code's name when Embree gave none.
        message: String,
    },
    /// A bounds callback panicked while Embree built the scene.
    #[error("a user geometry bounds callback panicked: {0}")]
    CallbackPanicked(String),
}

/// Where the error callback leaves Embree's last message for the thread that checks it.
struct ErrorSlot(Mutex<Option<(u32, String)>>);

/// An Embree device. Cloning is cheap and shares the device; scenes keep a clone, so the
/// `RTCDevice` is released only after the last scene made on it.
#[derive(Clone)]
pub struct Device {
    inner: Arc<DeviceInner>,
}

struct DeviceInner {
    raw: sys::RTCDevice,
    errors: Box<ErrorSlot>,
    memory: Box<MemoryCounter>,
}

/// What the memory monitor callback counts: the bytes the device holds now, and the most it has
/// held (Embree's BVHs and its build's temporary arrays, not the buffers it shares with us).
#[derive(Default)]
struct MemoryCounter {
    current: AtomicI64,
    peak: AtomicI64,
}

/// The bytes an Embree device holds, from its memory monitor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeviceMemory {
    /// Held now.
    pub current: i64,
    /// The most held at any time so far.
    pub peak: i64,
}

// SAFETY: Embree devices are thread-safe (Embree's API documentation: API calls on different
// objects may run concurrently, and ray queries are reentrant).
unsafe impl Send for DeviceInner {}
// SAFETY: as above; `errors` is a Mutex and `memory` holds atomics.
unsafe impl Sync for DeviceInner {}

unsafe extern "C" fn on_error(user: *mut c_void, code: sys::RTCError, message: *const c_char) {
    // Never unwind into Embree: this body cannot panic except on a poisoned lock, which we skip.
    // SAFETY: `user` is the `ErrorSlot` registered in `Device::new`, alive as long as the device.
    let slot = unsafe { &*(user as *const ErrorSlot) };
    let text = if message.is_null() {
        String::new()
    } else {
        // SAFETY: Embree passes a NUL-terminated string valid for the duration of the call.
        unsafe { CStr::from_ptr(message) }
            .to_string_lossy()
            .into_owned()
    };
    if let Ok(mut last) = slot.0.lock() {
        *last = Some((code.0, text));
    }
}

unsafe extern "C" fn on_memory(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the `MemoryCounter` registered in `Device::with_config`, alive as long
    // as the device; Embree may call this from several build threads at once, hence atomics.
    let counter = unsafe { &*(user as *const MemoryCounter) };
    // Allocations are reported before they happen; a failed one is undone by a negative report,
    // so the running sum is what the device holds.
    let now = counter.current.fetch_add(bytes as i64, Ordering::Relaxed) + bytes as i64;
    counter.peak.fetch_max(now, Ordering::Relaxed);
    true
}

impl Device {
    /// Creates a device with Embree's default configuration.
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when Embree cannot create a device (for example, an unsupported CPU).
    pub fn new() -> Result<Device, EmbreeError> {
        Device::with_config(c"")
    }

    /// Creates a device with the configuration string `config` (Embree's `rtcNewDevice`
    /// syntax, such as `c"threads=2,set_affinity=1"`).
    ///
    /// # Errors
    /// As [`Device::new`].
    pub fn with_config(config: &CStr) -> Result<Device, EmbreeError> {
        // SAFETY: `config` is NUL-terminated and lives for the call (an empty string selects
        // the defaults, as a null pointer does).
        let raw = unsafe { sys::rtcNewDevice(config.as_ptr()) };
        if raw.is_null() {
            // SAFETY: rtcGetDeviceError accepts a null device and reports the creation error.
            let code = unsafe { sys::rtcGetDeviceError(std::ptr::null_mut()) };
            return Err(EmbreeError::Api {
                code: code.0,
                message: "cannot create a device".into(),
            });
        }
        let errors = Box::new(ErrorSlot(Mutex::new(None)));
        // SAFETY: `errors` is heap-allocated and owned by the returned Device, which releases
        // the RTCDevice (and with it the callback) before dropping `errors`.
        unsafe {
            sys::rtcSetDeviceErrorFunction(
                raw,
                Some(on_error),
                &*errors as *const ErrorSlot as *mut c_void,
            )
        };
        let memory = Box::<MemoryCounter>::default();
        // SAFETY: as for `errors`: `memory` is heap-allocated and released after the device.
        unsafe {
            sys::rtcSetDeviceMemoryMonitorFunction(
                raw,
                Some(on_memory),
                &*memory as *const MemoryCounter as *mut c_void,
            )
        };
        Ok(Device {
            inner: Arc::new(DeviceInner {
                raw,
                errors,
                memory,
            }),
        })
    }

    /// The bytes the device holds now, and the most it has held.
    pub fn memory(&self) -> DeviceMemory {
        let m = &self.inner.memory;
        DeviceMemory {
            current: m.current.load(Ordering::Relaxed),
            peak: m.peak.load(Ordering::Relaxed),
        }
    }

    /// The raw handle, for the scene module.
    pub(super) fn raw(&self) -> sys::RTCDevice {
        self.inner.raw
    }

    /// Embree's version number, e.g. 40400 for 4.4.0.
    pub fn version(&self) -> isize {
        // SAFETY: `self.raw()` is a live device.
        unsafe {
            sys::rtcGetDeviceProperty(
                self.raw(),
                sys::RTCDeviceProperty::RTC_DEVICE_PROPERTY_VERSION,
            )
        }
    }

    /// Turns the device's pending error, if any, into an [`EmbreeError`]. Called after every
    /// API call that can fail.
    pub(super) fn check(&self) -> Result<(), EmbreeError> {
        // SAFETY: `self.raw()` is a live device; this reads and clears its error flag.
        let code = unsafe { sys::rtcGetDeviceError(self.raw()) };
        let last = self.inner.errors.0.lock().ok().and_then(|mut l| l.take());
        if code == sys::RTCError::RTC_ERROR_NONE {
            return Ok(());
        }
        let message = match last {
            Some((_, m)) if !m.is_empty() => m,
            _ => format!("{code:?}"),
        };
        Err(EmbreeError::Api {
            code: code.0,
            message,
        })
    }
}

impl Drop for DeviceInner {
    fn drop(&mut self) {
        // SAFETY: every scene holds a `Device` clone, so none outlives this call.
        unsafe { sys::rtcReleaseDevice(self.raw) };
    }
}
