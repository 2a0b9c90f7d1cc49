//! Times the CPU build of the clustered light list for a scene's camera and lights (what
//! `update_frame` does each frame), for docs/benchmarks.md:
//! `cargo run --release -p penumbra-render --example cluster_lists -- examples/scenes/reference_lights.scene.toml`

use std::time::Instant;

use penumbra_render::lights::{ClusterGrid, ClusterLists};

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "examples/scenes/reference_lights.scene.toml".into());
    let scene =
        penumbra_scene::Scene::load(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
    let (width, height) = (scene.settings.width, scene.settings.height);
    let view = scene.camera.view_matrix();
    let mut grid = ClusterGrid::new();
    let mut lists = ClusterLists::with_capacity(scene.lights.len());
    let mut times = Vec::new();
    for _ in 0..200 {
        let start = Instant::now();
        grid.update(&scene.camera, width, height);
        lists.assign(&grid, &view, &scene.lights);
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let listed: usize = lists.ranges.iter().map(|r| r[1] as usize).sum();
    let max = lists.ranges.iter().map(|r| r[1]).max().unwrap_or(0);
    println!(
        "{} lights, {} clusters: median {:.3} ms, p95 {:.3} ms per frame (grid + lists); {listed} entries, at most {max} lights in a cluster",
        scene.lights.len(),
        lists.ranges.len(),
        times[times.len() / 2],
        times[times.len() * 95 / 100]
    );
}
