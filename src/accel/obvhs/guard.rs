//! Custom code run inside a traversal (the custom primitives, alpha masks) with its panics
//! caught: the query goes on, and reports the first panic once it ends.

use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::accel::panic_message;

/// Runs custom code, keeping the first panic's message in `panic` instead of unwinding.
#[inline]
pub(super) fn guarded<T>(panic: &mut Option<String>, f: impl FnOnce() -> T) -> Option<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => Some(v),
        Err(payload) => {
            panic.get_or_insert_with(|| panic_message(&*payload));
            None
        }
    }
}
