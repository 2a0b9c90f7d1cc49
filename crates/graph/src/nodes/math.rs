//! Math nodes beyond the basic arithmetic of `library.rs`: trigonometry, hyperbolic functions,
//! rounding, random, waves and vector math (Unity's Math/Advanced, Math/Round,
//! Math/Trigonometry, Math/Wave, Math/Vector and Math/Range pages).

use glam::{Mat3, Vec3};

use super::library::{binary, dot_values, dout, dynv, fixed, float, out, unary, vec3p, F, V3};
use super::{Category, Code, NodeDef, NodeSpec};
use crate::eval::{fract, map1, map2, saturate, v3, val3};
use crate::types::{Value, ValueType};

pub(super) const ANGLE_UNITS: &[&str] = &["Radians", "Degrees"];
pub(super) const REFRACT_MODES: &[&str] = &["Safe", "CriticalAngle"];
pub(super) const MATRIX_AXES: &[&str] = &["Row", "Column"];

pub(super) static CHOICES: &[(&str, &str, &[&str])] = &[
    ("RotateAboutAxis", "unit", ANGLE_UNITS),
    ("Refract", "mode", REFRACT_MODES),
    ("MatrixConstruction", "axis", MATRIX_AXES),
    ("MatrixSplit", "axis", MATRIX_AXES),
];

const M4: ValueType = ValueType::Matrix4;

fn identity4() -> Value {
    Value::Matrix4(glam::Mat4::IDENTITY.to_cols_array_2d())
}

fn mat4(v: &Value) -> glam::Mat4 {
    match v {
        Value::Matrix4(m) => glam::Mat4::from_cols_array_2d(m),
        _ => glam::Mat4::IDENTITY,
    }
}

fn vec4v(v: &Value) -> glam::Vec4 {
    let c = v.channels();
    glam::Vec4::new(c[0], c[1], c[2], c[3])
}

/// HLSL sign: -1, 0 or 1 (0 for ±0).
pub fn sign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Unity's Random Range hash: `frac(sin(dot(seed, (12.9898, 78.233))) * 43758.5453)`.
// Unity's literal, digit for digit (its f32 is what Unity's shader gets).
#[allow(clippy::excessive_precision)]
pub fn random_range_hash(seed: [f32; 2]) -> f32 {
    fract((seed[0] * 12.9898 + seed[1] * 78.233).sin() * 43758.5453)
}

// Unity's literal, digit for digit (its f32 is what Unity's shader gets).
#[allow(clippy::excessive_precision)]
fn noise_sine_wave(x: f32, min: f32, max: f32) -> f32 {
    let sin_in = x.sin();
    let sin_offset = (x + 1.0).sin();
    let r = fract(((sin_in - sin_offset) * (12.9898 + 78.233)).sin() * 43758.5453);
    sin_in + (min * (1.0 - r) + max * r)
}

/// Unity's Rotate About Axis matrix (rows as HLSL's initializer list), for a normalized axis.
pub fn rotate_about_axis(v: Vec3, axis: Vec3, radians: f32) -> Vec3 {
    let (s, c) = radians.sin_cos();
    let t = 1.0 - c;
    let a = axis.normalize();
    let rows = [
        Vec3::new(
            t * a.x * a.x + c,
            t * a.x * a.y - a.z * s,
            t * a.z * a.x + a.y * s,
        ),
        Vec3::new(
            t * a.x * a.y + a.z * s,
            t * a.y * a.y + c,
            t * a.y * a.z - a.x * s,
        ),
        Vec3::new(
            t * a.z * a.x - a.y * s,
            t * a.y * a.z + a.x * s,
            t * a.z * a.z + c,
        ),
    ];
    Mat3::from_cols(rows[0], rows[1], rows[2]).transpose() * v
}

/// Unity's Refract: eta = max(IORSource, 1) / max(IORMedium, 1) (as Unity clamps), k = 1 −
/// eta² (1 − (N·I)²); Safe: `eta I − (eta N·I + sqrt(max(k, 0))) N`; CriticalAngle: the same
/// with sqrt(k), or the reflection past the critical angle (k < 0).
pub fn refract(i: Vec3, n: Vec3, source: f32, medium: f32, safe: bool) -> Vec3 {
    let eta = source.max(1.0) / medium.max(1.0);
    let cos0 = i.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos0 * cos0);
    if safe {
        eta * i - (eta * cos0 + k.max(0.0).sqrt()) * n
    } else if k >= 0.0 {
        eta * i - (eta * cos0 + k.sqrt()) * n
    } else {
        i - 2.0 * n.dot(i) * n
    }
}

fn projection_of(a: &Value, b: &Value) -> Value {
    let s = dot_values(a, b) / dot_values(b, b);
    map1(b, |x| x * s)
}

pub(super) static NODES: &[NodeDef] = &[
    // ---- Math/Matrix (matrix3 inputs promote to matrix4 with a 1 at w, so their determinant
    // and their 3 x 3 part are unchanged)
    node!("MatrixConstruction", Math, ["axis"], |s| {
        let row = s.choice("axis", MATRIX_AXES, "Row")? == "Row";
        let ports = (0..4)
            .map(|i| {
                let mut v = [0.0; 4];
                v[i] = 1.0;
                fixed(&format!("M{i}"), Value::Vector4(v))
            })
            .collect();
        let (m4, m3, m2) = if row {
            (
                "transpose(mat4x4<f32>({M0}, {M1}, {M2}, {M3}))",
                "transpose(mat3x3<f32>({M0}.xyz, {M1}.xyz, {M2}.xyz))",
                "transpose(mat2x2<f32>({M0}.xy, {M1}.xy))",
            )
        } else {
            (
                "mat4x4<f32>({M0}, {M1}, {M2}, {M3})",
                "mat3x3<f32>({M0}.xyz, {M1}.xyz, {M2}.xyz)",
                "mat2x2<f32>({M0}.xy, {M1}.xy)",
            )
        };
        Ok(NodeSpec::new(
            ports,
            vec![
                out("4x4", M4),
                out("3x3", ValueType::Matrix3),
                out("2x2", ValueType::Matrix2),
            ],
            Code::exprs(&[m4, m3, m2]),
        )
        .eval(move |a| {
            let v: Vec<glam::Vec4> = a.inputs.iter().map(vec4v).collect();
            let m = glam::Mat4::from_cols(v[0], v[1], v[2], v[3]);
            let m = if row { m.transpose() } else { m };
            let m4 = Value::Matrix4(m.to_cols_array_2d());
            // The upper-left parts (the inputs' leading channels, as Unity's constructors).
            Ok(vec![
                m4,
                m4.convert(ValueType::Matrix3).unwrap_or(m4),
                m4.convert(ValueType::Matrix2).unwrap_or(m4),
            ])
        }))
    }),
    node!("MatrixSplit", Math, ["axis"], |s| {
        let row = s.choice("axis", MATRIX_AXES, "Row")? == "Row";
        let exprs: Vec<String> = (0..4)
            .map(|i| {
                if row {
                    format!("transpose({{In}})[{i}]")
                } else {
                    format!("{{In}}[{i}]")
                }
            })
            .collect();
        let refs: Vec<&str> = exprs.iter().map(String::as_str).collect();
        Ok(NodeSpec::new(
            vec![fixed("In", identity4())],
            (0..4)
                .map(|i| out(&format!("M{i}"), super::library::V4))
                .collect(),
            Code::exprs(&refs),
        )
        .eval(move |a| {
            let m = mat4(&a.inputs[0]);
            let m = if row { m.transpose() } else { m };
            Ok((0..4)
                .map(|i| Value::Vector4(m.col(i).to_array()))
                .collect())
        }))
    }),
    node!("MatrixDeterminant", Math, [], |_| Ok(NodeSpec::new(
        vec![fixed("In", identity4())],
        vec![out("Out", F)],
        Code::expr("determinant({In})")
    )
    .eval(|a| Ok(vec![Value::Float(
        mat4(&a.inputs[0]).determinant()
    )])))),
    node!("MatrixTranspose", Math, [], |_| Ok(NodeSpec::new(
        vec![fixed("In", identity4())],
        vec![out("Out", M4)],
        Code::expr("transpose({In})")
    )
    .eval(|a| Ok(vec![Value::Matrix4(
        mat4(&a.inputs[0]).transpose().to_cols_array_2d()
    )])))),
    node!("Arccosine", Math, [], |_| Ok(unary(
        "acos({In})",
        f32::acos
    ))),
    node!("Arcsine", Math, [], |_| Ok(unary("asin({In})", f32::asin))),
    node!("Arctangent", Math, [], |_| Ok(unary(
        "atan({In})",
        f32::atan
    ))),
    node!("Arctangent2", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 0.0),
        "atan2({A}, {B})",
        f32::atan2
    ))),
    node!("Tangent", Math, [], |_| Ok(unary("tan({In})", f32::tan))),
    node!("HyperbolicCosine", Math, [], |_| Ok(unary(
        "cosh({In})",
        f32::cosh
    ))),
    node!("HyperbolicSine", Math, [], |_| Ok(unary(
        "sinh({In})",
        f32::sinh
    ))),
    node!("HyperbolicTangent", Math, [], |_| Ok(unary(
        "tanh({In})",
        f32::tanh
    ))),
    node!("DegreesToRadians", Math, [], |_| Ok(unary(
        "radians({In})",
        f32::to_radians
    ))),
    node!("RadiansToDegrees", Math, [], |_| Ok(unary(
        "degrees({In})",
        f32::to_degrees
    ))),
    node!("Sign", Math, [], |_| Ok(unary("sign({In})", sign))),
    node!("Truncate", Math, [], |_| Ok(unary(
        "trunc({In})",
        f32::trunc
    ))),
    node!("ReciprocalSquareRoot", Math, [], |_| Ok(unary(
        "inverseSqrt({In})",
        |x| 1.0 / x.sqrt()
    ))),
    node!("RandomRange", Math, [], |_| Ok(NodeSpec::new(
        vec![
            fixed("Seed", Value::Vector2([0.0, 0.0])),
            float("Min", 0.0),
            float("Max", 1.0)
        ],
        vec![out("Out", F)],
        Code::lines(
            "let {$}r = fract(sin(dot({Seed}, vec2<f32>(12.9898, 78.233))) * 43758.5453);\n\
             let {@Out} = mix({Min}, {Max}, {$}r);"
        )
    )
    .eval(|a| {
        let s = a.inputs[0].channels();
        let r = random_range_hash([s[0], s[1]]);
        let (lo, hi) = (a.inputs[1].x(), a.inputs[2].x());
        Ok(vec![Value::Float(lo * (1.0 - r) + hi * r)])
    }))),
    // ---- Math/Wave
    node!("NoiseSineWave", Math, [], |_| Ok(NodeSpec::new(
        vec![
            dynv("In", 0.0),
            fixed("MinMax", Value::Vector2([-0.5, 0.5]))
        ],
        vec![dout("Out")],
        Code::lines(
            "let {$}s = sin({In});\n\
             let {$}so = sin({In} + 1.0);\n\
             let {$}r = fract(sin(({$}s - {$}so) * (12.9898 + 78.233)) * 43758.5453);\n\
             let {@Out} = {$}s + mix({:T}({MinMax}.x), {:T}({MinMax}.y), {$}r);"
        )
    )
    .eval(|a| {
        let mm = a.inputs[1].channels();
        Ok(vec![map1(&a.inputs[0], |x| {
            noise_sine_wave(x, mm[0], mm[1])
        })])
    }))),
    node!("SawtoothWave", Math, [], |_| Ok(unary(
        "2.0 * ({In} - floor(0.5 + {In}))",
        |x| 2.0 * (x - (0.5 + x).floor())
    ))),
    node!("SquareWave", Math, [], |_| Ok(unary(
        "1.0 - 2.0 * round(fract({In}))",
        |x| 1.0 - 2.0 * fract(x).round_ties_even()
    ))),
    node!("TriangleWave", Math, [], |_| Ok(unary(
        "2.0 * abs(2.0 * ({In} - floor(0.5 + {In}))) - 1.0",
        |x| 2.0 * (2.0 * (x - (0.5 + x).floor())).abs() - 1.0
    ))),
    // ---- Math/Vector
    node!("Projection", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("A", 0.0), dynv("B", 1.0)],
        vec![dout("Out")],
        Code::Exprs(std::sync::Arc::new(|ty| Ok(vec![if ty == F {
            "{B} * ({A} * {B}) / ({B} * {B})".to_string()
        } else {
            "{B} * dot({A}, {B}) / dot({B}, {B})".to_string()
        }])))
    )
    .eval(|a| Ok(vec![projection_of(&a.inputs[0], &a.inputs[1])])))),
    node!("Rejection", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("A", 0.0), dynv("B", 1.0)],
        vec![dout("Out")],
        Code::Exprs(std::sync::Arc::new(|ty| Ok(vec![if ty == F {
            "{A} - {B} * ({A} * {B}) / ({B} * {B})".to_string()
        } else {
            "{A} - {B} * dot({A}, {B}) / dot({B}, {B})".to_string()
        }])))
    )
    .eval(|a| {
        let p = projection_of(&a.inputs[0], &a.inputs[1]);
        Ok(vec![map2(&a.inputs[0], &p, |x, y| x - y)])
    }))),
    node!("SphereMask", Math, [], |_| Ok(NodeSpec::new(
        vec![
            dynv("Coords", 0.0),
            dynv("Center", 0.5),
            float("Radius", 0.1),
            float("Hardness", 0.8)
        ],
        vec![dout("Out")],
        Code::expr(
            "{:T}(1.0 - saturate((distance({Coords}, {Center}) - {Radius}) / (1.0 - {Hardness})))"
        )
    )
    .eval(|a| {
        let d = map2(&a.inputs[0], &a.inputs[1], |x, y| x - y);
        let dist = dot_values(&d, &d).sqrt();
        let m = 1.0 - saturate((dist - a.inputs[2].x()) / (1.0 - a.inputs[3].x()));
        Ok(vec![map1(&a.inputs[0], |_| m)])
    }))),
    node!("RotateAboutAxis", Math, ["unit"], |s| {
        let degrees = s.choice("unit", ANGLE_UNITS, "Radians")? == "Degrees";
        let angle = if degrees {
            "radians({Rotation})"
        } else {
            "{Rotation}"
        };
        Ok(NodeSpec::new(
            vec![
                vec3p("In", [0.0; 3]),
                vec3p("Axis", [0.0, 1.0, 0.0]),
                float("Rotation", 0.0),
            ],
            vec![out("Out", V3)],
            Code::lines(&format!(
                "let {{$}}s = sin({angle});\n\
                 let {{$}}c = cos({angle});\n\
                 let {{$}}t = 1.0 - {{$}}c;\n\
                 let {{$}}a = normalize({{Axis}});\n\
                 // HLSL's initializer list gives rows; WGSL's constructor takes columns.\n\
                 let {{$}}m = transpose(mat3x3<f32>(\n\
                 {{$}}t * {{$}}a.x * {{$}}a.x + {{$}}c, {{$}}t * {{$}}a.x * {{$}}a.y - {{$}}a.z * {{$}}s, {{$}}t * {{$}}a.z * {{$}}a.x + {{$}}a.y * {{$}}s,\n\
                 {{$}}t * {{$}}a.x * {{$}}a.y + {{$}}a.z * {{$}}s, {{$}}t * {{$}}a.y * {{$}}a.y + {{$}}c, {{$}}t * {{$}}a.y * {{$}}a.z - {{$}}a.x * {{$}}s,\n\
                 {{$}}t * {{$}}a.z * {{$}}a.x - {{$}}a.y * {{$}}s, {{$}}t * {{$}}a.y * {{$}}a.z + {{$}}a.x * {{$}}s, {{$}}t * {{$}}a.z * {{$}}a.z + {{$}}c));\n\
                 let {{@Out}} = {{$}}m * {{In}};"
            )),
        )
        .eval(move |a| {
            let r = a.inputs[2].x();
            let r = if degrees { r.to_radians() } else { r };
            Ok(vec![val3(rotate_about_axis(
                v3(&a.inputs[0]),
                v3(&a.inputs[1]),
                r,
            ))])
        }))
    }),
    node!("Refract", Math, ["mode"], |s| {
        let safe = s.choice("mode", REFRACT_MODES, "Safe")? == "Safe";
        let tail = if safe {
            "let {@Refracted} = {$}eta * {Incident} - ({$}eta * {$}cos0 + sqrt(max({$}k, 0.0))) * {Normal};"
        } else {
            "let {@Refracted} = select(reflect({Incident}, {Normal}), {$}eta * {Incident} - ({$}eta * {$}cos0 + sqrt(max({$}k, 0.0))) * {Normal}, {$}k >= 0.0);"
        };
        Ok(NodeSpec::new(
            vec![
                vec3p("Incident", [0.0; 3]),
                vec3p("Normal", [0.0, 1.0, 0.0]),
                float("IORSource", 1.0),
                float("IORMedium", 1.0),
            ],
            vec![out("Refracted", V3)],
            Code::lines(&format!(
                "let {{$}}eta = max({{IORSource}}, 1.0) / max({{IORMedium}}, 1.0);\n\
                 let {{$}}cos0 = dot({{Incident}}, {{Normal}});\n\
                 let {{$}}k = 1.0 - {{$}}eta * {{$}}eta * (1.0 - {{$}}cos0 * {{$}}cos0);\n{tail}"
            )),
        )
        .eval(move |a| {
            Ok(vec![val3(refract(
                v3(&a.inputs[0]),
                v3(&a.inputs[1]),
                a.inputs[2].x(),
                a.inputs[3].x(),
                safe,
            ))])
        }))
    }),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_about_axis_is_counter_clockwise_about_the_axis() {
        // 90 degrees about +Z takes +X to +Y (right-handed).
        let r = rotate_about_axis(Vec3::X, Vec3::Z * 3.0, std::f32::consts::FRAC_PI_2);
        assert!((r - Vec3::Y).length() < 1e-6, "{r}");
    }

    #[test]
    fn refract_past_the_critical_angle() {
        // From glass (1.5) into air (1): a grazing ray reflects (CriticalAngle); Safe clamps k
        // to 0, leaving eta I - eta (N.I) N (the tangential part, scaled).
        let i = Vec3::new(1.0, -0.1, 0.0).normalize();
        let n = Vec3::Y;
        let s = refract(i, n, 1.5, 1.0, true);
        assert!((s - Vec3::new(1.5 * i.x, 0.0, 0.0)).length() < 1e-6, "{s}");
        let r = refract(i, n, 1.5, 1.0, false);
        assert!((r - Vec3::new(i.x, -i.y, 0.0)).length() < 1e-6);
        // Equal indices pass straight through.
        let s = refract(i, n, 1.0, 1.0, true);
        assert!((s - i).length() < 1e-6, "{s}");
    }
}
