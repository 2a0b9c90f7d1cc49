//! `penumbra graph preview`: render one node's value, or every node and the main preview, as
//! Shader Graph's preview windows show them, on a long-lived device with the normal renderer.
//! Node previews use the editor's compilation (`compile_preview_uniforms`: node constants in
//! the material block), so the CLI's images and the editor's are the same.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use penumbra_render::{write_image, GpuContext, OutputKind, PreviewModel, PreviewView, Renderer};

/// Arguments of `penumbra graph preview`.
#[derive(Args)]
pub struct PreviewArgs {
    /// The `.graph.json` file.
    graph: PathBuf,
    /// Preview only this node (writes `--out FILE`); without it, every node and the main
    /// preview are written into the folder `--out DIR` as `<node>.png`, `<node>.exr`, `main.png`.
    #[arg(long)]
    node: Option<String>,
    /// Only the main preview (the whole shader, on a sphere unless `--mesh` or `--model`),
    /// written to `--out FILE` (a .png), as the editor's main preview shows it.
    #[arg(long, conflicts_with = "node")]
    main: bool,
    /// Output port of `--node` (default: its first output, as Shader Graph shows).
    #[arg(long, requires = "node")]
    port: Option<String>,
    /// The preview mesh (default: a sphere for nodes that depend on geometry, else a quad).
    #[arg(long, value_enum)]
    mesh: Option<PreviewMesh>,
    /// Draw on every mesh of this glTF file (`.gltf` / `.glb`), centred and framed, instead
    /// of `--mesh` (as the editor's main preview does with a model of the project).
    #[arg(long, conflicts_with = "mesh")]
    model: Option<PathBuf>,
    /// Orbit the camera this many degrees about +Y from the default view (the editor's
    /// main-preview drag; positive moves the camera to the right).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw: f32,
    /// Orbit the camera this many degrees up from the default view (negative: down).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pitch: f32,
    /// Magnify the view (0.1 to 10; 2 shows the mesh twice as large).
    #[arg(long, default_value_t = 1.0)]
    zoom: f32,
    /// The direction the preview light travels, `X,Y,Z` in world space (default
    /// -0.4,-0.6,-0.7: from the upper right front).
    #[arg(long, value_parser = parse_direction, allow_hyphen_values = true)]
    light: Option<glam::Vec3>,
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

fn parse_direction(text: &str) -> Result<glam::Vec3, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let numbers: Vec<f32> = parts.iter().filter_map(|p| p.parse().ok()).collect();
    if parts.len() != 3 || numbers.len() != 3 {
        return Err(format!(
            "`{text}` is not a direction; give three numbers X,Y,Z (e.g. -0.4,-0.6,-0.7)"
        ));
    }
    let d = glam::Vec3::new(numbers[0], numbers[1], numbers[2]);
    if !d.is_finite() || d.length() < 1e-6 {
        return Err(format!("`{text}` must be a finite, non-zero direction"));
    }
    Ok(d)
}

/// How every image of one run is drawn: mesh or model, and the view.
struct Setup {
    mesh: Option<PreviewMesh>,
    model: Option<PathBuf>,
    view: PreviewView,
    size: u32,
}

/// Runs `penumbra graph preview`.
pub fn run(args: PreviewArgs) -> Result<()> {
    if !(8..=2048).contains(&args.size) {
        bail!("--size must be 8 to 2048, not {}", args.size);
    }
    if !(0.1..=10.0).contains(&args.zoom) {
        bail!("--zoom must be 0.1 to 10, not {}", args.zoom);
    }
    if let Some(model) = &args.model {
        if !model.is_file() {
            bail!(
                "--model {}: there is no such file; give a .gltf or .glb file",
                model.display()
            );
        }
    }
    let setup = Setup {
        mesh: args.mesh,
        model: args.model.clone(),
        view: PreviewView {
            yaw: args.yaw,
            pitch: args.pitch,
            zoom: args.zoom,
            light_direction: args.light,
        },
        size: args.size,
    };
    let graph = penumbra_graph::load(&args.graph).map_err(|e| anyhow!("{e}"))?;
    let mut renderer = Renderer::new(GpuContext::new()?);
    if args.main {
        if crate::output_kind(&args.out)? != OutputKind::Png {
            bail!("--main writes a .png file; give --out FILE.png");
        }
        let main = penumbra_graph::compile_main_preview_uniforms(&graph)
            .map_err(|e| anyhow!("{e}"))?
            .compiled;
        render_preview(
            &mut renderer,
            main,
            &setup,
            Some(PreviewMesh::Sphere),
            &args.out,
            OutputKind::Png,
        )?;
        println!("wrote {}", args.out.display());
        println!("adapter: {}", renderer.ctx.adapter_description());
        return Ok(());
    }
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
            render_preview(&mut renderer, compiled, &setup, None, &args.out, kind)?;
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
                    &setup,
                    None,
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
                    &setup,
                    None,
                    &args.out.join(format!("{}.exr", node.id)),
                    OutputKind::Exr,
                )?;
                written += 1;
            }
            // Constants as uniforms, as the editor's main preview (the same image either way).
            let main = penumbra_graph::compile_main_preview_uniforms(&graph)
                .map_err(|e| anyhow!("{e}"))?
                .compiled;
            render_preview(
                &mut renderer,
                main,
                &setup,
                Some(PreviewMesh::Sphere),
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
    setup: &Setup,
    fallback: Option<PreviewMesh>,
    out: &Path,
    kind: OutputKind,
) -> Result<()> {
    use penumbra_render::PreviewMesh as Mesh;
    let model = match (&setup.model, setup.mesh.or(fallback)) {
        (Some(path), _) => PreviewModel::Gltf(path.clone()),
        (None, Some(PreviewMesh::Sphere)) => PreviewModel::Builtin(Mesh::Sphere),
        (None, Some(PreviewMesh::Cube)) => PreviewModel::Builtin(Mesh::Cube),
        (None, Some(PreviewMesh::Quad)) => PreviewModel::Builtin(Mesh::Quad),
        (None, Some(PreviewMesh::Plane)) => PreviewModel::Builtin(Mesh::Plane),
        // As Shader Graph: a sphere for values that depend on geometry, else a quad.
        (None, None) if compiled.preview_3d => PreviewModel::Builtin(Mesh::Sphere),
        (None, None) => PreviewModel::Builtin(Mesh::Quad),
    };
    let shader = penumbra_assets::loaded_graph(compiled);
    let image = renderer.preview_with(&shader, &[], &model, &setup.view, setup.size, kind)?;
    write_image(&image, out)?;
    Ok(())
}
