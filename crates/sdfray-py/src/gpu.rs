//! The GPU of `render(..., device="gpu")`: opened on first use and kept for
//! the life of the process (opening a device costs tens of milliseconds to
//! seconds); a failure to open is not kept, so a later call tries again.

use sdfray_gpu::{Gpu, GpuError};
use std::sync::{Arc, Mutex, PoisonError};

static GPU: Mutex<Option<Arc<Gpu>>> = Mutex::new(None);

/// The process's GPU, opened now if it is not yet.
pub fn open() -> Result<Arc<Gpu>, GpuError> {
    let mut held = GPU.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(gpu) = held.as_ref() {
        return Ok(gpu.clone());
    }
    let gpu = Arc::new(Gpu::new()?);
    *held = Some(gpu.clone());
    Ok(gpu)
}
