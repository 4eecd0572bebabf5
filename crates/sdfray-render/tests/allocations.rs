//! Shading allocates nothing per chunk of pixels: a thread's scratch space
//! grows once, on its first chunk, and is reused for every chunk after it.
//! Counted with a counting global allocator over the shading stage (from
//! the "shading" stage report to the end of the render) of two images, one
//! of 3 chunks and one of 192: they may differ only by how often the
//! buffers grew (a few reallocations), where one allocation per chunk would
//! add 189 or more.

use glam::Vec3;
use sdfray_render::{render_with_progress, Progress, RenderOptions};
use sdfray_shape::Shape;
use sdfray_trace::{Camera, NormalMethod, Projection};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator, counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Notes the allocation count when shading starts.
#[derive(Default)]
struct ShadingStart(AtomicU64);

impl Progress for ShadingStart {
    fn stage(&self, name: &'static str, _total: u64) {
        if name == "shading" {
            self.0
                .store(ALLOCATIONS.load(Ordering::Relaxed), Ordering::Relaxed);
        }
    }
    fn advance(&self, _amount: u64) {}
}

fn scene() -> Shape {
    let ball = Shape::sphere(1.0)
        .unwrap()
        .color(Vec3::new(0.8, 0.2, 0.1))
        .unwrap();
    let cube = Shape::round_box(Vec3::splat(1.2), 0.1)
        .unwrap()
        .translate(Vec3::new(1.8, -0.4, 0.0))
        .unwrap()
        .color(Vec3::new(0.1, 0.3, 0.8))
        .unwrap();
    let floor = Shape::plane(Vec3::Y, -1.0).unwrap();
    ball.smooth_union(&cube, 0.2).unwrap().union(&floor)
}

/// Allocations of the shading stage of a `width × height` image.
fn shading_allocations(width: u32, height: u32, normals: NormalMethod) -> (u64, u64) {
    let camera = Camera {
        position: Vec3::new(1.0, 1.5, 5.0),
        look_at: Vec3::new(0.5, -0.2, 0.0),
        up: Vec3::Y,
        fov: 45.0,
        projection: Projection::Perspective,
    };
    let mut opts = RenderOptions::new(width, height);
    opts.normals = normals;
    opts.shading.shadows = true;
    opts.shading.ambient_occlusion = true;
    let start = ShadingStart::default();
    let image = render_with_progress(&scene(), &camera, &opts, &start).unwrap();
    let spent = ALLOCATIONS.load(Ordering::Relaxed) - start.0.load(Ordering::Relaxed);
    (spent, image.stats.hits)
}

#[test]
fn shading_allocates_nothing_per_chunk() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        for normals in [
            NormalMethod::Dual,
            NormalMethod::Central,
            NormalMethod::Tetra,
        ] {
            // 3 chunks of 1,024 pixels, then 192.
            let (small, small_hits) = shading_allocations(64, 48, normals);
            let (large, large_hits) = shading_allocations(512, 384, normals);
            assert!(large_hits > 40 * small_hits, "{large_hits} vs {small_hits}");
            assert!(
                large <= small + 16,
                "{normals:?}: {small} allocations shading 3 chunks, {large} shading 192"
            );
        }
    });
}
