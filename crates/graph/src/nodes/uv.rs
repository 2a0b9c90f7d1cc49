//! Unity's UV nodes: Tiling And Offset, Rotate, Twirl, Polar Coordinates, Radial Shear,
//! Spherize, Flipbook. Each is Unity's formula applied to Penumbra's UVs as they are (v runs
//! down; see docs/nodes.md for what that mirrors).

use glam::Vec2;

use super::library::{bound, fixed, float, out, V2};
use super::math::ANGLE_UNITS;
use super::{Binding, Category, Code, NodeDef, NodeSpec};
use crate::types::Value;

pub(super) static CHOICES: &[(&str, &str, &[&str])] = &[("Rotate", "unit", ANGLE_UNITS)];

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
