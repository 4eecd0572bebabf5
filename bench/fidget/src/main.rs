//! Fidget 0.5.1's 3D render (JIT evaluator, 1024³ voxels over [−1, 1]³, depth
//! and normals, 2 threads) of the shapes that `sphere.toml`, `gyroid.toml`,
//! `colonnade.toml` and `tanglecube.toml` next to this file describe to
//! `sdfray render` (the last two read the same `.vm` files). Prints the
//! fastest and median wall time of 10 renders after one warm-up, and the
//! number of pixels with a depth, as a check that the render did its work.
//! With a folder as its argument it also writes each image's hit mask there
//! (`<name>.mask`, one byte per pixel, rows as Fidget stores them) so that
//! `run.sh` can compare it with sdfray's.

use fidget::{
    context::Tree,
    jit::JitShape,
    raster::voxel::{render, EvalConfig, Image, RenderConfig},
    render::{CancelToken, ThreadPool},
    shape::ShapeVars,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

const SIZE: u32 = 1024;
const RUNS: usize = 10;

fn sphere() -> Tree {
    let (x, y, z) = Tree::axes();
    (x.square() + y.square() + z.square()).sqrt() - 1.0
}

/// `max(|sin 8x cos 8y + sin 8y cos 8z + sin 8z cos 8x| / 8 − 0.03, sphere)`.
fn gyroid_sphere() -> Tree {
    let (x, y, z) = Tree::axes();
    let (x8, y8, z8) = (x * 8.0, y * 8.0, z * 8.0);
    let g = x8.clone().sin() * y8.clone().cos() + y8.sin() * z8.clone().cos() + z8.sin() * x8.cos();
    (g.abs() / 8.0 - 0.03).max(sphere())
}

fn covered(img: &Image) -> usize {
    img.iter().filter(|p| p.depth > 0).count()
}

/// A `.vm` model of the project (path relative to the repository root).
fn model(path: &str) -> JitShape {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let file = std::fs::File::open(root.join(path)).expect("model file");
    let (ctx, node) = fidget::Context::from_text(file).expect("parses");
    JitShape::new(&ctx, node).expect("compiles")
}

fn bench(name: &str, shape: JitShape, pool: &ThreadPool, masks: Option<&PathBuf>) {
    let vars = ShapeVars::new();
    // The identity view maps the 1024³ voxels onto [−1, 1]³.
    let cfg = RenderConfig::from_size(SIZE.into());
    let run = || {
        let eval = EvalConfig {
            tile_sizes: None,
            threads: Some(pool),
            cancel: CancelToken::new(),
        };
        render(shape.bind(&vars).expect("binds"), &cfg, &eval).expect("renders")
    };
    let first = run();
    let pixels = covered(&first);
    if let Some(dir) = masks {
        let mask: Vec<u8> = first.iter().map(|p| u8::from(p.depth > 0)).collect();
        std::fs::write(dir.join(format!("{name}.mask")), mask).expect("writes the mask");
    }
    let mut times: Vec<f64> = (0..RUNS)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(run());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!(
        "fidget {name}: min {:.1} ms, median {:.1} ms, {pixels} pixels with a depth",
        times[0],
        times[RUNS / 2]
    );
}

fn main() {
    let pool = ThreadPool::Custom(
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("thread pool"),
    );
    let masks = std::env::args().nth(1).map(PathBuf::from);
    let masks = masks.as_ref();
    bench("sphere", JitShape::from(sphere()), &pool, masks);
    bench("gyroid", JitShape::from(gyroid_sphere()), &pool, masks);
    bench(
        "colonnade",
        model("scenes/suite/colonnade.vm"),
        &pool,
        masks,
    );
    bench(
        "tanglecube",
        model("bench/fidget/tanglecube.vm"),
        &pool,
        masks,
    );
}
