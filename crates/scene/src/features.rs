//! Render features (`[[render_features]]`): extra passes a scene adds to the frame without a
//! render pipeline of its own, as URP's Renderer Features. docs/render-features.md describes
//! each; the renderer places them in its frame plan at their [`RenderPassEvent`].

/// Where in the frame a feature runs, named and numbered as URP's `RenderPassEvent`. A feature
/// runs after every Penumbra pass of a lower event and before the passes of its own event (so
/// `BeforeRenderingOpaques` precedes the opaque pass, as its name says).
///
/// URP's G-buffer and deferred-lights events have no counterpart in a forward renderer, and the
/// events after post-processing would draw into the 8-bit output; the parser refuses them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RenderPassEvent {
    /// 0: before anything.
    BeforeRendering,
    /// 50: before the shadow casters.
    BeforeRenderingShadows,
    /// 100: after the shadow casters.
    AfterRenderingShadows,
    /// 150: before the prepasses.
    BeforeRenderingPrePasses,
    /// 200: after the prepasses.
    AfterRenderingPrePasses,
    /// 250: before the opaque pass.
    BeforeRenderingOpaques,
    /// 300: after the opaque pass.
    AfterRenderingOpaques,
    /// 350: before the skybox (Penumbra draws none: the same point as `AfterRenderingOpaques`).
    BeforeRenderingSkybox,
    /// 400: after the skybox, before URP's opaque and depth texture copies.
    AfterRenderingSkybox,
    /// 450: before the transparent pass (after the copies).
    BeforeRenderingTransparents,
    /// 500: after the transparent pass.
    AfterRenderingTransparents,
    /// 550: before post-processing (bloom and tonemapping).
    BeforeRenderingPostProcessing,
}

impl RenderPassEvent {
    /// Every event a feature may use, in frame order.
    pub const ALL: [RenderPassEvent; 12] = [
        RenderPassEvent::BeforeRendering,
        RenderPassEvent::BeforeRenderingShadows,
        RenderPassEvent::AfterRenderingShadows,
        RenderPassEvent::BeforeRenderingPrePasses,
        RenderPassEvent::AfterRenderingPrePasses,
        RenderPassEvent::BeforeRenderingOpaques,
        RenderPassEvent::AfterRenderingOpaques,
        RenderPassEvent::BeforeRenderingSkybox,
        RenderPassEvent::AfterRenderingSkybox,
        RenderPassEvent::BeforeRenderingTransparents,
        RenderPassEvent::AfterRenderingTransparents,
        RenderPassEvent::BeforeRenderingPostProcessing,
    ];

    /// The name as URP spells it.
    pub fn name(self) -> &'static str {
        match self {
            RenderPassEvent::BeforeRendering => "BeforeRendering",
            RenderPassEvent::BeforeRenderingShadows => "BeforeRenderingShadows",
            RenderPassEvent::AfterRenderingShadows => "AfterRenderingShadows",
            RenderPassEvent::BeforeRenderingPrePasses => "BeforeRenderingPrePasses",
            RenderPassEvent::AfterRenderingPrePasses => "AfterRenderingPrePasses",
            RenderPassEvent::BeforeRenderingOpaques => "BeforeRenderingOpaques",
            RenderPassEvent::AfterRenderingOpaques => "AfterRenderingOpaques",
            RenderPassEvent::BeforeRenderingSkybox => "BeforeRenderingSkybox",
            RenderPassEvent::AfterRenderingSkybox => "AfterRenderingSkybox",
            RenderPassEvent::BeforeRenderingTransparents => "BeforeRenderingTransparents",
            RenderPassEvent::AfterRenderingTransparents => "AfterRenderingTransparents",
            RenderPassEvent::BeforeRenderingPostProcessing => "BeforeRenderingPostProcessing",
        }
    }

    /// URP's numeric value.
    pub fn value(self) -> u32 {
        match self {
            RenderPassEvent::BeforeRendering => 0,
            RenderPassEvent::BeforeRenderingShadows => 50,
            RenderPassEvent::AfterRenderingShadows => 100,
            RenderPassEvent::BeforeRenderingPrePasses => 150,
            RenderPassEvent::AfterRenderingPrePasses => 200,
            RenderPassEvent::BeforeRenderingOpaques => 250,
            RenderPassEvent::AfterRenderingOpaques => 300,
            RenderPassEvent::BeforeRenderingSkybox => 350,
            RenderPassEvent::AfterRenderingSkybox => 400,
            RenderPassEvent::BeforeRenderingTransparents => 450,
            RenderPassEvent::AfterRenderingTransparents => 500,
            RenderPassEvent::BeforeRenderingPostProcessing => 550,
        }
    }
}

/// One `[[render_features]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderFeature {
    /// Unique name (captures label the feature's pass with it).
    pub name: String,
    /// Disabled features stay in the file but add no pass.
    pub enabled: bool,
    /// What the feature does.
    pub kind: RenderFeatureKind,
    /// 1-based line of the feature's table, for messages.
    pub line: usize,
}

/// The kinds of render feature.
#[derive(Debug, Clone, PartialEq)]
pub enum RenderFeatureKind {
    /// URP's Render Objects: draw filtered objects again at an event.
    RenderObjects(RenderObjects),
    /// URP's Full Screen Pass: a full-screen material drawn over the camera colour.
    FullScreenPass(FullScreenPass),
    /// URP's Screen Space Ambient Occlusion, from the DepthNormals textures.
    ScreenSpaceAmbientOcclusion(SsaoSettings),
}

/// URP's SSAO Blur Quality: how the raw occlusion is smoothed before the lit shaders read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SsaoBlur {
    /// URP's High: a separable 9-tap Gaussian whose taps are weighted down across depth and
    /// normal edges (bilateral), so occlusion does not bleed across silhouettes.
    Bilateral,
    /// URP's Medium: the same separable Gaussian, without the edge weights.
    Gaussian,
    /// URP's Low: one Kawase pass (iteration 0), four bilinear taps half a texel off the pixel
    /// diagonally, that is the 3 x 3 tent [1 2 1] x [1 2 1] / 16.
    Kawase,
}

/// URP's Screen Space Ambient Occlusion settings (its renderer feature's inspector; URP 14's
/// defaults). The source is always DepthNormals: the renderer adds the prepass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsaoSettings {
    /// How dark the occlusion gets (URP's Intensity, default 3; 0 leaves the frame unchanged).
    pub intensity: f32,
    /// The sampling radius in world units (URP's Radius, default 0.035).
    pub radius: f32,
    /// Samples per pixel: 4, 8 or 12 (URP 14's Samples Low, Medium, High; default 8).
    pub sample_count: u32,
    /// How much of the occlusion darkens the direct light too (URP's Direct Lighting
    /// Strength, 0 to 1, default 0.25): direct light is multiplied by `lerp(1, ao, strength)`.
    pub direct_lighting_strength: f32,
    /// Eye depth beyond which no occlusion is computed (URP's Falloff Distance, default 100).
    pub falloff_distance: f32,
    /// The blur (URP's Blur Quality).
    pub blur: SsaoBlur,
    /// Compute at half resolution (URP's Downsample).
    pub downsample: bool,
}

impl Default for SsaoSettings {
    fn default() -> Self {
        SsaoSettings {
            intensity: 3.0,
            radius: 0.035,
            sample_count: 8,
            direct_lighting_strength: 0.25,
            falloff_distance: 100.0,
            blur: SsaoBlur::Bilateral,
            downsample: false,
        }
    }
}

/// URP's Full Screen Pass Renderer Feature: at `event` (URP's injection points: before the
/// transparents or before post-processing; Penumbra also allows after the transparents),
/// `material`'s `FullScreen` pass draws one screen-covering triangle into the camera colour.
/// The renderer copies the colour first when the pass reads it (URP's Fetch Color Buffer,
/// the URP Sample Buffer node's BlitSource), and binds the camera textures it reads.
#[derive(Debug, Clone, PartialEq)]
pub struct FullScreenPass {
    /// Where it draws: `BeforeRenderingTransparents` or later.
    pub event: RenderPassEvent,
    /// The scene material drawn (its shader a `fullscreen` graph or a `.shader.toml` with a
    /// `FullScreen` pass).
    pub material: String,
    /// Which of its passes, by name (URP's Pass Index); `None`: its `FullScreen` pass.
    pub pass: Option<String>,
}

/// Which queues a Render Objects feature draws (URP's `RenderQueueType`), and how it sorts
/// them: opaque front to back, transparent back to front.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QueueFilter {
    /// Queues 0 to 2500.
    Opaque,
    /// Queues above 2500.
    Transparent,
}

/// Unity's `CompareFunction` for depth and stencil tests, by Unity's names. Depth compares
/// are mapped to reversed Z by the renderer (Unity's `LessEqual` means "nearer or equal").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CompareFunction {
    /// Never passes.
    Never,
    /// Passes when the new value is less.
    Less,
    /// Passes when equal.
    Equal,
    /// Passes when less or equal.
    LessEqual,
    /// Passes when greater.
    Greater,
    /// Passes when not equal.
    NotEqual,
    /// Passes when greater or equal.
    GreaterEqual,
    /// Always passes.
    Always,
}

/// Unity's `StencilOp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StencilOp {
    /// Keep the stored value.
    Keep,
    /// Write 0.
    Zero,
    /// Write the reference value.
    Replace,
    /// Add 1, clamped at 255.
    IncrementSaturate,
    /// Subtract 1, clamped at 0.
    DecrementSaturate,
    /// Flip every bit.
    Invert,
    /// Add 1, wrapping to 0.
    IncrementWrap,
    /// Subtract 1, wrapping to 255.
    DecrementWrap,
}

/// A stencil test and its writes, as URP's Render Objects "Stencil" override (the same state
/// for front and back faces).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StencilSettings {
    /// The reference value, 0 to 255.
    pub reference: u8,
    /// Bits the test reads.
    pub read_mask: u8,
    /// Bits the operations write.
    pub write_mask: u8,
    /// The test: `reference COMPARE stored`.
    pub compare: CompareFunction,
    /// On passing both the stencil and the depth test.
    pub pass: StencilOp,
    /// On failing the stencil test.
    pub fail: StencilOp,
    /// On passing the stencil test and failing the depth test.
    pub depth_fail: StencilOp,
}

/// URP's Render Objects feature: at `event`, draw the objects in `queue` on a layer in
/// `layer_mask` whose material has a pass with one of `light_modes`, or draw them with
/// `override_material` instead, optionally with its own depth and stencil state.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderObjects {
    /// Where the draws go.
    pub event: RenderPassEvent,
    /// Opaque or transparent queues.
    pub queue: QueueFilter,
    /// Bit `n` set: objects of layer `n` are drawn.
    pub layer_mask: u32,
    /// Light-mode tags of the passes drawn (as written; checked against the shader tags when
    /// the scene is prepared). Empty: the forward passes (`ForwardLit`, `Unlit`), as URP's
    /// default (`SRPDefaultUnlit`, `UniversalForward`, `UniversalForwardOnly`).
    pub light_modes: Vec<String>,
    /// A material of the scene every filtered object is drawn with instead of its own.
    pub override_material: Option<String>,
    /// Which pass of the override material (by pass name); `None`: its first pass.
    pub override_pass: Option<String>,
    /// Depth write override (`None`: the pass's own).
    pub depth_write: Option<bool>,
    /// Depth test override (`None`: the pass's own).
    pub depth_test: Option<CompareFunction>,
    /// Stencil state (`None`: no stencil test or write).
    pub stencil: Option<StencilSettings>,
}

impl RenderFeature {
    /// The feature's event.
    pub fn event(&self) -> RenderPassEvent {
        match &self.kind {
            RenderFeatureKind::RenderObjects(r) => r.event,
            RenderFeatureKind::FullScreenPass(f) => f.event,
            // URP enqueues its SSAO pass after the prepasses, before the opaques read it.
            RenderFeatureKind::ScreenSpaceAmbientOcclusion(_) => {
                RenderPassEvent::AfterRenderingPrePasses
            }
        }
    }

    /// Whether the feature needs a stencil buffer in the camera depth target.
    pub fn uses_stencil(&self) -> bool {
        match &self.kind {
            RenderFeatureKind::RenderObjects(r) => r.stencil.is_some(),
            RenderFeatureKind::FullScreenPass(_) => false,
            RenderFeatureKind::ScreenSpaceAmbientOcclusion(_) => false,
        }
    }

    /// The SSAO settings of an enabled Screen Space Ambient Occlusion feature.
    pub fn ssao(&self) -> Option<&SsaoSettings> {
        match &self.kind {
            RenderFeatureKind::ScreenSpaceAmbientOcclusion(s) if self.enabled => Some(s),
            _ => None,
        }
    }
}

/// URP's Bloom post-processing override (`[bloom]`): bright parts of the HDR frame bleed into
/// their surroundings through a chain of downsampled, blurred mips, added before tonemapping.
/// Off while `intensity` is 0 (URP's `IsActive`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BloomSettings {
    /// URP's Threshold, gamma-encoded as URP's inspector shows it: pixels darker than this
    /// (in linear units, `threshold^2.2`-ish by the sRGB curve) minus the soft knee give no
    /// bloom.
    pub threshold: f32,
    /// How much of the bloom is added (0: off).
    pub intensity: f32,
    /// How far the bloom spreads, 0 to 1 (URP maps it to a mip blend of 0.05 to 0.95).
    pub scatter: f32,
    /// Linear tint, normalized to luminance 1 by URP (black means white).
    pub tint: glam::Vec3,
    /// Brightest value a pixel contributes (URP's Clamp).
    pub clamp: f32,
    /// Most mips in the chain (URP's Max Iterations), 1 to 16.
    pub max_iterations: u32,
}

impl Default for BloomSettings {
    /// URP's defaults, off (intensity 0).
    fn default() -> Self {
        BloomSettings {
            threshold: 0.9,
            intensity: 0.0,
            scatter: 0.7,
            tint: glam::Vec3::ONE,
            clamp: 65472.0,
            max_iterations: 6,
        }
    }
}

impl BloomSettings {
    /// Whether bloom draws (URP: intensity above 0).
    pub fn active(&self) -> bool {
        self.intensity > 0.0
    }

    /// The threshold in linear units: URP's `Mathf.GammaToLinearSpace(threshold)` (the sRGB
    /// curve).
    pub fn linear_threshold(&self) -> f32 {
        let t = self.threshold;
        if t <= 0.04045 {
            t / 12.92
        } else {
            ((t + 0.055) / 1.055).powf(2.4)
        }
    }

    /// URP's prefilter weight for a pixel of brightness `brightness` (its largest channel):
    /// the soft knee is half the linear threshold; the pixel's colour is multiplied by this.
    pub fn prefilter_multiplier(&self, brightness: f32) -> f32 {
        let threshold = self.linear_threshold();
        let knee = threshold * 0.5;
        let softness = (brightness - threshold + knee).clamp(0.0, 2.0 * knee);
        let softness = softness * softness / (4.0 * knee + 1e-4);
        (brightness - threshold).max(softness) / brightness.max(1e-4)
    }
}
