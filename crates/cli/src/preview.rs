//! `penumbra graph preview`: render one node's value, or every node and the main preview, as
//! Shader Graph's preview windows show them, on a long-lived device with the normal renderer.
//! Node previews use the editor's compilation (`compile_preview_uniforms`: node constants in
//! the material block), so the CLI's images and the editor's are the same.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use penumbra_render::{write_image, GpuContext, OutputKind, Renderer};

/// Arguments of `penumbra graph preview`.
#[derive(Args)]
pub struct PreviewArgs {
    /// The `.graph.json` file.
    graph: PathBuf,
    /// Preview only this node (writes `--out FILE`); without it, every node and the main
    /// preview are written into the folder `--out DIR` as `<node>.png`, `<node>.exr`, `main.png`.
    #[arg(long)]
    node: Option<String>,
    /// Output port of `--node` (default: its first output, as Shader Graph shows).
    #[arg(long, requires = "node")]
    port: Option<String>,
    /// The preview mesh (default: a sphere for nodes that depend on geometry, else a quad).
    #[arg(long, value_enum)]
    mesh: Option<PreviewMesh>,
    /// Preview size in pixels.
    #[arg(long, default_value_t = 128)]
    size: u32,
    /// A `.png` or `.exr` file with `--node` (EXR keeps the exact values, alpha included);
    /// a folder without it.
    #[arg(long)]
    out: PathBuf,
}

/// Preview meshes.
#[derive(Clone, Copy, ValueEnum)]
pub enum PreviewMesh {
    /// UV sphere, radius 0.5.
    Sphere,
    /// Unit cube.
    Cube,
    /// 1 x 1 quad facing the camera.
    Quad,
    /// 1 x 1 plane seen from above.
    Plane,
}

/// Runs `penumbra graph preview`.
pub fn run(args: PreviewArgs) -> Result<()> {
    if !(8..=2048).contains(&args.size) {
        bail!("--size must be 8 to 2048, not {}", args.size);
    }
    let graph = penumbra_graph::load(&args.graph).map_err(|e| anyhow!("{e}"))?;
    let mut renderer = Renderer::new(GpuContext::new()?);
    match &args.node {
        Some(node) => {
            let kind = crate::output_kind(&args.out)?;
            let options = penumbra_graph::PreviewOptions {
                node,
                port: args.port.as_deref(),
                keep_alpha: kind == OutputKind::Exr,
            };
            let compiled = penumbra_graph::compile_preview_uniforms(&graph, options)
                .map_err(|e| anyhow!("{e}"))?
                .compiled;
            render_preview(
                &mut renderer,
                compiled,
                args.mesh,
                args.size,
                &args.out,
                kind,
            )?;
            println!("wrote {}", args.out.display());
        }
        None => {
            std::fs::create_dir_all(&args.out)
                .with_context(|| format!("creating {}", args.out.display()))?;
            let mut written = 0;
            for node in &graph.nodes {
                if node.output_types.is_empty() {
                    continue;
                }
                let options = penumbra_graph::PreviewOptions {
                    node: &node.id,
                    port: None,
                    keep_alpha: false,
                };
                let compiled = penumbra_graph::compile_preview_uniforms(&graph, options)
                    .map_err(|e| anyhow!("{e}"))?
                    .compiled;
                let png = args.out.join(format!("{}.png", node.id));
                render_preview(
                    &mut renderer,
                    compiled.clone(),
                    args.mesh,
                    args.size,
                    &png,
                    OutputKind::Png,
                )?;
                let options = penumbra_graph::PreviewOptions {
                    node: &node.id,
                    port: None,
                    keep_alpha: true,
                };
                let exact = penumbra_graph::compile_preview_uniforms(&graph, options)
                    .map_err(|e| anyhow!("{e}"))?
                    .compiled;
                render_preview(
                    &mut renderer,
                    exact,
                    args.mesh,
                    args.size,
                    &args.out.join(format!("{}.exr", node.id)),
                    OutputKind::Exr,
                )?;
                written += 1;
            }
            let main = penumbra_graph::compile_main_preview(&graph).map_err(|e| anyhow!("{e}"))?;
            render_preview(
                &mut renderer,
                main,
                args.mesh.or(Some(PreviewMesh::Sphere)),
                args.size,
                &args.out.join("main.png"),
                OutputKind::Png,
            )?;
            println!(
                "wrote {} node previews and main.png to {}",
                written,
                args.out.display()
            );
        }
    }
    println!("adapter: {}", renderer.ctx.adapter_description());
    Ok(())
}

fn render_preview(
    renderer: &mut Renderer,
    compiled: penumbra_graph::CompiledGraph,
    mesh: Option<PreviewMesh>,
    size: u32,
    out: &Path,
    kind: OutputKind,
) -> Result<()> {
    use penumbra_render::PreviewMesh as Mesh;
    let mesh = match mesh {
        Some(PreviewMesh::Sphere) => Mesh::Sphere,
        Some(PreviewMesh::Cube) => Mesh::Cube,
        Some(PreviewMesh::Quad) => Mesh::Quad,
        Some(PreviewMesh::Plane) => Mesh::Plane,
        // As Shader Graph: a sphere for values that depend on geometry, else a quad.
        None if compiled.preview_3d => Mesh::Sphere,
        None => Mesh::Quad,
    };
    let shader = penumbra_assets::loaded_graph(compiled);
    let image = renderer.preview(&shader, &[], mesh, size, kind)?;
    write_image(&image, out)?;
    Ok(())
}
