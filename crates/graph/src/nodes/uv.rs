//! Unity's UV nodes: Tiling And Offset, Rotate, Twirl, Polar Coordinates, Radial Shear,
//! Spherize, Flipbook, Triplanar, Parallax Mapping, Parallax Occlusion Mapping. Each is Unity's
//! formula applied to Penumbra's UVs as they are (v runs down; see docs/nodes.md for what that
//! mirrors); where a node turns a geometric direction into a UV (Triplanar's projections, the
//! parallax offsets) its v is mirrored so the same texel as Unity's is read.

use glam::{Vec2, Vec3, Vec4};

use super::library::{bound, fixed, float, out, required, F, V2, V4};
use super::math::ANGLE_UNITS;
use super::{Binding, Category, Code, Field, NodeDef, NodeSpec, PortDefault, PortSpec, PortType};
use crate::types::{Value, ValueType};

/// Triplanar's texture types.
const TRIPLANAR_TYPES: &[&str] = &["default", "normal"];
/// Triplanar's Input Space (Unity's default: Absolute World; World is the same space here).
const TRIPLANAR_INPUT_SPACES: &[&str] = &["object", "world", "absolute_world"];
/// Triplanar's Normal Output Space.
const TRIPLANAR_OUTPUT_SPACES: &[&str] = &["tangent", "object", "world"];
/// The parallax nodes' Heightmap Sample Channel.
pub(super) const CHANNELS: &[&str] = &["Red", "Green", "Blue", "Alpha"];

pub(super) static CHOICES: &[(&str, &str, &[&str])] = &[
    ("Rotate", "unit", ANGLE_UNITS),
    ("Triplanar", "texture_type", TRIPLANAR_TYPES),
    ("Triplanar", "input_space", TRIPLANAR_INPUT_SPACES),
    ("Triplanar", "normal_output_space", TRIPLANAR_OUTPUT_SPACES),
    ("ParallaxMapping", "channel", CHANNELS),
    ("ParallaxOcclusionMapping", "channel", CHANNELS),
];

/// Unity 17's largest Triplanar blend exponent at float precision:
/// floor(log2(FLT_MIN) / log2(1 / sqrt(3))), so that the smallest weight stays normal.
pub const TRIPLANAR_MAX_BLEND: f32 = 158.0;
/// Core RP's FLT_EPS (2^-24): SafePositivePow's floor under |Normal|.
pub const FLT_EPS: f32 = 1.0 / 16_777_216.0;

/// Triplanar's blend weights (Unity 17): `SafePositivePow(Normal, min(Blend, 158))` divided by
/// their sum.
pub fn triplanar_weights(normal: Vec3, blend: f32) -> Vec3 {
    let e = blend.min(TRIPLANAR_MAX_BLEND);
    let w = normal.abs().max(Vec3::splat(FLT_EPS)).powf(e);
    w / w.dot(Vec3::ONE)
}

/// Triplanar's three sample coordinates in Penumbra's v-down UVs, for the X, Y and Z
/// projections: Unity's `(P * Tile).zy`, `.xz`, `.xy` with v mirrored (`(u, 1 - v)`), the same
/// texel as Unity reads.
pub fn triplanar_uvs(position: Vec3, tile: f32) -> [Vec2; 3] {
    let p = position * tile;
    let flip = |u: f32, v: f32| Vec2::new(u, 1.0 - v);
    [flip(p.z, p.y), flip(p.x, p.z), flip(p.x, p.y)]
}

/// Triplanar's Default type from the three samples (X, Y, Z projections) and the weights.
pub fn triplanar_blend(samples: [Vec4; 3], weights: Vec3) -> Vec4 {
    samples[0] * weights.x + samples[1] * weights.y + samples[2] * weights.z
}

/// Triplanar's Normal type before the output-space transform: Unity's whiteout blend of the
/// three unpacked tangent-space normals (X, Y, Z projections) around `normal`, normalized, in
/// the input space.
pub fn triplanar_normal(unpacked: [Vec3; 3], normal: Vec3, weights: Vec3) -> Vec3 {
    let [x, y, z] = unpacked;
    let x = Vec3::new(x.x + normal.z, x.y + normal.y, x.z.abs() * normal.x);
    let y = Vec3::new(y.x + normal.x, y.y + normal.z, y.z.abs() * normal.y);
    let z = Vec3::new(z.x + normal.x, z.y + normal.y, z.z.abs() * normal.z);
    (Vec3::new(x.z, x.y, x.x) * weights.x + Vec3::new(y.x, y.z, y.y) * weights.y + z * weights.z)
        .normalize()
}

/// Core RP's ParallaxOffset1Step, returned in Penumbra's UVs: the offset's v is mirrored
/// (Unity's tangent-space y runs up its v, Penumbra's v runs down).
pub fn parallax_offset(height: f32, amplitude: f32, view_ts: Vec3) -> Vec2 {
    let h = height * amplitude - amplitude / 2.0;
    let mut v = view_ts.normalize();
    v.z += 0.42;
    let o = h * (Vec2::new(v.x, v.y) / v.z);
    Vec2::new(o.x, -o.y)
}

/// The inputs of [`parallax_occlusion_mapping`] besides the height lookup.
#[derive(Debug, Clone, Copy)]
pub struct PomInputs {
    /// The tiled, offset UVs (`UVs * Tiling + Offset`).
    pub uv: Vec2,
    /// The view direction in UV space (Unity's `ViewDirUV`), with v already mirrored.
    pub view_uv: Vec3,
    /// The step count after Unity's clamp to [1, 256] and truncation.
    pub steps: i32,
    /// LOD.
    pub lod: f32,
    /// LODThreshold.
    pub lod_threshold: f32,
}

/// Core RP's ParallaxOcclusionMapping (PerPixelDisplacement.hlsl, secant refinement): the UV
/// offset and the height found. `height(uv)` reads the heightmap channel.
pub fn parallax_occlusion_mapping(height: &dyn Fn(Vec2) -> f32, p: PomInputs) -> (Vec2, f32) {
    let n = p.steps;
    let step = 1.0 / n as f32;
    let max_offset = Vec2::new(p.view_uv.x, p.view_uv.y) / -p.view_uv.z;
    let per_step = step * max_offset;
    let mut offset_current = Vec2::ZERO;
    let mut prev = height(p.uv + offset_current);
    offset_current += per_step;
    let mut curr = height(p.uv + offset_current);
    let mut ray = 1.0 - step;
    let mut i = 0;
    while i < n && curr <= ray {
        prev = curr;
        ray -= step;
        offset_current += per_step;
        curr = height(p.uv + offset_current);
        i += 1;
    }
    let (mut pt0, mut pt1) = (ray + step, ray);
    let (mut delta0, mut delta1) = (pt0 - prev, pt1 - curr);
    let mut offset = Vec2::ZERO;
    for _ in 0..3 {
        let intersection = (pt0 * delta1 - pt1 * delta0) / (delta1 - delta0);
        offset = (1.0 - intersection) * per_step * n as f32;
        curr = height(p.uv + offset);
        let delta = intersection - curr;
        if delta.abs() <= 0.01 {
            break;
        }
        if delta < 0.0 {
            delta1 = delta;
            pt1 = intersection;
        } else {
            delta0 = delta;
            pt0 = intersection;
        }
    }
    let fade = 1.0 - (p.lod - p.lod_threshold).clamp(0.0, 1.0);
    (offset * fade, curr)
}

/// A channel mask for the heightmap channel setting (`dot(sample, mask)` reads the channel).
fn channel_mask(channel: &str) -> &'static str {
    match channel {
        "Red" => "vec4<f32>(1.0, 0.0, 0.0, 0.0)",
        "Blue" => "vec4<f32>(0.0, 0.0, 1.0, 0.0)",
        "Alpha" => "vec4<f32>(0.0, 0.0, 0.0, 1.0)",
        _ => "vec4<f32>(0.0, 1.0, 0.0, 0.0)",
    }
}

fn channel_swizzle(channel: &str) -> &'static str {
    match channel {
        "Red" => "x",
        "Blue" => "z",
        "Alpha" => "w",
        _ => "y",
    }
}

fn sampler_port(name: &str) -> PortSpec {
    PortSpec::new(
        name,
        PortType::Fixed(ValueType::Sampler),
        PortDefault::TextureSampler,
    )
}

fn triplanar_node(s: &super::Settings<'_>) -> Result<NodeSpec, String> {
    let normal = s.choice("texture_type", TRIPLANAR_TYPES, "default")? == "normal";
    let input = s.choice("input_space", TRIPLANAR_INPUT_SPACES, "absolute_world")?;
    let output = s.choice("normal_output_space", TRIPLANAR_OUTPUT_SPACES, "tangent")?;
    let object = input == "object";
    let (position, normal_binding) = if object {
        (Binding::PositionOS, Binding::NormalOS)
    } else {
        (Binding::PositionWS, Binding::NormalWS)
    };
    let mut lines = String::from(
        "let {$}uv = {Position} * {Tile};
         let {$}b = pow(max(abs({Normal}), vec3<f32>(5.960464478e-8)), vec3<f32>(min({Blend}, 158.0)));
         let {$}w = {$}b / dot({$}b, vec3<f32>(1.0));
         // Unity's (u, v) projections with v mirrored: the texel Unity's v-up UVs read.
         let {$}sx = textureSample({Texture}, {Sampler}, vec2<f32>({$}uv.z, 1.0 - {$}uv.y));
         let {$}sy = textureSample({Texture}, {Sampler}, vec2<f32>({$}uv.x, 1.0 - {$}uv.z));
         let {$}sz = textureSample({Texture}, {Sampler}, vec2<f32>({$}uv.x, 1.0 - {$}uv.y));
",
    );
    let mut fields = Vec::new();
    let mut helpers = Vec::new();
    if normal {
        helpers.extend(["sg_unpack_normal_rg", "sg_mat3"]);
        lines.push_str(
            "let {$}x0 = sg_unpack_normal_rg({$}sx);
             let {$}y0 = sg_unpack_normal_rg({$}sy);
             let {$}z0 = sg_unpack_normal_rg({$}sz);
             // Whiteout blend: each tangent normal swizzled around the surface normal.
             let {$}x = vec3<f32>({$}x0.xy + {Normal}.zy, abs({$}x0.z) * {Normal}.x);
             let {$}y = vec3<f32>({$}y0.xy + {Normal}.xz, abs({$}y0.z) * {Normal}.y);
             let {$}z = vec3<f32>({$}z0.xy + {Normal}.xy, abs({$}z0.z) * {Normal}.z);
             let {$}n = normalize({$}x.zyx * {$}w.x + {$}y.xzy * {$}w.y + {$}z.xyz * {$}w.z);
",
        );
        // Into world space (from the input space), then into the output space.
        let to_world = if object && output != "object" {
            "normalize(transpose(sg_mat3(globals::object.world_to_object)) * {$}n)"
        } else {
            "{$}n"
        };
        let expr = match output {
            "object" if !object => {
                "normalize(transpose(sg_mat3(globals::object.object_to_world)) * {$}ws)"
            }
            "tangent" => {
                fields.extend([Field::TangentWS, Field::BitangentWS, Field::NormalWS]);
                "normalize(vec3<f32>(dot({$}ws, IN.tangent_ws), dot({$}ws, IN.bitangent_ws), dot({$}ws, IN.normal_ws)))"
            }
            _ => "{$}ws",
        };
        lines.push_str(&format!(
            "let {{$}}ws = {to_world};
let {{@Out}} = vec4<f32>({expr}, 1.0);"
        ));
    } else {
        lines.push_str("let {@Out} = {$}sx * {$}w.x + {$}sy * {$}w.y + {$}sz * {$}w.z;");
    }
    Ok(NodeSpec::new(
        vec![
            required("Texture", ValueType::Texture2D),
            sampler_port("Sampler"),
            bound("Position", position),
            bound("Normal", normal_binding),
            float("Tile", 1.0),
            float("Blend", 1.0),
        ],
        vec![out("Out", V4)],
        Code::lines(&lines),
    )
    .requires(&fields)
    .helpers(&helpers)
    .fragment_only("samples with an implicit LOD (screen-space derivatives), as Unity's node"))
}

fn parallax_mapping_node(s: &super::Settings<'_>) -> Result<NodeSpec, String> {
    let channel = s.choice("channel", CHANNELS, "Green")?;
    let c = channel_swizzle(channel);
    Ok(NodeSpec::new(
        vec![
            required("Heightmap", ValueType::Texture2D),
            sampler_port("HeightmapSampler"),
            float("Amplitude", 1.0),
            bound("UVs", Binding::Uv0),
        ],
        vec![out("ParallaxUVs", V2)],
        Code::lines(&format!(
            "// Core RP's ParallaxOffset1Step; Amplitude is in centimetres (x 0.01).
             let {{$}}amp = {{Amplitude}} * 0.01;
             let {{$}}h = textureSample({{Heightmap}}, {{HeightmapSampler}}, {{UVs}}).{c} * {{$}}amp - {{$}}amp / 2.0;
             var {{$}}v = normalize(IN.view_dir_ts);
             {{$}}v.z = {{$}}v.z + 0.42;
             let {{$}}o = {{$}}h * ({{$}}v.xy / {{$}}v.z);
             // Unity's tangent y runs up its v; Penumbra's v runs down.
             let {{@ParallaxUVs}} = {{UVs}} + vec2<f32>({{$}}o.x, -{{$}}o.y);"
        )),
    )
    .requires(&[Field::ViewDirTS])
    .fragment_only("samples with an implicit LOD (screen-space derivatives), as Unity's node"))
}

fn parallax_occlusion_node(s: &super::Settings<'_>) -> Result<NodeSpec, String> {
    let channel = s.choice("channel", CHANNELS, "Red")?;
    let mask = channel_mask(channel);
    Ok(NodeSpec::new(
        vec![
            required("Heightmap", ValueType::Texture2D),
            sampler_port("HeightmapSampler"),
            float("Amplitude", 1.0),
            float("Steps", 5.0),
            bound("UVs", Binding::Uv0),
            v2p("Tiling", 1.0, 1.0),
            v2p("Offset", 0.0, 0.0),
            v2p("PrimitiveSize", 1.0, 1.0),
            float("LOD", 0.0),
            float("LODThreshold", 0.0),
        ],
        vec![out("PixelDepthOffset", F), out("ParallaxUVs", V2)],
        Code::lines(&format!(
            "// Unity's GetDisplacementObjectScale: the lengths of world_to_object's rows 0 and 2.
             let {{$}}w2o = globals::object.world_to_object;
             let {{$}}scale = vec3<f32>(length(vec3<f32>({{$}}w2o[0].x, {{$}}w2o[1].x, {{$}}w2o[2].x)), 1.0, length(vec3<f32>({{$}}w2o[0].z, {{$}}w2o[1].z, {{$}}w2o[2].z)));
             let {{$}}view = IN.view_dir_ts * {{$}}scale.xzy;
             let {{$}}ndotv = {{$}}view.z;
             let {{$}}max_height = {{Amplitude}} * 0.01 * (2.0 / (abs({{Tiling}}.x) + abs({{Tiling}}.y)));
             let {{$}}uv_scale = {{$}}max_height * {{Tiling}} / {{PrimitiveSize}};
             // Into UV space; v mirrored (Unity's tangent y runs up its v, Penumbra's v down).
             let {{$}}view_uv = normalize(vec3<f32>({{$}}view.x * {{$}}uv_scale.x, -{{$}}view.y * {{$}}uv_scale.y, {{$}}view.z));
             let {{$}}uvs = {{UVs}} * {{Tiling}} + {{Offset}};
             let {{$}}steps = i32(max(min({{Steps}}, 256.0), 1.0));
             let {{$}}pom = sg_parallax_occlusion_mapping({{Heightmap}}, {{HeightmapSampler}}, {mask}, {{$}}uvs, {{LOD}}, {{LODThreshold}}, {{$}}steps, {{$}}view_uv);
             let {{@ParallaxUVs}} = {{$}}uvs + {{$}}pom.xy;
             let {{@PixelDepthOffset}} = ({{$}}max_height - {{$}}pom.z * {{$}}max_height) / max({{$}}ndotv, 0.0001);"
        )),
    )
    .requires(&[Field::ViewDirTS])
    .helpers(&["sg_parallax_occlusion_mapping"]))
}

fn v2p(name: &str, x: f32, y: f32) -> super::PortSpec {
    fixed(name, Value::Vector2([x, y]))
}

fn uv() -> super::PortSpec {
    bound("UV", Binding::Uv0)
}

fn vec2(v: &Value) -> Vec2 {
    let c = v.channels();
    Vec2::new(c[0], *c.get(1).unwrap_or(&0.0))
}

fn val2(v: Vec2) -> Value {
    Value::Vector2(v.to_array())
}

/// Unity's Rotate: the rotation matrix goes through `* 0.5 + 0.5` and `* 2 - 1` (as Unity's
/// code does, rounding included), then `mul(uv - center, M) + center`.
pub fn rotate_uv(uv: Vec2, center: Vec2, radians: f32) -> Vec2 {
    let (s, c) = radians.sin_cos();
    let e = |v: f32| (v * 0.5 + 0.5) * 2.0 - 1.0;
    let (m00, m01, m10, m11) = (e(c), e(-s), e(s), e(c));
    let d = uv - center;
    Vec2::new(d.x * m00 + d.y * m10, d.x * m01 + d.y * m11) + center
}

/// Unity's Twirl.
pub fn twirl(uv: Vec2, center: Vec2, strength: f32, offset: Vec2) -> Vec2 {
    let d = uv - center;
    let angle = strength * d.length();
    let x = angle.cos() * d.x - angle.sin() * d.y;
    let y = angle.sin() * d.x + angle.cos() * d.y;
    Vec2::new(x + center.x + offset.x, y + center.y + offset.y)
}

/// Unity's Flipbook (Shader Graph 17's tile wrapping; each axis inverted as
/// `abs(invert * count - (tile + invert))`).
pub fn flipbook(uv: Vec2, width: f32, height: f32, tile: f32, invert: Vec2) -> Vec2 {
    let t = ((tile + 0.00001) % (width * height)).floor();
    let count = Vec2::new(1.0 / width, 1.0 / height);
    let base = ((t + 0.5) * count.x).floor();
    let tx = (invert.x * width - ((t - width * base) + invert.x)).abs();
    let ty = (invert.y * height - (base + invert.y)).abs();
    (uv + Vec2::new(tx, ty)) * count
}

pub(super) static NODES: &[NodeDef] = &[
    node!(
        "Triplanar",
        Uv,
        ["texture_type", "input_space", "normal_output_space"],
        triplanar_node
    ),
    node!("ParallaxMapping", Uv, ["channel"], parallax_mapping_node),
    node!(
        "ParallaxOcclusionMapping",
        Uv,
        ["channel"],
        parallax_occlusion_node
    ),
    node!("TilingAndOffset", Uv, [], |_| Ok(NodeSpec::new(
        vec![uv(), v2p("Tiling", 1.0, 1.0), v2p("Offset", 0.0, 0.0)],
        vec![out("Out", V2)],
        Code::expr("{UV} * {Tiling} + {Offset}")
    )
    .eval(|a| Ok(vec![val2(
        vec2(&a.inputs[0]) * vec2(&a.inputs[1]) + vec2(&a.inputs[2])
    )])))),
    node!("Rotate", Uv, ["unit"], |s| {
        let degrees = s.choice("unit", ANGLE_UNITS, "Radians")? == "Degrees";
        let angle = if degrees {
            "{Rotation} * (3.1415926 / 180.0)"
        } else {
            "{Rotation}"
        };
        Ok(NodeSpec::new(
            vec![uv(), v2p("Center", 0.5, 0.5), float("Rotation", 0.0)],
            vec![out("Out", V2)],
            Code::lines(&format!(
                "let {{$}}r = {angle};\n\
                 let {{$}}s = sin({{$}}r);\n\
                 let {{$}}c = cos({{$}}r);\n\
                 // Unity's float2x2(c, -s, s, c) (rows), remapped to [0, 1] and back as Unity does.\n\
                 let {{$}}m = (mat2x2<f32>({{$}}c, {{$}}s, -{{$}}s, {{$}}c) * 0.5 + mat2x2<f32>(0.5, 0.5, 0.5, 0.5)) * 2.0 - mat2x2<f32>(1.0, 1.0, 1.0, 1.0);\n\
                 let {{$}}d = {{UV}} - {{Center}};\n\
                 // mul(row vector, M) = transpose(M) * v; with M's rows as WGSL columns that is\n\
                 // (dot(d, column 0 of the rows), ...): x c + y s, -x s + y c.\n\
                 let {{@Out}} = vec2<f32>({{$}}d.x * {{$}}m[0].x + {{$}}d.y * {{$}}m[0].y, {{$}}d.x * {{$}}m[1].x + {{$}}d.y * {{$}}m[1].y) + {{Center}};"
            )),
        )
        .eval(move |a| {
            let r = a.inputs[2].x();
            // Unity's literal (a different f32 from PI).
            #[allow(clippy::approx_constant)]
            let r = if degrees { r * (3.1415926 / 180.0) } else { r };
            Ok(vec![val2(rotate_uv(
                vec2(&a.inputs[0]),
                vec2(&a.inputs[1]),
                r,
            ))])
        }))
    }),
    node!("Twirl", Uv, [], |_| {
        Ok(NodeSpec::new(
        vec![
            uv(),
            v2p("Center", 0.5, 0.5),
            float("Strength", 10.0),
            v2p("Offset", 0.0, 0.0)
        ],
        vec![out("Out", V2)],
        Code::lines(
            "let {$}d = {UV} - {Center};\n\
             let {$}a = {Strength} * length({$}d);\n\
             let {$}x = cos({$}a) * {$}d.x - sin({$}a) * {$}d.y;\n\
             let {$}y = sin({$}a) * {$}d.x + cos({$}a) * {$}d.y;\n\
             let {@Out} = vec2<f32>({$}x + {Center}.x + {Offset}.x, {$}y + {Center}.y + {Offset}.y);"
        )
    )
    .eval(|a| Ok(vec![val2(twirl(
        vec2(&a.inputs[0]),
        vec2(&a.inputs[1]),
        a.inputs[2].x(),
        vec2(&a.inputs[3])
    ))])))
    }),
    node!("PolarCoordinates", Uv, [], |_| Ok(NodeSpec::new(
        vec![
            uv(),
            v2p("Center", 0.5, 0.5),
            float("RadialScale", 1.0),
            float("LengthScale", 1.0)
        ],
        vec![out("Out", V2)],
        Code::lines(
            "let {$}d = {UV} - {Center};\n\
             let {$}radius = length({$}d) * 2.0 * {RadialScale};\n\
             let {$}angle = atan2({$}d.x, {$}d.y) * 1.0 / 6.28 * {LengthScale};\n\
             let {@Out} = vec2<f32>({$}radius, {$}angle);"
        )
    )
    .eval(|a| {
        let d = vec2(&a.inputs[0]) - vec2(&a.inputs[1]);
        let radius = d.length() * 2.0 * a.inputs[2].x();
        // Unity's 6.28, not TAU.
        #[allow(clippy::approx_constant)]
        let angle = d.x.atan2(d.y) * 1.0 / 6.28 * a.inputs[3].x();
        Ok(vec![val2(Vec2::new(radius, angle))])
    }))),
    node!("RadialShear", Uv, [], |_| Ok(NodeSpec::new(
        vec![
            uv(),
            v2p("Center", 0.5, 0.5),
            v2p("Strength", 10.0, 10.0),
            v2p("Offset", 0.0, 0.0)
        ],
        vec![out("Out", V2)],
        Code::lines(
            "let {$}d = {UV} - {Center};\n\
             let {$}d2 = dot({$}d, {$}d);\n\
             let {@Out} = {UV} + vec2<f32>({$}d.y, -{$}d.x) * ({$}d2 * {Strength}) + {Offset};"
        )
    )
    .eval(|a| {
        let (p, c, s, o) = (
            vec2(&a.inputs[0]),
            vec2(&a.inputs[1]),
            vec2(&a.inputs[2]),
            vec2(&a.inputs[3]),
        );
        let d = p - c;
        let d2 = d.dot(d);
        Ok(vec![val2(p + Vec2::new(d.y, -d.x) * (d2 * s) + o)])
    }))),
    node!("Spherize", Uv, [], |_| Ok(NodeSpec::new(
        vec![
            uv(),
            v2p("Center", 0.5, 0.5),
            v2p("Strength", 10.0, 10.0),
            v2p("Offset", 0.0, 0.0)
        ],
        vec![out("Out", V2)],
        Code::lines(
            "let {$}d = {UV} - {Center};\n\
             let {$}d2 = dot({$}d, {$}d);\n\
             let {$}d4 = {$}d2 * {$}d2;\n\
             let {@Out} = {UV} + {$}d * ({$}d4 * {Strength}) + {Offset};"
        )
    )
    .eval(|a| {
        let (p, c, s, o) = (
            vec2(&a.inputs[0]),
            vec2(&a.inputs[1]),
            vec2(&a.inputs[2]),
            vec2(&a.inputs[3]),
        );
        let d = p - c;
        let d2 = d.dot(d);
        Ok(vec![val2(p + d * (d2 * d2 * s) + o)])
    }))),
    node!("Flipbook", Uv, ["invert_x", "invert_y"], |s| {
        let ix = if s.boolean("invert_x", false)? {
            1.0
        } else {
            0.0
        };
        let iy = if s.boolean("invert_y", true)? {
            1.0
        } else {
            0.0
        };
        Ok(NodeSpec::new(
            vec![
                uv(),
                float("Width", 1.0),
                float("Height", 1.0),
                float("Tile", 0.0),
            ],
            vec![out("Out", V2)],
            Code::lines(&format!(
                "let {{$}}invert = vec2<f32>({ix:?}, {iy:?});\n\
                 let {{$}}tile = floor(({{Tile}} + 0.00001) % ({{Width}} * {{Height}}));\n\
                 let {{$}}count = vec2<f32>(1.0, 1.0) / vec2<f32>({{Width}}, {{Height}});\n\
                 let {{$}}base = floor(({{$}}tile + 0.5) * {{$}}count.x);\n\
                 let {{$}}x = abs({{$}}invert.x * {{Width}} - (({{$}}tile - {{Width}} * {{$}}base) + {{$}}invert.x));\n\
                 let {{$}}y = abs({{$}}invert.y * {{Height}} - ({{$}}base + {{$}}invert.y));\n\
                 let {{@Out}} = ({{UV}} + vec2<f32>({{$}}x, {{$}}y)) * {{$}}count;"
            )),
        )
        .eval(move |a| {
            Ok(vec![val2(flipbook(
                vec2(&a.inputs[0]),
                a.inputs[1].x(),
                a.inputs[2].x(),
                a.inputs[3].x(),
                Vec2::new(ix, iy),
            ))])
        }))
    }),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flipbook_tiles() {
        // 4 x 2 sheet, Unity's default Invert Y: tile 0 is the last row (v = 1 / 2 .. 1).
        let o = flipbook(Vec2::ZERO, 4.0, 2.0, 0.0, Vec2::new(0.0, 1.0));
        assert_eq!(o, Vec2::new(0.0, 0.5));
        // Tile 5 without inversion: column 1 of row 1; tile 9 wraps to tile 1.
        let o = flipbook(Vec2::ZERO, 4.0, 2.0, 5.0, Vec2::ZERO);
        assert_eq!(o, Vec2::new(0.25, 0.5));
        let o = flipbook(Vec2::ZERO, 4.0, 2.0, 9.0, Vec2::ZERO);
        assert_eq!(o, Vec2::new(0.25, 0.0));
        // Invert X counts columns from the right.
        let o = flipbook(Vec2::ZERO, 4.0, 2.0, 0.0, Vec2::new(1.0, 0.0));
        assert_eq!(o, Vec2::new(0.75, 0.0));
    }

    #[test]
    fn rotate_quarter_turn() {
        // (1, 0.5) about the centre by 90 degrees: Unity's mul(d, M) gives (x c + y s, -x s + y c).
        let o = rotate_uv(
            Vec2::new(1.0, 0.5),
            Vec2::splat(0.5),
            std::f32::consts::FRAC_PI_2,
        );
        assert!((o - Vec2::new(0.5, 0.0)).length() < 1e-6, "{o}");
    }
}
