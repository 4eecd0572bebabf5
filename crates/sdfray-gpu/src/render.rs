//! The GPU as `sdfray-render`'s tracer: the GPU traces, `sdfray_render`
//! shades on the CPU from the depths and gradients read back. Every front
//! end (the `sdfray` command, the Python module) renders on the GPU through
//! this module, so they refuse the same things with the same words.

use crate::device::{Gpu, GpuError};
use sdfray_render::{ExternalTrace, ImageTracer, RenderError, RenderOptions};
use sdfray_shape::Shape;
use sdfray_tape::Tape;
use sdfray_trace::{CameraFrame, Settings};

/// Checks that the GPU renders `shape` with `opts`, naming the first thing
/// it does not do, before any adapter is opened (so a refusal costs
/// nothing and says the same with or without a GPU).
pub fn check_render(shape: &Shape, opts: &RenderOptions) -> Result<(), GpuError> {
    let tape = Tape::new(shape).map_err(|e| GpuError::Unsupported(e.to_string()))?;
    let mut settings = opts.settings.clone();
    // The GPU traces every ray with the full tape: pruning is dropped, not
    // refused (the statistics record it so).
    settings.prune.clear();
    crate::check_settings(&tape, &settings)
}

impl ImageTracer for Gpu {
    fn device(&self) -> String {
        format!("gpu: {}", self.adapter().name)
    }

    fn trace(
        &self,
        tape: &Tape,
        frame: &CameraFrame,
        settings: &Settings,
        cone_tile: Option<u32>,
        gradients: bool,
    ) -> Result<ExternalTrace, RenderError> {
        let traced = self
            .trace_image_with_cone(tape, frame, settings, cone_tile, gradients)
            .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(ExternalTrace {
            rays: traced.rays,
            gradients: traced.gradients,
        })
    }
}
