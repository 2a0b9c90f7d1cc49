//! Unity's Procedural nodes: Checkerboard, the noise nodes (Gradient Noise, Simple Noise,
//! Voronoi, each with Unity's hash types) and the shapes (Ellipse, Polygon, Rectangle, Rounded
//! Rectangle, Rounded Polygon).
//!
//! Checkerboard and the shapes anti-alias with screen-space derivatives, so they are
//! fragment-only; their CPU references evaluate at a point, where the derivatives of constant
//! inputs are 0 (the hard-edged shape).

use glam::Vec2;

use super::library::{bound, fixed, float, out, vec3p, F, V3};
use super::{Binding, Category, Code, NodeDef, NodeSpec, Settings};
use crate::eval::{fract, gradient_noise, saturate, simple_noise, voronoi};
use crate::types::Value;

pub(super) const GRADIENT_HASHES: &[&str] = &["Deterministic", "LegacyMod"];
pub(super) const SINE_HASHES: &[&str] = &["Deterministic", "LegacySine"];
pub(super) const CLAMP_TYPES: &[&str] = &["Fastest", "Nicest"];

pub(super) static CHOICES: &[(&str, &str, &[&str])] = &[
    ("GradientNoise", "hash_type", GRADIENT_HASHES),
    ("SimpleNoise", "hash_type", SINE_HASHES),
    ("Voronoi", "hash_type", SINE_HASHES),
    ("Rectangle", "mode", CLAMP_TYPES),
];

const DERIVATIVES: &str = "anti-aliases with screen-space derivatives (fwidth)";

fn uv() -> super::PortSpec {
    bound("UV", Binding::Uv0)
}

fn vec2(v: &Value) -> Vec2 {
    let c = v.channels();
    Vec2::new(c[0], *c.get(1).unwrap_or(&0.0))
}

/// The helper suffix of a noise node's hash type.
fn hash_helper(kind: &str, hash: &str) -> &'static str {
    crate::helpers::NOISE_HASHES
        .iter()
        .find(|(k, _)| *k == kind)
        .and_then(|(_, hs)| hs.iter().find(|(h, _)| *h == hash))
        .map(|(_, helper)| *helper)
        .unwrap_or("hash_tchou_2_1")
}

fn noise_node(s: &Settings<'_>, kind: &'static str) -> Result<NodeSpec, String> {
    let options = if kind == "gradient" {
        GRADIENT_HASHES
    } else {
        SINE_HASHES
    };
    let hash = s.choice("hash_type", options, "Deterministic")?;
    let legacy = hash != "Deterministic";
    let helper = hash_helper(kind, hash);
    let name: &'static str = match kind {
        "gradient" => "sg_gradient_noise_",
        "simple" => "sg_simple_noise_",
        _ => "sg_voronoi_",
    };
    let function = crate::helpers::all()
        .iter()
        .map(|h| h.0)
        .find(|n| n.strip_prefix(name) == Some(helper))
        .ok_or_else(|| format!("no helper {name}{helper}"))?;
    Ok(if kind == "voronoi" {
        NodeSpec::new(
            vec![uv(), float("AngleOffset", 2.0), float("CellDensity", 5.0)],
            vec![out("Out", F), out("Cells", F)],
            Code::lines(&format!(
                "let {{$}}v = {function}({{UV}}, {{AngleOffset}}, {{CellDensity}});\n\
                 let {{@Out}} = {{$}}v.x;\n\
                 let {{@Cells}} = {{$}}v.y;"
            )),
        )
        .helpers(&[function])
        .eval(move |a| {
            let (o, c) = voronoi(vec2(&a.inputs[0]), a.inputs[1].x(), a.inputs[2].x(), legacy);
            Ok(vec![Value::Float(o), Value::Float(c)])
        })
    } else {
        let default_scale = if kind == "gradient" { 10.0 } else { 500.0 };
        NodeSpec::new(
            vec![uv(), float("Scale", default_scale)],
            vec![out("Out", F)],
            Code::expr(&format!("{function}({{UV}}, {{Scale}})")),
        )
        .helpers(&[function])
        .eval(move |a| {
            let (p, scale) = (vec2(&a.inputs[0]), a.inputs[1].x());
            Ok(vec![Value::Float(if kind == "gradient" {
                gradient_noise(p, scale, legacy)
            } else {
                simple_noise(p, scale, legacy)
            })])
        })
    })
}

/// Unity's Checkerboard with screen-space derivative lengths `duv` (0 on the CPU).
pub fn checkerboard(uv: Vec2, a: [f32; 3], b: [f32; 3], freq: Vec2, duv: Vec2) -> [f32; 3] {
    let uv = (uv + 0.5) * freq;
    let distance3 = Vec2::new(
        4.0 * (fract(uv.x + 0.25) - 0.5).abs() - 1.0,
        4.0 * (fract(uv.y + 0.25) - 0.5).abs() - 1.0,
    );
    let scale = Vec2::new(0.35 / duv.x, 0.35 / duv.y);
    let limiter = (1.1 - duv.x.max(duv.y)).clamp(0.0, 1.0).sqrt();
    let va = Vec2::new(
        (distance3.x * scale.x).clamp(-1.0, 1.0),
        (distance3.y * scale.y).clamp(-1.0, 1.0),
    );
    let alpha = saturate(0.5 + 0.5 * va.x * va.y * limiter);
    [0, 1, 2].map(|i| a[i] + alpha * (b[i] - a[i]))
}

/// Unity's `saturate(x / fwidth(d))` with a zero derivative: ±inf (saturated to 1 or 0), and
/// NaN for 0 / 0 (undefined after saturate).
fn hard_edge(x: f32) -> f32 {
    saturate(x / 0.0)
}

/// Unity's Polygon distance (before the anti-aliasing).
pub fn polygon_distance(uv: Vec2, sides: f32, width: f32, height: f32) -> f32 {
    let pi = std::f32::consts::PI; // Unity's PI (3.14159265359) as an f32
    let aw = width * (pi / sides).cos();
    let ah = height * (pi / sides).cos();
    let mut p = (uv * 2.0 - Vec2::ONE) / Vec2::new(aw, ah);
    p.y *= -1.0;
    let pcoord = p.x.atan2(p.y);
    let r = 2.0 * pi / sides;
    ((0.5 + pcoord / r).floor() * r - pcoord).cos() * p.length()
}

/// Unity's Rounded Rectangle distance (before the anti-aliasing).
pub fn rounded_rectangle_distance(uv: Vec2, width: f32, height: f32, radius: f32) -> f32 {
    let radius = (radius * 2.0)
        .abs()
        .min(width.abs())
        .min(height.abs())
        .max(1e-5);
    let p = (uv * 2.0 - Vec2::ONE).abs() - Vec2::new(width, height) + Vec2::splat(radius);
    p.max(Vec2::ZERO).length() / radius
}

/// Unity's Rounded Polygon distance (before the anti-aliasing), step by step as Unity's
/// generated code: the UV is folded into one side's wedge, then measured against the side (a
/// straight edge) or, inside the corner's chamfer angle, against the chamfer arc (the law of
/// cosines gives the arc's distance from the centre along the direction).
pub fn rounded_polygon_distance(
    uv: Vec2,
    width: f32,
    height: f32,
    sides: f32,
    roundness: f32,
) -> f32 {
    let pi = std::f32::consts::PI; // Unity's PI (3.14159265359) as an f32
    let half_pi = std::f32::consts::FRAC_PI_2;
    let eps = 1e-6;
    let mut uv = uv * 2.0 - Vec2::ONE;
    uv.x /= width + if width == 0.0 { eps } else { 0.0 };
    uv.y /= height + if height == 0.0 { eps } else { 0.0 };
    let roundness = roundness.clamp(1e-6, 1.0);
    let i_sides = sides.abs().floor();
    let full_angle = 2.0 * pi / i_sides;
    let half_angle = full_angle / 2.0;
    let diagonal = 1.0 / half_angle.cos();
    let chamfer_angle = roundness * half_angle;
    let remaining_angle = half_angle - chamfer_angle;
    let ratio = remaining_angle.tan() / half_angle.tan();
    let chamfer_center = Vec2::new(half_angle.cos(), half_angle.sin()) * ratio * diagonal;
    let dist_a = chamfer_center.length();
    let dist_b = 1.0 - chamfer_center.x;
    let uv = uv * diagonal;
    let radius = uv.length();
    // HLSL's fmod truncates (as Rust's `%`).
    let angle = (uv.y.atan2(uv.x) + half_pi + 2.0 * pi + half_angle) % full_angle;
    let angle = (angle - half_angle).abs();
    let x = angle.cos() * radius;
    let angle_ratio = 1.0 - (angle - remaining_angle) / chamfer_angle;
    let dist_c = (dist_a * dist_a + dist_b * dist_b
        - 2.0 * dist_a * dist_b * (pi - half_angle * angle_ratio).cos())
    .sqrt();
    let zone = if half_angle - angle < chamfer_angle {
        1.0
    } else {
        0.0
    };
    // HLSL's lerp(a, b, t) = a + t * (b - a).
    x + zone * (radius / dist_c - x)
}

pub(super) static NODES: &[NodeDef] = &[
    node!("Checkerboard", Procedural, [], |_| {
        Ok(NodeSpec::new(
        vec![
            uv(),
            vec3p("ColorA", [0.2, 0.2, 0.2]),
            vec3p("ColorB", [0.7, 0.7, 0.7]),
            fixed("Frequency", Value::Vector2([1.0, 1.0]))
        ],
        vec![out("Out", V3)],
        Code::lines(
            "let {$}uv = ({UV} + 0.5) * {Frequency};\n\
             let {$}dx = dpdx({$}uv);\n\
             let {$}dy = dpdy({$}uv);\n\
             // Unity's float4(ddx(uv), ddy(uv)).xz and .yw: each axis's screen-space change.\n\
             let {$}duv = sqrt(vec2<f32>({$}dx.x * {$}dx.x + {$}dy.x * {$}dy.x, {$}dx.y * {$}dx.y + {$}dy.y * {$}dy.y));\n\
             let {$}d3 = 4.0 * abs(fract({$}uv + 0.25) - 0.5) - 1.0;\n\
             let {$}scale = 0.35 / {$}duv;\n\
             let {$}limiter = sqrt(clamp(1.1 - max({$}duv.x, {$}duv.y), 0.0, 1.0));\n\
             let {$}va = clamp({$}d3 * {$}scale, vec2<f32>(-1.0), vec2<f32>(1.0));\n\
             let {$}alpha = saturate(0.5 + 0.5 * {$}va.x * {$}va.y * {$}limiter);\n\
             let {@Out} = mix({ColorA}, {ColorB}, vec3<f32>({$}alpha));"
        )
    )
    .fragment_only(DERIVATIVES)
    .eval(|a| {
        let c = |i: usize| {
            let v = a.inputs[i].channels();
            [v[0], v[1], v[2]]
        };
        Ok(vec![Value::Vector3(checkerboard(
            vec2(&a.inputs[0]),
            c(1),
            c(2),
            vec2(&a.inputs[3]),
            Vec2::ZERO,
        ))])
    }))
    }),
    node!("GradientNoise", Procedural, ["hash_type"], |s| noise_node(
        s, "gradient"
    )),
    node!("SimpleNoise", Procedural, ["hash_type"], |s| noise_node(
        s, "simple"
    )),
    node!("Voronoi", Procedural, ["hash_type"], |s| noise_node(
        s, "voronoi"
    )),
    node!("Ellipse", Procedural, [], |_| Ok(NodeSpec::new(
        vec![uv(), float("Width", 0.5), float("Height", 0.5)],
        vec![out("Out", F)],
        Code::lines(
            "let {$}d = length(({UV} * 2.0 - 1.0) / vec2<f32>({Width}, {Height}));\n\
             let {@Out} = saturate((1.0 - {$}d) / fwidth({$}d));"
        )
    )
    .fragment_only(DERIVATIVES)
    .eval(|a| {
        let p =
            (vec2(&a.inputs[0]) * 2.0 - Vec2::ONE) / Vec2::new(a.inputs[1].x(), a.inputs[2].x());
        Ok(vec![Value::Float(hard_edge(1.0 - p.length()))])
    }))),
    node!("Polygon", Procedural, [], |_| Ok(NodeSpec::new(
        vec![
            uv(),
            float("Sides", 6.0),
            float("Width", 0.5),
            float("Height", 0.5)
        ],
        vec![out("Out", F)],
        Code::lines(
            "let {$}pi = 3.14159265359;\n\
             let {$}aw = {Width} * cos({$}pi / {Sides});\n\
             let {$}ah = {Height} * cos({$}pi / {Sides});\n\
             var {$}p = ({UV} * 2.0 - 1.0) / vec2<f32>({$}aw, {$}ah);\n\
             {$}p.y = -{$}p.y;\n\
             let {$}c = atan2({$}p.x, {$}p.y);\n\
             let {$}r = 2.0 * {$}pi / {Sides};\n\
             let {$}d = cos(floor(0.5 + {$}c / {$}r) * {$}r - {$}c) * length({$}p);\n\
             let {@Out} = saturate((1.0 - {$}d) / fwidth({$}d));"
        )
    )
    .fragment_only(DERIVATIVES)
    .eval(|a| {
        let d = polygon_distance(
            vec2(&a.inputs[0]),
            a.inputs[1].x(),
            a.inputs[2].x(),
            a.inputs[3].x(),
        );
        Ok(vec![Value::Float(hard_edge(1.0 - d))])
    }))),
    node!("Rectangle", Procedural, ["mode"], |s| {
        let nicest = s.choice("mode", CLAMP_TYPES, "Fastest")? == "Nicest";
        // Unity divides by fwidth; a zero derivative (a constant UV, as in node previews of
        // constants) is floored at 1e-30 so the edge itself (d = 0) is inside (1) instead of
        // 0 / 0, whose value after saturate differs between GPUs.
        let code = if nicest {
            "let {$}uv = {UV} * 2.0 - 1.0;\n\
             let {$}w = vec2<f32>({Width}, {Height});\n\
             let {$}f = clamp(fwidth({$}uv), vec2<f32>(1e-30), vec2<f32>(0.5));\n\
             let {$}k = 1.0 / {$}f;\n\
             var {$}o = saturate(0.5 + {$}k * ({$}w - abs({$}uv)));\n\
             {$}o = min({$}o, {$}k * {$}w * 2.0);\n\
             let {@Out} = {$}o.x * {$}o.y;"
        } else {
            "var {$}d = abs({UV} * 2.0 - 1.0) - vec2<f32>({Width}, {Height});\n\
             {$}d = saturate(1.0 - {$}d / max(fwidth({$}d), vec2<f32>(1e-30)));\n\
             let {@Out} = min({$}d.x, {$}d.y);"
        };
        Ok(NodeSpec::new(
            vec![uv(), float("Width", 0.5), float("Height", 0.5)],
            vec![out("Out", F)],
            Code::lines(code),
        )
        .fragment_only(DERIVATIVES)
        .eval(move |a| {
            let p = vec2(&a.inputs[0]) * 2.0 - Vec2::ONE;
            let w = Vec2::new(a.inputs[1].x(), a.inputs[2].x());
            Ok(vec![Value::Float(if nicest {
                // k = 1 / 1e-30 (the floored zero derivative).
                let k = 1e30_f32;
                let o = |x: f32, wi: f32| saturate(0.5 + k * (wi - x.abs())).min(k * wi * 2.0);
                o(p.x, w.x) * o(p.y, w.y)
            } else {
                let d = p.abs() - w;
                let e = |x: f32| saturate(1.0 - x / 1e-30);
                e(d.x).min(e(d.y))
            })])
        }))
    }),
    node!("RoundedRectangle", Procedural, [], |_| {
        Ok(NodeSpec::new(
        vec![
            uv(),
            float("Width", 0.5),
            float("Height", 0.5),
            float("Radius", 0.1)
        ],
        vec![out("Out", F)],
        Code::lines(
            "let {$}radius = max(min(min(abs({Radius} * 2.0), abs({Width})), abs({Height})), 1e-5);\n\
             let {$}uv = abs({UV} * 2.0 - 1.0) - vec2<f32>({Width}, {Height}) + {$}radius;\n\
             let {$}d = length(max(vec2<f32>(0.0), {$}uv)) / {$}radius;\n\
             let {@Out} = saturate((1.0 - {$}d) / fwidth({$}d));"
        )
    )
    .fragment_only(DERIVATIVES)
    .eval(|a| {
        let d = rounded_rectangle_distance(
            vec2(&a.inputs[0]),
            a.inputs[1].x(),
            a.inputs[2].x(),
            a.inputs[3].x(),
        );
        Ok(vec![Value::Float(hard_edge(1.0 - d))])
    }))
    }),
    node!("RoundedPolygon", Procedural, [], |_| {
        Ok(NodeSpec::new(
        vec![
            uv(),
            float("Width", 0.5),
            float("Height", 0.5),
            float("Sides", 5.0),
            float("Roundness", 0.3)
        ],
        vec![out("Out", F)],
        Code::lines(
            "let {$}pi = 3.14159265359;\n\
             let {$}half_pi = 1.57079632679;\n\
             var {$}uv = {UV} * 2.0 - 1.0;\n\
             {$}uv.x = {$}uv.x / ({Width} + select(0.0, 1e-6, {Width} == 0.0));\n\
             {$}uv.y = {$}uv.y / ({Height} + select(0.0, 1e-6, {Height} == 0.0));\n\
             let {$}roundness = clamp({Roundness}, 1e-6, 1.0);\n\
             let {$}full = 2.0 * {$}pi / floor(abs({Sides}));\n\
             let {$}half = {$}full / 2.0;\n\
             let {$}diagonal = 1.0 / cos({$}half);\n\
             let {$}chamfer = {$}roundness * {$}half;\n\
             let {$}remaining = {$}half - {$}chamfer;\n\
             let {$}ratio = tan({$}remaining) / tan({$}half);\n\
             let {$}centre = vec2<f32>(cos({$}half), sin({$}half)) * {$}ratio * {$}diagonal;\n\
             let {$}dist_a = length({$}centre);\n\
             let {$}dist_b = 1.0 - {$}centre.x;\n\
             {$}uv = {$}uv * {$}diagonal;\n\
             let {$}radius = length({$}uv);\n\
             // HLSL's fmod truncates, as WGSL's float %.\n\
             let {$}a = abs((atan2({$}uv.y, {$}uv.x) + {$}half_pi + 2.0 * {$}pi + {$}half) % {$}full - {$}half);\n\
             let {$}x = cos({$}a) * {$}radius;\n\
             let {$}angle_ratio = 1.0 - ({$}a - {$}remaining) / {$}chamfer;\n\
             let {$}dist_c = sqrt({$}dist_a * {$}dist_a + {$}dist_b * {$}dist_b - 2.0 * {$}dist_a * {$}dist_b * cos({$}pi - {$}half * {$}angle_ratio));\n\
             let {$}zone = select(0.0, 1.0, {$}half - {$}a < {$}chamfer);\n\
             // HLSL's lerp(a, b, t) = a + t * (b - a).\n\
             let {$}d = {$}x + {$}zone * ({$}radius / {$}dist_c - {$}x);\n\
             let {@Out} = saturate((1.0 - {$}d) / fwidth({$}d));"
        )
    )
    .fragment_only(DERIVATIVES)
    .eval(|a| {
        let d = rounded_polygon_distance(
            vec2(&a.inputs[0]),
            a.inputs[1].x(),
            a.inputs[2].x(),
            a.inputs[3].x(),
            a.inputs[4].x(),
        );
        Ok(vec![Value::Float(hard_edge(1.0 - d))])
    }))
    }),
];
