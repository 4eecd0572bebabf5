//! The GPU as the renderer's tracer: `sdfray_gpu` traces, `sdfray_render`
//! shades on the CPU from the depths and gradients read back.

use anyhow::{Context, Result};
use sdfray_gpu::Gpu;
use sdfray_render::{ExternalTrace, ImageTracer, RenderError};
use sdfray_tape::Tape;
use sdfray_trace::{CameraFrame, Settings};

/// An open GPU as an [`ImageTracer`].
pub struct GpuTracer(pub Gpu);

impl GpuTracer {
    /// Opens the GPU; the error says why none could be used.
    pub fn open() -> Result<GpuTracer> {
        Ok(GpuTracer(Gpu::new().context("--device gpu")?))
    }
}

impl ImageTracer for GpuTracer {
    fn device(&self) -> String {
        format!("gpu: {}", self.0.adapter().name)
    }

    fn trace(
        &self,
        tape: &Tape,
        frame: &CameraFrame,
        settings: &Settings,
        gradients: bool,
    ) -> Result<ExternalTrace, RenderError> {
        let traced = self
            .0
            .trace_image(tape, frame, settings, gradients)
            .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(ExternalTrace {
            rays: traced.rays,
            gradients: traced.gradients,
        })
    }
}
