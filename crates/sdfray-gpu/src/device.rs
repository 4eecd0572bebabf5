//! The adapter, device and queue, and the errors of the GPU backend.
//!
//! Every wgpu call that can fail is wrapped in an error scope, so a bad
//! shader or an over-limit buffer is an error value, never wgpu's default
//! panic.

use crate::lower::LowerError;
use sdfray_trace::TraceError;
use std::sync::{Arc, Mutex};

/// Errors of the GPU backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpuError {
    /// No GPU adapter could be found (no driver, no Vulkan/Metal/DX12 device).
    #[error(
        "no GPU adapter found ({0}); install a Vulkan driver (Mesa's lavapipe runs anywhere) \
         or use --device cpu"
    )]
    NoAdapter(String),
    /// The model cannot be lowered to shader code.
    #[error(transparent)]
    Lower(#[from] LowerError),
    /// A setting the GPU tracers do not implement yet.
    #[error("{0}")]
    Unsupported(String),
    /// Bad settings or rays (as the CPU tracers report them).
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The work exceeds a limit of the device.
    #[error("the GPU's limits are exceeded: {0}")]
    Limits(String),
    /// The device failed (shader compilation, lost device, mapping).
    #[error("the GPU failed: {0}")]
    Device(String),
}

/// Loop iterations after which llvmpipe ends a shader's loops
/// (`LP_MAX_TGSI_LOOP_ITERATIONS` in Mesa's gallivm).
pub const LLVMPIPE_LOOP_CAP: u64 = 65_535;

/// What the adapter says about itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterInfo {
    pub name: String,
    /// `Vulkan`, `Metal`, `Dx12`, ...
    pub backend: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `Cpu` (lavapipe), ...
    pub device_type: String,
    pub driver: String,
    /// Largest storage buffer binding, in bytes.
    pub max_storage_buffer: u64,
}

/// An open GPU: adapter, device and queue.
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: AdapterInfo,
    pub(crate) limits: wgpu::Limits,
    /// Whether the device writes timestamps around compute passes.
    pub(crate) timestamps: bool,
    /// Errors no scope caught (reported by the next call that checks).
    uncaptured: Arc<Mutex<Vec<String>>>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu").field("adapter", &self.info).finish()
    }
}

impl Gpu {
    /// Opens the first high-performance adapter of any backend (the
    /// `WGPU_BACKEND` and `WGPU_ADAPTER_NAME` variables narrow the choice).
    pub fn new() -> Result<Gpu, GpuError> {
        pollster::block_on(Gpu::open())
    }

    async fn open() -> Result<Gpu, GpuError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let raw = adapter.get_info();
        // The adapter's own limits: large images want large storage buffers.
        let limits = adapter.limits();
        // Timestamps, where the adapter has them, time the dispatches alone.
        let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("sdfray"),
                required_features: features,
                required_limits: limits.clone(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| GpuError::Device(format!("cannot open the device: {e}")))?;
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        Ok(Gpu {
            device,
            queue,
            info: AdapterInfo {
                name: raw.name,
                backend: format!("{:?}", raw.backend),
                device_type: format!("{:?}", raw.device_type),
                driver: format!("{} {}", raw.driver, raw.driver_info)
                    .trim()
                    .to_string(),
                max_storage_buffer: limits.max_storage_buffer_binding_size,
            },
            limits,
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            uncaptured,
        })
    }

    /// The adapter in use.
    #[must_use]
    pub fn adapter(&self) -> &AdapterInfo {
        &self.info
    }

    /// The most loop iterations the driver lets one shader invocation run,
    /// where it has such a cap: Mesa's llvmpipe (lavapipe) ends every loop
    /// once the loops of an invocation group have run
    /// [`LLVMPIPE_LOOP_CAP`] iterations in all, silently. There traces are
    /// split into dispatches that stay under it
    /// ([`rounds_per_dispatch`](crate::rounds_per_dispatch)), and the compute
    /// pass checks that no group of rays met it (`tests/gpu.rs` asks for
    /// dispatches of 10⁶ rounds and sees them shortened).
    #[must_use]
    pub fn loop_cap(&self) -> Option<u64> {
        let llvmpipe = |s: &str| s.to_ascii_lowercase().contains("llvmpipe");
        (llvmpipe(&self.info.name) || llvmpipe(&self.info.driver)).then_some(LLVMPIPE_LOOP_CAP)
    }

    /// Whether traces report the GPU's own time of their dispatches
    /// ([`GpuTrace::dispatch_ms`](crate::GpuTrace::dispatch_ms)): the
    /// adapter has timestamp queries.
    #[must_use]
    pub fn has_timestamps(&self) -> bool {
        self.timestamps
    }

    /// Runs `f` in a validation and an out-of-memory error scope; an error
    /// caught there (or reported uncaptured meanwhile) becomes `GpuError`.
    pub(crate) fn scoped<R>(&self, what: &str, f: impl FnOnce() -> R) -> Result<R, GpuError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let r = f();
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = o {
            return Err(GpuError::Limits(format!("{what}: {e}")));
        }
        if let Some(e) = v {
            return Err(GpuError::Device(format!("{what}: {e}")));
        }
        self.check_uncaptured(what)?;
        Ok(r)
    }

    pub(crate) fn check_uncaptured(&self, what: &str) -> Result<(), GpuError> {
        let mut v = self
            .uncaptured
            .lock()
            .map_err(|_| GpuError::Device(format!("{what}: the error log was poisoned")))?;
        if v.is_empty() {
            Ok(())
        } else {
            let all = v.join("; ");
            v.clear();
            Err(GpuError::Device(format!("{what}: {all}")))
        }
    }
}
