//! Renders a scene file to a PNG with the library API: prepare on the CPU (penumbra-assets),
//! render with a long-lived Renderer (penumbra-render), write the image.
//!
//! `cargo run -p penumbra-assets --example render_scene -- examples/scenes/demo.scene.toml out.png`

use std::path::PathBuf;

use penumbra_render::{write_image, GpuContext, OutputKind, RenderOptions, Renderer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let scene_path = PathBuf::from(
        args.next()
            .unwrap_or("examples/scenes/demo.scene.toml".into()),
    );
    let out = PathBuf::from(args.next().unwrap_or("scene.png".into()));

    // CPU: shaders resolved (graphs compiled), materials built, meshes and images loaded.
    let prepared = penumbra_assets::load(&scene_path)?;
    let options = RenderOptions::from_scene(&prepared.scene, OutputKind::Png);

    // GPU: one renderer for the program; each scene gets its own resources.
    let mut renderer = Renderer::new(GpuContext::new()?);
    let mut scene = renderer.prepare(prepared, options)?;
    renderer.render(&mut scene);
    write_image(&renderer.read_output(&scene)?, &out)?;
    println!(
        "wrote {} on {}",
        out.display(),
        renderer.ctx.adapter_description()
    );
    Ok(())
}
