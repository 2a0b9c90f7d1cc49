//! Frame capture, after Unity's Frame Debugger: every pass and draw of one frame in order, with
//! each draw's shader, pass, variant keywords, render state and bindings, every render target
//! after each pass as images (PNG to look at, EXR with the exact values), and an offline page to
//! browse it all.
//!
//! The capture records the frame pass by pass, reading the targets back after each, so it is
//! much slower than a normal frame; it changes nothing about what is drawn.

use std::path::{Path, PathBuf};
use std::time::Instant;

use penumbra_shader::{BlendMode, ColorMask, CullMode, DepthTest, LightMode, RenderState};
use serde_json::{json, Value};

use crate::device::GpuContext;
use crate::error::RenderError;
use crate::output::{read_texture_layer, FLOAT_FORMAT, HDR_FORMAT};
use crate::passes::{FramePass, PassRecording};
use crate::renderer::{Renderer, DEPTH_FORMAT, DEPTH_STENCIL_FORMAT};
use crate::resources::SceneResources;
use crate::texture::{linear_to_srgb, srgb_to_linear};

/// What to capture and where.
#[derive(Debug, Clone)]
pub struct CaptureOptions {
    /// The output folder; must be empty or absent unless `force`.
    pub dir: PathBuf,
    /// Stop the frame after this event (0-based id in `events.json`).
    pub until: Option<usize>,
    /// Replace a non-empty folder.
    pub force: bool,
}

/// What a capture contained.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureSummary {
    /// Passes recorded.
    pub passes: usize,
    /// Draws recorded.
    pub draws: usize,
    /// Triangles drawn.
    pub triangles: u64,
    /// Distinct pipelines used.
    pub pipelines: usize,
    /// Distinct shader variants used.
    pub variants_used: usize,
    /// Variants the used shaders' passes declare.
    pub variants_declared: usize,
    /// Events in the whole frame (passes and draws).
    pub events: usize,
}

/// One event of the frame: a pass begins, or a draw within it.
#[derive(Debug, Clone, Copy)]
enum Event {
    Pass(usize),
    Draw {
        pass: usize,
        draw: u32,
    },
    /// A Full Screen Pass's triangle (no scene draw).
    ScreenDraw {
        pass: usize,
    },
}

fn light_mode_of(pass: FramePass) -> &'static str {
    match pass {
        FramePass::ShadowCascade(_) | FramePass::AdditionalShadow(_) => {
            LightMode::ShadowCaster.as_str()
        }
        FramePass::Forward | FramePass::Transparent => LightMode::ForwardLit.as_str(),
        FramePass::DepthNormals => LightMode::DepthNormals.as_str(),
        FramePass::CopyDepth => "CopyDepth",
        FramePass::CopyColor => "CopyColor",
        FramePass::Tonemap => "Tonemap",
        FramePass::RenderObjects(_) => "RenderObjects",
        FramePass::Bloom => "Bloom",
        FramePass::Skybox => "Skybox",
        FramePass::FullScreen(_) => LightMode::FullScreen.as_str(),
        FramePass::Ssao(_) => "ScreenSpaceAmbientOcclusion",
    }
}

fn group_of(pass: FramePass) -> &'static str {
    match pass {
        FramePass::ShadowCascade(_) => "shadow passes",
        FramePass::AdditionalShadow(_) => "additional light shadows",
        FramePass::Forward | FramePass::Transparent => "forward rendering pass",
        FramePass::DepthNormals => "prepasses",
        FramePass::CopyDepth | FramePass::CopyColor => "forward rendering pass",
        FramePass::Tonemap => "tonemap",
        FramePass::RenderObjects(_) | FramePass::FullScreen(_) => "render features",
        FramePass::Bloom => "post-processing",
        FramePass::Skybox => "forward rendering pass",
        FramePass::Ssao(_) => "render features",
    }
}

fn render_state_json(state: &RenderState) -> Value {
    let mask = |m: ColorMask| {
        if m.is_none() {
            "0".to_string()
        } else {
            [(m.r, 'R'), (m.g, 'G'), (m.b, 'B'), (m.a, 'A')]
                .iter()
                .filter(|(on, _)| *on)
                .map(|(_, c)| *c)
                .collect()
        }
    };
    json!({
        "cull": match state.cull { CullMode::Back => "back", CullMode::Front => "front", CullMode::Off => "off" },
        "depth_write": state.depth_write,
        "depth_test": match state.depth_test {
            DepthTest::LessEqual => "less_equal", DepthTest::Less => "less", DepthTest::Equal => "equal",
            DepthTest::Always => "always", DepthTest::GreaterEqual => "greater_equal", DepthTest::Greater => "greater",
        },
        "depth_compare_reversed_z": format!("{:?}", crate::pipeline::reversed_z_compare(state.depth_test)),
        "color_mask": mask(state.color_mask),
        "blend": match state.blend {
            BlendMode::Off => "off", BlendMode::Alpha => "alpha", BlendMode::Premultiplied => "premultiplied",
            BlendMode::Additive => "additive", BlendMode::AlphaAdditive => "alpha_additive", BlendMode::Multiply => "multiply",
        },
    })
}

fn srgb_encode(linear: f32) -> u8 {
    (linear_to_srgb(linear.clamp(0.0, 1.0)) * 255.0).round() as u8
}

fn srgb_decode(encoded: u8) -> f32 {
    srgb_to_linear(encoded as f32 / 255.0)
}

/// IEEE half to f32 (for reading `Rgba16Float` targets).
fn f16_to_f32(bits: u16) -> f32 {
    let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exponent = ((bits >> 10) & 0x1f) as i32;
    let mantissa = (bits & 0x3ff) as f32;
    match exponent {
        0 => sign * mantissa * 2f32.powi(-24),
        31 => {
            if mantissa == 0.0 {
                sign * f32::INFINITY
            } else {
                f32::NAN
            }
        }
        e => sign * (1.0 + mantissa / 1024.0) * 2f32.powi(e - 15),
    }
}

/// A read-back target as linear float RGBA.
struct TargetImage {
    width: u32,
    height: u32,
    rgba: Vec<f32>,
    is_depth: bool,
}

fn read_target(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    layer: u32,
) -> Result<TargetImage, RenderError> {
    let (width, height) = (texture.width(), texture.height());
    let format = texture.format();
    let bytes_per_pixel = match format {
        DEPTH_FORMAT | DEPTH_STENCIL_FORMAT => 4,
        wgpu::TextureFormat::Depth16Unorm => 2,
        _ => format.block_copy_size(None).unwrap_or(4),
    };
    let data = read_texture_layer(ctx, texture, layer, bytes_per_pixel)?;
    let rgba: Vec<f32> = match format {
        DEPTH_FORMAT | DEPTH_STENCIL_FORMAT | wgpu::TextureFormat::R32Float => {
            bytemuck::cast_slice::<u8, f32>(&data)
                .iter()
                .flat_map(|&d| [d, d, d, 1.0])
                .collect()
        }
        wgpu::TextureFormat::Depth16Unorm => bytemuck::cast_slice::<u8, u16>(&data)
            .iter()
            .flat_map(|&d| {
                let depth = d as f32 / 65535.0;
                [depth, depth, depth, 1.0]
            })
            .collect(),
        FLOAT_FORMAT => bytemuck::cast_slice::<u8, f32>(&data).to_vec(),
        HDR_FORMAT => bytemuck::cast_slice::<u8, u16>(&data)
            .iter()
            .map(|&h| f16_to_f32(h))
            .collect(),
        _ => data
            .chunks(4)
            .flat_map(|p| {
                [
                    srgb_decode(p[0]),
                    srgb_decode(p[1]),
                    srgb_decode(p[2]),
                    p[3] as f32 / 255.0,
                ]
            })
            .collect(),
    };
    Ok(TargetImage {
        width,
        height,
        rgba,
        is_depth: matches!(
            format,
            DEPTH_FORMAT
                | DEPTH_STENCIL_FORMAT
                | wgpu::TextureFormat::Depth16Unorm
                | wgpu::TextureFormat::R32Float
        ),
    })
}

/// Writes a target as PNG (colour: sRGB-encoded, clamped; depth: normalized greyscale, nearest
/// white, with reversed Z the far/cleared value 0 black) and EXR (exact values). Returns the
/// file names and, for depth, the range the PNG maps to black..white.
fn write_target(image: &TargetImage, dir: &Path, stem: &str) -> Result<Value, RenderError> {
    let png_name = format!("images/{stem}.png");
    let exr_name = format!("images/{stem}.exr");
    let fail = |e: image::ImageError, name: &str| RenderError::Output {
        path: dir.join(name).display().to_string(),
        message: e.to_string(),
    };
    let mismatch = |name: &str| RenderError::Output {
        path: dir.join(name).display().to_string(),
        message: "the image's pixels do not match its size".into(),
    };
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    let bytes: Vec<u8> = if image.is_depth {
        // Reversed Z: larger is nearer. Normalize over the written depths so the image shows
        // shape rather than a near-black field; cleared pixels (0, the far plane) stay black.
        for p in image.rgba.chunks(4) {
            if p[0] > 0.0 {
                lo = lo.min(p[0]);
                hi = hi.max(p[0]);
            }
        }
        if !lo.is_finite() {
            lo = 0.0;
            hi = 0.0;
        }
        image
            .rgba
            .chunks(4)
            .flat_map(|p| {
                let v = if p[0] <= 0.0 {
                    0.0
                } else if hi > lo {
                    0.1 + 0.9 * (p[0] - lo) / (hi - lo)
                } else {
                    1.0
                };
                let g = (v * 255.0).round() as u8;
                [g, g, g, 255]
            })
            .collect()
    } else {
        image
            .rgba
            .chunks(4)
            .flat_map(|p| {
                [
                    srgb_encode(p[0]),
                    srgb_encode(p[1]),
                    srgb_encode(p[2]),
                    (p[3].clamp(0.0, 1.0) * 255.0).round() as u8,
                ]
            })
            .collect()
    };
    image::RgbaImage::from_raw(image.width, image.height, bytes)
        .ok_or_else(|| mismatch(&png_name))?
        .save_with_format(dir.join(&png_name), image::ImageFormat::Png)
        .map_err(|e| fail(e, &png_name))?;
    image::Rgba32FImage::from_raw(image.width, image.height, image.rgba.clone())
        .ok_or_else(|| mismatch(&exr_name))?
        .save_with_format(dir.join(&exr_name), image::ImageFormat::OpenExr)
        .map_err(|e| fail(e, &exr_name))?;
    let mut out = json!({ "png": png_name, "exr": exr_name });
    if image.is_depth {
        out["png_depth_range"] = json!([lo, hi]);
        out["png_mapping"] = json!(
            "reversed-Z depth: nearest written depth white, farthest 10% grey, cleared (far) black"
        );
    }
    Ok(out)
}

/// Loads sample 0 of a multisampled depth texture into an `R32Float` texture (a multisampled
/// texture cannot be copied to a buffer).
fn resolve_depth_sample0(ctx: &GpuContext, depth: &wgpu::Texture) -> wgpu::Texture {
    const WGSL: &str = r#"
@group(0) @binding(0) var depth: texture_depth_multisampled_2d;
@vertex fn vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}
@fragment fn fragment(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(textureLoad(depth, vec2<i32>(p.xy), 0), 0.0, 0.0, 1.0);
}
"#;
    let device = &ctx.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("depth sample 0"),
        source: wgpu::ShaderSource::Wgsl(WGSL.into()),
    });
    let pipeline = crate::fullscreen::pipeline(
        device,
        "depth sample 0",
        &module,
        "fragment",
        None,
        wgpu::TextureFormat::R32Float,
        &[],
    );
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("depth sample 0"),
        size: depth.size(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::R32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let depth_view = depth.create_view(&wgpu::TextureViewDescriptor {
        aspect: wgpu::TextureAspect::DepthOnly,
        ..Default::default()
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("depth sample 0"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(&depth_view),
        }],
    });
    let view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("depth sample 0"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
    ctx.queue.submit([encoder.finish()]);
    target
}

/// Captures one frame of `renderer` into `options.dir`: `events.json`, `images/`, `index.html`.
/// The folder is written beside the destination and moved into place at the end, so a failure
/// leaves no partial capture.
pub fn capture_frame(
    renderer: &mut Renderer,
    res: &mut SceneResources,
    options: &CaptureOptions,
) -> Result<CaptureSummary, RenderError> {
    let dir = &options.dir;
    let out_err = |message: String| RenderError::Output {
        path: dir.display().to_string(),
        message,
    };
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| out_err(e.to_string()))?
            .next()
            .is_some();
        if non_empty && !options.force {
            return Err(out_err("the capture folder exists and is not empty; choose a new folder or pass --force to replace it".into()));
        }
    }

    // Events in order: each pass, then its draws.
    res.prepare_frame(&renderer.ctx.queue);
    let passes: Vec<FramePass> = res.frame_passes().to_vec();
    let mut events = Vec::new();
    for (p, &pass) in passes.iter().enumerate() {
        events.push(Event::Pass(p));
        for &d in res.pass_list(pass) {
            events.push(Event::Draw { pass: p, draw: d });
        }
        if let FramePass::FullScreen(_) = pass {
            events.push(Event::ScreenDraw { pass: p });
        }
    }
    if let Some(until) = options.until {
        if until >= events.len() {
            return Err(RenderError::Invalid(format!(
                "--until {until} is beyond the frame: it has {} events, numbered 0 to {}",
                events.len(),
                events.len() - 1
            )));
        }
    }
    let last_event = options.until.unwrap_or(events.len() - 1);

    let file_name = dir
        .file_name()
        .and_then(|f| f.to_str())
        .unwrap_or("capture");
    let staging = dir.with_file_name(format!(".{file_name}.partial"));
    let _ = std::fs::remove_dir_all(&staging);
    std::fs::create_dir_all(staging.join("images"))
        .map_err(|e| out_err(format!("cannot create it: {e}")))?;
    let result = record(renderer, res, &passes, &events, last_event, &staging);
    let (events_json, summary) = match result {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            return Err(e);
        }
    };
    let write = |name: &str, text: &str| {
        std::fs::write(staging.join(name), text).map_err(|e| out_err(format!("{name}: {e}")))
    };
    let text = format!("{events_json:#}");
    write("events.json", &text)?;
    write("index.html", &crate::capture_page::page(&text))?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| out_err(format!("cannot replace it: {e}")))?;
    }
    std::fs::rename(&staging, dir)
        .map_err(|e| out_err(format!("cannot move the capture into place: {e}")))?;
    Ok(summary)
}

fn record(
    renderer: &Renderer,
    res: &SceneResources,
    passes: &[FramePass],
    events: &[Event],
    last_event: usize,
    dir: &Path,
) -> Result<(Value, CaptureSummary), RenderError> {
    let ctx = &renderer.ctx;
    let timestamps = ctx.timestamps.then(|| {
        ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("capture timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        })
    });
    let timestamp_buffers = timestamps.as_ref().map(|_| {
        let make = |usage| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("capture timestamps"),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        (
            make(wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
            make(wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ),
        )
    });
    let scene = res.scene();
    let mut pass_values = Vec::new();
    let mut draws_recorded = 0;
    let mut triangles = 0u64;
    let mut pipelines_used = std::collections::BTreeSet::new();
    let mut variants_used = std::collections::BTreeSet::new();
    let mut shaders_used = std::collections::BTreeSet::new();

    for (p, &pass) in passes.iter().enumerate() {
        let pass_event = events
            .iter()
            .position(|e| matches!(e, Event::Pass(q) if *q == p))
            .ok_or_else(|| RenderError::Invalid(format!("frame pass {p} has no capture event")))?;
        let executed = pass_event <= last_event;
        let pass_draws: Vec<(usize, u32)> = events
            .iter()
            .enumerate()
            .filter_map(|(id, e)| match e {
                Event::Draw { pass: q, draw } if *q == p => Some((id, *draw)),
                _ => None,
            })
            .collect();
        let screen_draw = events
            .iter()
            .position(|e| matches!(e, Event::ScreenDraw { pass: q } if *q == p));
        let draws_to_record = pass_draws
            .iter()
            .filter(|(id, _)| *id <= last_event)
            .count()
            + screen_draw.filter(|id| *id <= last_event).map_or(0, |_| 1);

        let mut time_ms = Value::Null;
        let mut timing = "not recorded";
        let mut target_values = Vec::new();
        if executed {
            let mut encoder = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some(pass.label()),
                });
            let recording = PassRecording {
                draw_limit: Some(draws_to_record),
                timestamps: timestamps.as_ref().map(|q| (q, 0)),
                labels: true,
                standalone: true,
                ..Default::default()
            };
            let start = Instant::now();
            renderer.encode_pass(res, &mut encoder, pass, &recording);
            let encode_ms = start.elapsed().as_secs_f64() * 1000.0;
            if let (Some(q), Some((resolve, _))) = (&timestamps, &timestamp_buffers) {
                encoder.resolve_query_set(q, 0..2, resolve, 0);
            }
            if let Some((resolve, readback)) = &timestamp_buffers {
                encoder.copy_buffer_to_buffer(resolve, 0, readback, 0, 16);
            }
            ctx.queue.submit([encoder.finish()]);
            ctx.wait_idle()?;
            if let Some((_, readback)) = &timestamp_buffers {
                let slice = readback.slice(..);
                slice.map_async(wgpu::MapMode::Read, |_| {});
                ctx.wait_idle()?;
                let data = slice
                    .get_mapped_range()
                    .map_err(|e| RenderError::Device(format!("reading timestamps failed: {e}")))?;
                let ticks: &[u64] = bytemuck::cast_slice(&data);
                time_ms = json!(
                    ticks[1].saturating_sub(ticks[0]) as f64
                        * ctx.queue.get_timestamp_period() as f64
                        / 1e6
                );
                drop(data);
                readback.unmap();
                timing = "gpu timestamps";
            } else {
                time_ms = json!(encode_ms);
                timing = "encode time (the adapter has no timestamp queries)";
            }

            // The pass's targets as they stand now.
            let mut targets: Vec<(String, wgpu::Texture, u32, Value)> = match pass {
                FramePass::ShadowCascade(i) => vec![(
                    format!("shadow map, cascade {i}"),
                    res.shadow_map()
                        .ok_or_else(|| {
                            RenderError::Invalid("a shadow pass without a shadow map".into())
                        })?
                        .clone(),
                    i,
                    json!({ "depth": 0.0 }),
                )],
                FramePass::AdditionalShadow(_) => vec![(
                    "additional light shadow atlas".to_string(),
                    res.shadow_atlas()
                        .ok_or_else(|| {
                            RenderError::Invalid("a light shadow pass without an atlas".into())
                        })?
                        .clone(),
                    0,
                    json!({ "depth": 0.0 }),
                )],
                FramePass::Forward
                | FramePass::Transparent
                | FramePass::RenderObjects(_)
                | FramePass::FullScreen(_)
                | FramePass::Skybox => {
                    let c = scene.settings.clear_color;
                    let depth = if res.options.msaa > 1 {
                        resolve_depth_sample0(ctx, &res.targets.depth_texture)
                    } else {
                        res.targets.depth_texture.clone()
                    };
                    vec![
                        (
                            "scene colour".to_string(),
                            res.targets.scene_color.clone(),
                            0,
                            json!({ "color": [c.x, c.y, c.z, c.w] }),
                        ),
                        (
                            "camera depth".to_string(),
                            depth,
                            0,
                            json!({ "depth": 0.0 }),
                        ),
                    ]
                }
                FramePass::CopyDepth | FramePass::CopyColor => {
                    let textures = res.camera_textures.as_ref().ok_or_else(|| {
                        RenderError::Invalid("a camera texture copy without its textures".into())
                    })?;
                    let copy = if pass == FramePass::CopyDepth {
                        textures
                            .depth
                            .as_ref()
                            .map(|d| ("camera depth texture", &d.0))
                    } else {
                        textures
                            .opaque
                            .as_ref()
                            .map(|o| ("camera opaque texture", &o.0))
                    };
                    copy.map(|(name, texture)| {
                        (
                            name.to_string(),
                            texture.clone(),
                            0,
                            json!({ "color": [0.0, 0.0, 0.0, 1.0] }),
                        )
                    })
                    .into_iter()
                    .collect()
                }
                FramePass::DepthNormals => {
                    let targets = res
                        .camera_textures
                        .as_ref()
                        .and_then(|c| c.depth_normals.as_ref())
                        .ok_or_else(|| {
                            RenderError::Invalid("a DepthNormals pass without its targets".into())
                        })?;
                    vec![
                        (
                            "camera normals texture".to_string(),
                            targets.normals.clone(),
                            0,
                            json!({ "color": [0.0, 0.0, 0.0, 0.0] }),
                        ),
                        (
                            "depth normals depth".to_string(),
                            targets.depth.clone(),
                            0,
                            json!({ "depth": 0.0 }),
                        ),
                    ]
                }
                FramePass::Ssao(stage) => {
                    let ssao = res.ssao.as_ref().ok_or_else(|| {
                        RenderError::Invalid("an SSAO pass without its textures".into())
                    })?;
                    ssao.pass_target(stage)
                        .map(|(name, t)| {
                            (
                                name.to_string(),
                                t.clone(),
                                0,
                                json!({ "color": [0.0, 0.0, 0.0, 1.0] }),
                            )
                        })
                        .into_iter()
                        .collect()
                }
                FramePass::Bloom => vec![(
                    "scene colour".to_string(),
                    res.targets.scene_color.clone(),
                    0,
                    json!({ "color": [0.0, 0.0, 0.0, 1.0] }),
                )],
                FramePass::Tonemap => vec![(
                    "tonemapped output".to_string(),
                    res.targets.output.clone(),
                    0,
                    json!({ "color": [0.0, 0.0, 0.0, 1.0] }),
                )],
            };
            if let FramePass::FullScreen(i) = pass {
                let reads_blit = res
                    .full_screen
                    .get(i as usize)
                    .is_some_and(|f| f.reads_blit);
                if let (true, Some(blit)) = (reads_blit, res.blit.as_ref()) {
                    targets.push((
                        "blit texture".to_string(),
                        blit.texture.clone(),
                        0,
                        json!({ "color": [0.0, 0.0, 0.0, 1.0] }),
                    ));
                }
            }
            for (name, texture, layer, clear) in targets {
                let image = read_target(ctx, &texture, layer)?;
                let stem = format!(
                    "pass{p:02}_{}",
                    name.replace([' ', ','], "_").replace("__", "_")
                );
                let mut files = write_target(&image, dir, &stem)?;
                let mut value = json!({
                    "name": name,
                    "format": format!("{:?}", if name == "camera depth" { res.targets.depth_format } else { texture.format() }),
                    "size": [image.width, image.height],
                    "clear": clear,
                });
                if name == "camera depth" && res.options.msaa > 1 {
                    value["note"] = json!(format!(
                        "sample 0 of the {}x multisampled depth",
                        res.options.msaa
                    ));
                }
                if name == "scene colour" && res.options.msaa > 1 {
                    value["note"] = json!(format!(
                        "the resolved colour of the {}x multisampled target",
                        res.options.msaa
                    ));
                }
                value["images"] = files.take();
                target_values.push(value);
            }
        }

        let mut draw_values = Vec::new();
        for &(id, d) in &pass_draws {
            let draw = &res.draws[d as usize];
            let Some(((pass_index, pipeline), material_index)) = res.draw_in_pass(pass, d) else {
                continue;
            };
            let gpu = &res.materials[material_index];
            let material = &res.prepared.materials[material_index].material;
            let shader = &renderer.shaders[gpu.shader].asset;
            let shader_pass = &shader.passes[pass_index];
            let key = &renderer.pipelines.keys[pipeline];
            let mesh = &res.meshes[draw.mesh];
            let draw_executed = id <= last_event;
            if draw_executed {
                draws_recorded += 1;
                triangles += mesh.index_count as u64 / 3;
                pipelines_used.insert(pipeline);
                variants_used.insert((gpu.shader, pass_index, key.variant.clone()));
                shaders_used.insert(gpu.shader);
            }
            draw_values.push(json!({
                "id": id,
                "kind": "draw",
                "executed": draw_executed,
                "object": draw.name,
                "mesh": { "name": mesh.name, "vertices": mesh.vertex_count, "indices": mesh.index_count, "triangles": mesh.index_count / 3 },
                "material": material.name,
                "shader": shader.name,
                "pass": shader_pass.name,
                "light_mode": shader_pass.light_mode.as_str(),
                "keywords": key.variant.keywords(),
                "defines": shader_pass.keywords.defines,
                "render_state": render_state_json(&shader_pass.state),
                "queue": { "value": draw.queue.0, "name": draw.queue.label() },
                "textures": gpu.texture_names.iter().map(|(p, t)| json!({ "property": p, "texture": t })).collect::<Vec<_>>(),
                "target": match pass {
                    FramePass::ShadowCascade(i) => format!("shadow map, cascade {i}"),
                    FramePass::AdditionalShadow(i) => format!(
                        "additional light shadow atlas, tile {:?}",
                        res.shadow_atlas_layout().slices.get(i as usize).map(|s| s.rect)
                    ),
                    FramePass::DepthNormals => "camera normals texture + depth normals depth".into(),
                    _ => "scene colour + camera depth".into(),
                },
            }));
        }
        if let (FramePass::FullScreen(i), Some(id)) = (pass, screen_draw) {
            let feature = res.full_screen.get(i as usize).ok_or_else(|| {
                RenderError::Invalid(format!("full-screen pass {i} is not in the scene"))
            })?;
            let (pass_index, pipeline) = feature.pipeline;
            let gpu = &res.materials[feature.material];
            let material = &res.prepared.materials[feature.material].material;
            let shader = &renderer.shaders[gpu.shader].asset;
            let shader_pass = &shader.passes[pass_index];
            let key = &renderer.pipelines.keys[pipeline];
            let draw_executed = id <= last_event;
            if draw_executed {
                draws_recorded += 1;
                triangles += 1;
                pipelines_used.insert(pipeline);
                variants_used.insert((gpu.shader, pass_index, key.variant.clone()));
                shaders_used.insert(gpu.shader);
            }
            draw_values.push(json!({
                "id": id,
                "kind": "draw",
                "executed": draw_executed,
                "object": "full-screen triangle",
                "mesh": { "name": "full-screen triangle", "vertices": 3, "indices": 0, "triangles": 1 },
                "material": material.name,
                "shader": shader.name,
                "pass": shader_pass.name,
                "light_mode": shader_pass.light_mode.as_str(),
                "keywords": key.variant.keywords(),
                "defines": shader_pass.keywords.defines,
                "render_state": render_state_json(&shader_pass.state),
                "textures": gpu.texture_names.iter().map(|(p, t)| json!({ "property": p, "texture": t })).collect::<Vec<_>>(),
                "reads": {
                    "blit_source": feature.reads_blit,
                    "scene_color": renderer.pipelines.camera_use[pipeline].opaque,
                    "scene_depth": renderer.pipelines.camera_use[pipeline].depth,
                },
                "target": "scene colour + camera depth",
            }));
        }
        pass_values.push(json!({
            "id": pass_event,
            "kind": "pass",
            "executed": executed,
            "name": res.pass_label(pass),
            "group": group_of(pass),
            "light_mode": light_mode_of(pass),
            "time_ms": time_ms,
            "timing": timing,
            "targets": target_values,
            "draws": draw_values,
        }));
    }

    let variants_declared: usize = shaders_used
        .iter()
        .map(|&s| {
            renderer.shaders[s]
                .asset
                .passes
                .iter()
                .map(|p| p.declared_variants().len())
                .sum::<usize>()
        })
        .sum();
    let summary = CaptureSummary {
        passes: passes
            .iter()
            .enumerate()
            .filter(|(p, _)| {
                events
                    .iter()
                    .position(|e| matches!(e, Event::Pass(q) if q == p))
                    .is_some_and(|id| id <= last_event)
            })
            .count(),
        draws: draws_recorded,
        triangles,
        pipelines: pipelines_used.len(),
        variants_used: variants_used.len(),
        variants_declared,
        events: events.len(),
    };
    let value = json!({
        "format": 1,
        "scene": scene.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in demo>".into()),
        "adapter": ctx.adapter_description(),
        "size": [res.options.width, res.options.height],
        "msaa": res.options.msaa,
        "keywords_from_pipeline": res.pipeline_keywords().iter().collect::<Vec<_>>(),
        "lights": crate::lights::capture_lights(&res.prepared.lights),
        "shadow_atlas": {
            "size": res.light_shadows.layout.size,
            "scale_down": res.light_shadows.layout.scale_down,
            "tiles": res.light_shadows.capture_tiles(&res.prepared.lights),
        },
        "light_clusters": crate::lights::capture_clusters(res.cluster_light_counts()),
        "until": if last_event + 1 < events.len() { json!(last_event) } else { Value::Null },
        "summary": {
            "passes": summary.passes,
            "draws": summary.draws,
            "triangles": summary.triangles,
            "pipelines": summary.pipelines,
            "variants_used": summary.variants_used,
            "variants_declared": summary.variants_declared,
            "events": summary.events,
        },
        "passes": pass_values,
    });
    Ok((value, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_floats_decode() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x3800), 0.5);
        assert_eq!(f16_to_f32(0x0000), 0.0);
        assert!(f16_to_f32(0x7c00).is_infinite());
        assert!(f16_to_f32(0x7e00).is_nan());
        assert!((f16_to_f32(0x0001) - 5.960_464_5e-8).abs() < 1e-12);
    }

    #[test]
    fn srgb_round_trips() {
        for v in [0u8, 1, 10, 128, 200, 255] {
            assert_eq!(srgb_encode(srgb_decode(v)), v);
        }
    }
}
