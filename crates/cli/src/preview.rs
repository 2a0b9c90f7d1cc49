//! `penumbra graph preview`: render one node's value, or every node and the main preview, as
//! Shader Graph's preview windows show them, on a long-lived device with the normal renderer.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use penumbra_render::renderer::LoadedShader;
use penumbra_render::{write_image, GpuContext, OutputKind, RenderOptions, SceneRenderer};
use penumbra_scene::{
    BuiltinMesh, Camera, MaterialDesc, MeshRef, ObjectDesc, Projection, Scene, ShaderRef,
};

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
    let ctx = GpuContext::new()?;
    match &args.node {
        Some(node) => {
            let kind = output_kind(&args.out)?;
            let options = penumbra_graph::PreviewOptions {
                node,
                port: args.port.as_deref(),
                keep_alpha: kind == OutputKind::Exr,
            };
            let compiled = penumbra_graph::compile_preview_with(&graph, options)
                .map_err(|e| anyhow!("{e}"))?;
            render_preview(&ctx, compiled, args.mesh, args.size, &args.out, kind)?;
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
                let compiled = penumbra_graph::compile_preview(&graph, &node.id)
                    .map_err(|e| anyhow!("{e}"))?;
                let png = args.out.join(format!("{}.png", node.id));
                render_preview(
                    &ctx,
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
                let exact = penumbra_graph::compile_preview_with(&graph, options)
                    .map_err(|e| anyhow!("{e}"))?;
                render_preview(
                    &ctx,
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
                &ctx,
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
    println!("adapter: {}", ctx.adapter_description());
    Ok(())
}

fn output_kind(path: &Path) -> Result<OutputKind> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_lowercase)
        .as_deref()
    {
        Some("png") => Ok(OutputKind::Png),
        Some("exr") => Ok(OutputKind::Exr),
        _ => bail!(
            "{}: a node preview is written as .png or .exr",
            path.display()
        ),
    }
}

/// The preview scene: the mesh filling an orthographic view, Unity's default preview light.
fn preview_scene(mesh: PreviewMesh) -> Scene {
    let mut scene = Scene::default();
    let (builtin, position, rotation) = match mesh {
        PreviewMesh::Sphere => (
            BuiltinMesh::DEFAULT_SPHERE,
            glam::Vec3::new(0.0, 0.0, 3.0),
            glam::Quat::IDENTITY,
        ),
        PreviewMesh::Cube => (
            BuiltinMesh::Cube,
            glam::Vec3::new(0.0, 0.0, 3.0),
            glam::Quat::IDENTITY,
        ),
        PreviewMesh::Quad => (
            BuiltinMesh::Quad,
            glam::Vec3::new(0.0, 0.0, 3.0),
            glam::Quat::IDENTITY,
        ),
        PreviewMesh::Plane => (
            BuiltinMesh::Plane,
            glam::Vec3::new(0.0, 3.0, 0.0),
            glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        ),
    };
    let size = if matches!(mesh, PreviewMesh::Cube) {
        0.8
    } else {
        0.5
    };
    scene.camera = Camera {
        position,
        rotation,
        projection: Projection::Orthographic {
            size,
            near: 0.1,
            far: 10.0,
        },
    };
    scene.main_light.shadows = false;
    scene.main_light.direction = glam::Vec3::new(-0.4, -0.6, -0.7).normalize();
    scene.settings.clear_color = glam::Vec4::new(0.0, 0.0, 0.0, 0.0);
    scene.settings.hdr = true;
    scene.settings.msaa = 1;
    scene.materials = vec![MaterialDesc {
        name: "preview".into(),
        shader: ShaderRef::Builtin(PREVIEW_SHADER.into()),
        properties: Default::default(),
        keywords: Vec::new(),
        disabled_keywords: Vec::new(),
        line: 0,
    }];
    scene.objects = vec![ObjectDesc {
        name: "preview".into(),
        mesh: MeshRef::Builtin(builtin),
        position: glam::Vec3::ZERO,
        rotation: glam::Quat::IDENTITY,
        scale: glam::Vec3::ONE,
        material: Some("preview".into()),
        cast_shadows: false,
        receive_shadows: false,
        line: 0,
    }];
    scene
}

const PREVIEW_SHADER: &str = "<graph preview>";

fn render_preview(
    ctx: &GpuContext,
    compiled: penumbra_graph::CompiledGraph,
    mesh: Option<PreviewMesh>,
    size: u32,
    out: &Path,
    kind: OutputKind,
) -> Result<()> {
    let mesh = mesh.unwrap_or(if compiled.preview_3d {
        PreviewMesh::Sphere
    } else {
        PreviewMesh::Quad
    });
    let scene = preview_scene(mesh);
    let options = RenderOptions {
        width: size,
        height: size,
        ..RenderOptions::from_scene(&scene, kind)
    };
    let shader = LoadedShader {
        asset: std::sync::Arc::new(compiled.asset),
        default_keywords: compiled.default_keywords,
    };
    let mut renderer =
        SceneRenderer::with_shaders(ctx, scene, options, &[(PREVIEW_SHADER.to_string(), shader)])?;
    renderer.render(ctx);
    write_image(&renderer.read_output(ctx)?, out)?;
    Ok(())
}
