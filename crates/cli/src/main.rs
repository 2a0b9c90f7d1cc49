//! `penumbra`: render scenes, inspect shader variants, and benchmark frames.

// No panics on input-derived data outside tests (docs/reliability.md, "Panics").
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use penumbra_render::{
    write_image, DebugView, GpuContext, GpuFault, OutputKind, RenderError, RenderOptions, Renderer,
};
use penumbra_scene::Scene;
use penumbra_shader::{ShaderCompiler, VariantKey};

mod cache_cmd;
mod demo;
mod edit_cmd;
mod graph_cmd;
mod preview;
mod sequence;

/// Penumbra: stylized real-time rendering with shader graphs and URP-style shaders, on wgpu.
#[derive(Parser)]
#[command(name = "penumbra", version, about, long_about = None)]
struct Cli {
    /// Compose every shader variant instead of loading it from the disk cache.
    #[arg(long, global = true)]
    no_cache: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (or the built-in demo) to a PNG or EXR file.
    Render(RenderArgs),
    /// Inspect shader assets.
    #[command(subcommand)]
    Shader(ShaderCommand),
    /// Render frames repeatedly and report median and p95 frame times.
    Bench(BenchArgs),
    /// Shader graphs: compile, check, preview.
    #[command(subcommand)]
    Graph(GraphCommands),
    /// The disk cache of composed shader variants.
    #[command(subcommand)]
    Cache(cache_cmd::CacheCommand),
    /// Edit shader graphs in the browser: a local server with live node previews.
    Edit(edit_cmd::EditArgs),
}

#[derive(Subcommand)]
enum GraphCommands {
    #[command(flatten)]
    Compile(graph_cmd::GraphCommand),
    /// Render one node's value (or every node and the main preview) as Shader Graph's preview
    /// windows do: floats grey, vector2 red-green, vector3/4 colour.
    Preview(preview::PreviewArgs),
}

#[derive(Args)]
struct RenderArgs {
    /// The `.scene.toml` file; the built-in demo scene when omitted.
    scene: Option<PathBuf>,
    /// Output file: `.png` (8-bit sRGB) or `.exr` (exact linear float RGBA).
    #[arg(long, default_value = "penumbra.png")]
    out: PathBuf,
    /// Output width in pixels (default: the scene's, 1280).
    #[arg(long)]
    width: Option<u32>,
    /// Output height in pixels (default: the scene's, 720).
    #[arg(long)]
    height: Option<u32>,
    /// MSAA samples, 1 or 4 (default: the scene's).
    #[arg(long)]
    msaa: Option<u32>,
    /// A debug visualisation instead of the lit image.
    #[arg(long, value_enum, default_value = "none")]
    debug_view: DebugViewArg,
    /// Also capture the frame into this folder: events.json, every target as PNG and EXR, and
    /// index.html to browse them (see docs/frame-capture.md).
    #[arg(long)]
    capture: Option<PathBuf>,
    /// With --capture: stop the frame after this event id and write the targets as they stood.
    #[arg(long, requires = "capture")]
    until: Option<usize>,
    /// With --capture: replace a capture folder that is not empty.
    #[arg(long, requires = "capture")]
    force: bool,
    /// Print where the time went: preparing the scene on the CPU, shader composition, driver
    /// shader and pipeline creation, the first frame, readback and writing.
    #[arg(long)]
    stats: bool,
    /// Override the scene's shadow-map depth format (`shadows.depth_format`).
    #[arg(long, value_enum)]
    shadow_depth: Option<ShadowDepthArg>,
    /// Override the scene's cascade blend band (`shadows.blend`: 0 to 1, a fraction of each
    /// cascade; 0, the default, blends nothing, as URP).
    #[arg(long, value_parser = parse_cascade_blend)]
    cascade_blend: Option<f32>,
    /// Render frames FIRST..LAST (both included) of a sequence: frame N at time N / fps with a
    /// delta of 1 / fps, into `--out` with the frame number where its run of `#` is
    /// (`frames/shot_####.png`). Split a range across runs or machines freely: the files are
    /// the same.
    #[arg(long, value_parser = sequence::parse_range, conflicts_with_all = ["frame", "capture"])]
    range: Option<(u32, u32)>,
    /// Render one frame N of a sequence (time N / fps); `#` in `--out` are optional.
    #[arg(long)]
    frame: Option<u32>,
    /// Frames per second of `--range` and `--frame`.
    #[arg(long, default_value_t = 24.0, value_parser = sequence::parse_fps)]
    fps: f32,
    /// Turn the camera this many degrees per second of frame time about +Y through its target.
    #[arg(long, value_parser = sequence::parse_turntable)]
    turntable: Option<f32>,
    /// With --range: skip frames whose file exists (after an interrupted run).
    #[arg(long, requires = "range")]
    resume: bool,
}

/// `--cascade-blend`: a number from 0 to 1, as `shadows.blend` in a scene file.
fn parse_cascade_blend(text: &str) -> std::result::Result<f32, String> {
    match text.parse::<f32>() {
        Ok(value) if (0.0..=1.0).contains(&value) => Ok(value),
        _ => Err(format!(
            "`{text}` is not a blend band: give a fraction of each cascade from 0 to 1 (0 = no blending)"
        )),
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ShadowDepthArg {
    /// 16-bit unsigned normalized (URP's default).
    Depth16,
    /// 32-bit float.
    #[value(name = "depth32float")]
    Depth32Float,
}

impl ShadowDepthArg {
    fn apply(arg: Option<ShadowDepthArg>, scene: &mut penumbra_scene::Scene) {
        use penumbra_scene::ShadowDepthFormat;
        if let Some(arg) = arg {
            scene.shadows.depth_format = match arg {
                ShadowDepthArg::Depth16 => ShadowDepthFormat::Depth16,
                ShadowDepthArg::Depth32Float => ShadowDepthFormat::Depth32Float,
            };
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum DebugViewArg {
    /// Normal rendering.
    None,
    /// Colour each pixel by its shadow cascade.
    Cascades,
    /// Colour each pixel by its light cluster's light count (black 0, blue 1, green 16, red 32+).
    LightClusters,
}

#[derive(Subcommand)]
enum ShaderCommand {
    /// List a shader's variants: one line per variant (pass and sorted keywords), then `N variants`.
    Variants(VariantsArgs),
}

#[derive(Args)]
struct VariantsArgs {
    /// A `.shader.toml` file, a `.graph.json` shader graph, or a built-in shader name (`lit`).
    shader: String,
    /// Only this pass.
    #[arg(long)]
    pass: Option<String>,
    /// Only the variants this scene's materials and pipeline settings use.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Compile each listed variant (naga_oil + naga validation) and report its time.
    #[arg(long)]
    compile: bool,
}

#[derive(Args)]
struct BenchArgs {
    /// The `.scene.toml` file; the built-in demo scene when omitted.
    scene: Option<PathBuf>,
    /// Frames to time.
    #[arg(long, default_value_t = 60)]
    frames: u32,
    /// Untimed frames first.
    #[arg(long, default_value_t = 5)]
    warmup: u32,
    /// Override the scene's shadows: off, or on with this filter.
    #[arg(long, value_enum)]
    shadows: Option<ShadowsArg>,
    /// Override the scene's cascade count (1 to 4).
    #[arg(long)]
    cascades: Option<u32>,
    /// Also measure, over a few extra frames, each pass's GPU time (timestamp queries) and the
    /// forward pass's shaded samples per pixel (occlusion queries).
    #[arg(long)]
    stats: bool,
    /// Override the scene's shadow-map depth format (`shadows.depth_format`).
    #[arg(long, value_enum)]
    shadow_depth: Option<ShadowDepthArg>,
    /// Draw the shadow casters on every frame, even when the shadow map already holds what
    /// they would draw (a still camera over a still scene reuses it by default).
    #[arg(long)]
    no_shadow_reuse: bool,
    /// Override the scene's cascade blend band (`shadows.blend`: 0 to 1, a fraction of each
    /// cascade; 0, the default, blends nothing, as URP).
    #[arg(long, value_parser = parse_cascade_blend)]
    cascade_blend: Option<f32>,
}

#[derive(Clone, Copy, ValueEnum)]
enum ShadowsArg {
    /// The main light casts no shadows.
    Off,
    /// One hardware 2x2 comparison tap.
    Hard,
    /// Soft, 4 taps.
    Low,
    /// Soft, 5x5 tent (9 taps).
    Medium,
    /// Soft, 7x7 tent (16 taps).
    High,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    cache_cmd::apply_flag(cli.no_cache);
    let result = match cli.command {
        Command::Render(args) => render(args),
        Command::Shader(ShaderCommand::Variants(args)) => variants(args),
        Command::Bench(args) => bench(args),
        Command::Graph(GraphCommands::Compile(cmd)) => graph_cmd::run(cmd),
        Command::Graph(GraphCommands::Preview(args)) => preview::run(args),
        Command::Cache(command) => cache_cmd::run(command),
        Command::Edit(args) => edit_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            if let Some(partial) = error.downcast_ref::<graph_cmd::ImportIncomplete>() {
                eprintln!("note: {partial}");
                return ExitCode::from(3);
            }
            eprintln!("error: {error:#}");
            if matches!(
                error.downcast_ref::<RenderError>(),
                Some(RenderError::NoAdapter { .. })
            ) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// The environment variable that makes the GPU fail mid-render, for the tests of GPU failure
/// handling (docs/reliability.md): `lose-device` or `out-of-memory`.
const GPU_FAULT_VAR: &str = "PENUMBRA_TEST_GPU_FAULT";

/// Injects the failure [`GPU_FAULT_VAR`] asks for, if any.
fn inject_gpu_fault(ctx: &GpuContext) {
    match std::env::var(GPU_FAULT_VAR).as_deref() {
        Ok("lose-device") => ctx.inject_fault(GpuFault::LoseDevice),
        Ok("out-of-memory") => ctx.inject_fault(GpuFault::OutOfMemory),
        _ => {}
    }
}

fn load_scene(path: Option<&Path>) -> Result<Scene> {
    match path {
        Some(path) => Ok(Scene::load(path)?),
        None => demo::load(),
    }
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
            "{}: the output must end in .png (8-bit sRGB) or .exr (linear float RGBA)",
            path.display()
        ),
    }
}

fn render(args: RenderArgs) -> Result<()> {
    let start = Instant::now();
    let kind = output_kind(&args.out)?;
    let sequence = sequence::Sequence::new(args.range, args.frame, args.fps, &args.out)?;
    let mut scene = load_scene(args.scene.as_deref())?;
    if args.turntable.is_some() && scene.camera.target.is_none() {
        bail!(
            "--turntable orbits the camera's target, but this scene's camera is set by `rotation`; \
             give the camera a `target` instead"
        );
    }
    ShadowDepthArg::apply(args.shadow_depth, &mut scene);
    if let Some(blend) = args.cascade_blend {
        scene.shadows.blend = blend;
    }
    let mut options = RenderOptions::from_scene(&scene, kind);
    options.width = args.width.unwrap_or(options.width);
    options.height = args.height.unwrap_or(options.height);
    options.msaa = args.msaa.unwrap_or(options.msaa);
    options.debug_view = match args.debug_view {
        DebugViewArg::None => DebugView::None,
        DebugViewArg::Cascades => DebugView::Cascades,
        DebugViewArg::LightClusters => DebugView::LightClusters,
    };
    let prepared = penumbra_assets::prepare(scene)?;
    let prepared_at = Instant::now();
    let mut renderer = Renderer::new(GpuContext::new()?);
    let device_at = Instant::now();
    let mut res = renderer.prepare(prepared, options)?;
    for warning in res.warnings() {
        eprintln!("warning: {warning}");
    }
    let resources_at = Instant::now();
    let still_camera = res.prepared.scene.camera;
    let set_frame =
        |res: &mut penumbra_render::SceneResources, sequence: &sequence::Sequence, n: u32| {
            let time = sequence.time(n);
            res.set_frame_time(time, 1.0 / sequence.fps);
            if let Some(degrees_per_second) = args.turntable {
                if let Some(camera) = still_camera.orbited_about_target(degrees_per_second * time) {
                    res.prepared.scene.camera = camera;
                }
            }
        };
    if let Some(sequence) = &sequence {
        if args.range.is_some() {
            return render_sequence(
                &mut renderer,
                &mut res,
                sequence,
                args.resume,
                set_frame,
                start,
            );
        }
        set_frame(&mut res, sequence, sequence.frames[0]);
    }
    let out = match &sequence {
        Some(sequence) => sequence.path(sequence.frames[0]),
        None => args.out.clone(),
    };
    if let Some(dir) = &args.capture {
        let capture = penumbra_render::CaptureOptions {
            dir: dir.clone(),
            until: args.until,
            force: args.force,
        };
        let summary = penumbra_render::capture_frame(&mut renderer, &mut res, &capture)?;
        println!(
            "captured {}: {} passes, {} draws, {} triangles, {} pipelines, {} of {} declared variants in use ({} events in the frame)",
            dir.display(),
            summary.passes,
            summary.draws,
            summary.triangles,
            summary.pipelines,
            summary.variants_used,
            summary.variants_declared,
            summary.events
        );
    }
    let frame_start = Instant::now();
    renderer.render(&mut res);
    inject_gpu_fault(&renderer.ctx);
    renderer.ctx.wait_idle()?;
    let frame_at = Instant::now();
    let image = renderer.read_output(&res)?;
    write_image(&image, &out)?;
    println!("wrote {}", out.display());
    println!("adapter: {}", renderer.ctx.adapter_description());
    println!("time: {:.1} ms", start.elapsed().as_secs_f64() * 1000.0);
    if args.stats {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1000.0;
        let counters = renderer.counters();
        println!(
            "prepare (CPU: scene, graphs, meshes, images): {:.1} ms",
            ms(prepared_at - start)
        );
        println!("device: {:.1} ms", ms(device_at - prepared_at));
        println!(
            "GPU resources: {:.1} ms, of which shader composition {:.1} ms ({} variants) and driver shader + pipeline creation {:.1} ms ({} pipelines)",
            ms(resources_at - device_at),
            ms(renderer.pipelines.compose_time),
            counters.variants_composed,
            ms(renderer.pipelines.driver_time),
            counters.pipelines_created
        );
        println!(
            "first frame (encode + GPU): {:.1} ms",
            ms(frame_at - frame_start)
        );
        println!("readback + write: {:.1} ms", ms(frame_at.elapsed()));
        match &renderer.pipelines.driver {
            Some(driver) => println!(
                "driver pipeline cache: {} bytes loaded, {} bytes now ({})",
                driver.loaded_bytes,
                driver.data().map_or(0, |d| d.len()),
                driver.path.display()
            ),
            None => println!(
                "driver pipeline cache: none ({})",
                if renderer.ctx.pipeline_cache {
                    "the variant cache is off, or wgpu has no cache key for this adapter"
                } else {
                    "the adapter does not offer wgpu's PIPELINE_CACHE feature"
                }
            ),
        }
    }
    Ok(())
}

/// Renders every frame of a `--range` with one prepared scene, each file written atomically.
fn render_sequence(
    renderer: &mut Renderer,
    res: &mut penumbra_render::SceneResources,
    sequence: &sequence::Sequence,
    resume: bool,
    set_frame: impl Fn(&mut penumbra_render::SceneResources, &sequence::Sequence, u32),
    start: Instant,
) -> Result<()> {
    // A sequence's folder is made for it (a single render's must exist): frames usually go
    // to a folder of their own.
    if let Some(dir) = sequence
        .path(0)
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
    {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let (mut written, mut skipped) = (0, 0);
    for &n in &sequence.frames {
        let path = sequence.path(n);
        if resume && path.exists() {
            skipped += 1;
            continue;
        }
        set_frame(res, sequence, n);
        renderer.render(res);
        inject_gpu_fault(&renderer.ctx);
        renderer.ctx.wait_idle()?;
        let image = renderer.read_output(res)?;
        write_image(&image, &path)?;
        println!("wrote {}", path.display());
        written += 1;
    }
    let (first, last) = (
        sequence.frames.first().copied().unwrap_or(0),
        sequence.frames.last().copied().unwrap_or(0),
    );
    println!(
        "frames {first}..{last} at {} fps: {written} written, {skipped} skipped (they existed)",
        sequence.fps
    );
    println!("adapter: {}", renderer.ctx.adapter_description());
    println!("time: {:.1} ms", start.elapsed().as_secs_f64() * 1000.0);
    Ok(())
}

fn variants(args: VariantsArgs) -> Result<()> {
    let loaded = penumbra_assets::load_shader(&penumbra_assets::shader_reference(&args.shader))?;
    let asset = &*loaded.asset;
    if let Some(pass) = &args.pass {
        if !asset.passes.iter().any(|p| &p.name == pass) {
            let names: Vec<&str> = asset.passes.iter().map(|p| p.name.as_str()).collect();
            bail!(
                "shader `{}` has no pass `{pass}`; its passes are: {}",
                asset.name,
                names.join(", ")
            );
        }
    }
    let scene = args
        .scene
        .as_deref()
        .map(penumbra_assets::load)
        .transpose()?;
    let mut listed: Vec<(usize, VariantKey)> = Vec::new();
    for (index, pass) in asset.passes.iter().enumerate() {
        if args.pass.as_ref().is_some_and(|p| p != &pass.name) {
            continue;
        }
        match &scene {
            None => listed.extend(pass.declared_variants().into_iter().map(|v| (index, v))),
            Some(scene) => {
                let used = penumbra_assets::used_variants(scene, asset, index);
                listed.extend(used.into_iter().map(|v| (index, v)));
            }
        }
    }
    // With --compile: the compiler and its progress bar.
    let mut compiler = if args.compile {
        Some((
            ShaderCompiler::new()?,
            indicatif::ProgressBar::new(listed.len() as u64),
        ))
    } else {
        None
    };
    let mut failures = 0;
    for (index, key) in &listed {
        let pass = &asset.passes[*index];
        match compiler.as_mut() {
            None => println!("{} {}", pass.name, key),
            Some((compiler, progress)) => {
                let start = Instant::now();
                let result = compiler.compile(asset, pass, key, &[]);
                let ms = start.elapsed().as_secs_f64() * 1000.0;
                match result {
                    Ok(_) => progress.println(format!("{} {}  ({ms:.1} ms)", pass.name, key)),
                    Err(e) => {
                        failures += 1;
                        progress.println(format!("{} {}  FAILED: {e}", pass.name, key));
                    }
                }
                progress.inc(1);
            }
        }
    }
    if let Some((_, p)) = compiler {
        p.finish_and_clear();
    }
    println!("{} variants", listed.len());
    if failures > 0 {
        bail!("{failures} of {} variants failed to compile", listed.len());
    }
    Ok(())
}

fn bench(args: BenchArgs) -> Result<()> {
    use penumbra_scene::ShadowFilter;
    let mut scene = load_scene(args.scene.as_deref())?;
    ShadowDepthArg::apply(args.shadow_depth, &mut scene);
    if let Some(blend) = args.cascade_blend {
        scene.shadows.blend = blend;
    }
    if let Some(shadows) = args.shadows {
        scene.main_light.shadows = !matches!(shadows, ShadowsArg::Off);
        scene.shadows.filter = match shadows {
            ShadowsArg::Off | ShadowsArg::Hard => ShadowFilter::Hard,
            ShadowsArg::Low => ShadowFilter::Low,
            ShadowsArg::Medium => ShadowFilter::Medium,
            ShadowsArg::High => ShadowFilter::High,
        };
    }
    if let Some(cascades) = args.cascades {
        if !(1..=4).contains(&cascades) {
            bail!("--cascades must be 1 to 4, not {cascades}");
        }
        scene.shadows.cascade_count = cascades;
        // Keep the scene's far bounds where they fit, else URP's defaults for the count.
        if scene.shadows.splits.len() + 1 != cascades as usize {
            scene.shadows.splits = penumbra_scene::ShadowSettings::default_splits(cascades);
        }
    }
    let mut options = RenderOptions::from_scene(&scene, OutputKind::Png);
    options.reuse_shadow_maps = !args.no_shadow_reuse;
    let prepared = penumbra_assets::prepare(scene)?;
    let mut renderer = Renderer::new(GpuContext::new()?);
    let mut res = renderer
        .prepare(prepared, options)
        .context("preparing the scene")?;
    let ctx = renderer.ctx.clone();
    // Frames follow each other in real time, so the Time node's DeltaTime is the real delta.
    let clock = Instant::now();
    let frame = |renderer: &mut Renderer, res: &mut penumbra_render::SceneResources| {
        res.set_time(clock.elapsed().as_secs_f32());
        renderer.render(res);
        ctx.wait_idle()
    };
    for _ in 0..args.warmup {
        frame(&mut renderer, &mut res)?;
    }
    let progress = indicatif::ProgressBar::new(args.frames as u64);
    let mut times = Vec::with_capacity(args.frames as usize);
    for _ in 0..args.frames.max(1) {
        let start = Instant::now();
        frame(&mut renderer, &mut res)?;
        times.push(start.elapsed().as_secs_f64() * 1000.0);
        progress.inc(1);
    }
    progress.finish_and_clear();
    times.sort_by(f64::total_cmp);
    let percentile = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    let shadows = &res.scene().shadows;
    println!("adapter: {}", ctx.adapter_description());
    println!(
        "frames: {} at {}x{}, msaa {}, shadows {}",
        times.len(),
        options.width,
        options.height,
        options.msaa,
        if res.scene().main_light.shadows {
            format!(
                "{:?} x{} cascades at {}",
                shadows.filter, shadows.cascade_count, shadows.resolution
            )
            .to_lowercase()
        } else {
            "off".into()
        }
    );
    if res.scene().main_light.shadows {
        println!(
            "shadow map: {:?}, casters drawn on {} of {} frames (the rest reused the map{})",
            penumbra_render::shadow_depth_format(res.scene()),
            args.warmup as u64 + times.len() as u64 - res.shadow_frames_reused(),
            args.warmup as usize + times.len(),
            if args.no_shadow_reuse {
                "; --no-shadow-reuse"
            } else {
                ": nothing moved"
            }
        );
    }
    println!("median: {:.2} ms", percentile(0.5));
    println!("p95: {:.2} ms", percentile(0.95));
    if args.stats {
        let mut runs = Vec::new();
        for _ in 0..7 {
            runs.push(renderer.render_with_stats(&mut res)?);
        }
        let median = |f: &dyn Fn(&penumbra_render::FrameStats) -> f64| {
            let mut v: Vec<f64> = runs.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        if runs[0].pass_ms.is_empty() {
            println!("pass times: unavailable (the adapter has no timestamp queries)");
        } else {
            for (i, (pass, _)) in runs[0].pass_ms.iter().enumerate() {
                println!(
                    "gpu {}: {:.2} ms",
                    res.pass_label(*pass),
                    median(&|s| s.pass_ms[i].1)
                );
            }
            let shadow = median(&|s| s.shadow_ms());
            let total = median(&|s| s.total_ms());
            println!(
                "shadow passes: {shadow:.2} ms of {total:.2} ms GPU ({:.0}%)",
                100.0 * shadow / total.max(1e-9)
            );
        }
        println!(
            "shaded samples per pixel (forward): {:.3}",
            runs[0].samples_per_pixel()
        );
    }
    Ok(())
}
