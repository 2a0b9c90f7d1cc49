//! The graph's data types, constant values, and Shader Graph's conversion rules.
//!
//! Rules (Unity Shader Graph's "Data Types" page and `AdaptNodeOutput`):
//!
//! - **Truncation**: a wider vector into a narrower port keeps its first channels (vector4 to
//!   vector3 takes xyz; any vector to float takes x).
//! - **Promotion**: a float into a vector port fills every channel; a narrower vector is padded
//!   with the missing channels of (0, 0, 0, 1): vector2 to vector3 is (x, y, 0), vector2 to vector4
//!   is (x, y, 0, 1), vector3 to vector4 is (x, y, z, 1).
//! - **Dynamic vectors**: all dynamic-vector ports of a node take one type: the *lowest* dimension
//!   among the connected inputs, ignoring floats (which promote), so vector4 and vector3 inputs
//!   resolve to vector3 and the vector4 is truncated; only floats (or nothing) resolve to float.
//!   Unconnected inputs with an explicit constant count like a connection of the constant's width.
//! - Matrices convert between sizes (a larger into a smaller takes the upper-left part: matrix4
//!   to matrix3 takes the upper-left 3x3; a smaller into a larger pads with the identity); booleans, textures and samplers only connect to their own
//!   type.

use std::fmt;

/// A port or value type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ValueType {
    /// `f32` (Unity's Float / Vector 1).
    Float,
    /// `vec2<f32>`.
    Vector2,
    /// `vec3<f32>`.
    Vector3,
    /// `vec4<f32>`.
    Vector4,
    /// `mat2x2<f32>`.
    Matrix2,
    /// `mat3x3<f32>`.
    Matrix3,
    /// `mat4x4<f32>`.
    Matrix4,
    /// `bool`.
    Boolean,
    /// Unity's Gradient: up to 8 colour and 8 alpha keys and a blend mode, a compile-time
    /// constant (the `sg_gradient` WGSL struct).
    Gradient,
    /// `texture_2d<f32>` (carries its own sampler, `sampler` + reference, as a default).
    Texture2D,
    /// `texture_cube<f32>` (Unity's Cubemap; carries its own sampler, as Texture2D).
    Cubemap,
    /// `sampler`.
    Sampler,
}

impl ValueType {
    /// Every type, in file-name order.
    pub const ALL: [ValueType; 12] = [
        ValueType::Float,
        ValueType::Vector2,
        ValueType::Vector3,
        ValueType::Vector4,
        ValueType::Matrix2,
        ValueType::Matrix3,
        ValueType::Matrix4,
        ValueType::Boolean,
        ValueType::Gradient,
        ValueType::Texture2D,
        ValueType::Cubemap,
        ValueType::Sampler,
    ];

    /// The name used in graph files (`vector3`).
    pub fn name(self) -> &'static str {
        match self {
            ValueType::Float => "float",
            ValueType::Vector2 => "vector2",
            ValueType::Vector3 => "vector3",
            ValueType::Vector4 => "vector4",
            ValueType::Matrix2 => "matrix2",
            ValueType::Matrix3 => "matrix3",
            ValueType::Matrix4 => "matrix4",
            ValueType::Boolean => "boolean",
            ValueType::Gradient => "gradient",
            ValueType::Texture2D => "texture2d",
            ValueType::Cubemap => "cubemap",
            ValueType::Sampler => "sampler",
        }
    }

    /// Parses a file name (`vector3`; `vector1` is accepted for float, `color` for vector4).
    pub fn parse(name: &str) -> Option<ValueType> {
        Some(match name {
            "float" | "vector1" => ValueType::Float,
            "vector2" => ValueType::Vector2,
            "vector3" => ValueType::Vector3,
            "vector4" | "color" => ValueType::Vector4,
            "matrix2" => ValueType::Matrix2,
            "matrix3" => ValueType::Matrix3,
            "matrix4" => ValueType::Matrix4,
            "boolean" | "bool" => ValueType::Boolean,
            "gradient" => ValueType::Gradient,
            "texture2d" => ValueType::Texture2D,
            "cubemap" => ValueType::Cubemap,
            "sampler" => ValueType::Sampler,
            _ => return None,
        })
    }

    /// The WGSL type.
    pub fn wgsl(self) -> &'static str {
        match self {
            ValueType::Float => "f32",
            ValueType::Vector2 => "vec2<f32>",
            ValueType::Vector3 => "vec3<f32>",
            ValueType::Vector4 => "vec4<f32>",
            ValueType::Matrix2 => "mat2x2<f32>",
            ValueType::Matrix3 => "mat3x3<f32>",
            ValueType::Matrix4 => "mat4x4<f32>",
            ValueType::Boolean => "bool",
            ValueType::Gradient => "sg_gradient",
            ValueType::Texture2D => "texture_2d<f32>",
            ValueType::Cubemap => "texture_cube<f32>",
            ValueType::Sampler => "sampler",
        }
    }

    /// Channel count of a float or vector, else `None`.
    pub fn width(self) -> Option<usize> {
        match self {
            ValueType::Float => Some(1),
            ValueType::Vector2 => Some(2),
            ValueType::Vector3 => Some(3),
            ValueType::Vector4 => Some(4),
            _ => None,
        }
    }

    /// The float or vector type with `width` channels (1 to 4).
    pub fn vector(width: usize) -> ValueType {
        match width {
            1 => ValueType::Float,
            2 => ValueType::Vector2,
            3 => ValueType::Vector3,
            _ => ValueType::Vector4,
        }
    }

    /// Float or vector.
    pub fn is_vector(self) -> bool {
        self.width().is_some()
    }

    /// Matrix2, Matrix3 or Matrix4.
    pub fn is_matrix(self) -> bool {
        matches!(
            self,
            ValueType::Matrix2 | ValueType::Matrix3 | ValueType::Matrix4
        )
    }

    /// A matrix's rows (and columns): 2, 3 or 4; `None` for other types.
    pub fn matrix_dim(self) -> Option<usize> {
        match self {
            ValueType::Matrix2 => Some(2),
            ValueType::Matrix3 => Some(3),
            ValueType::Matrix4 => Some(4),
            _ => None,
        }
    }

    /// The square matrix type with `dim` rows (2 to 4).
    pub fn matrix(dim: usize) -> ValueType {
        match dim {
            2 => ValueType::Matrix2,
            3 => ValueType::Matrix3,
            _ => ValueType::Matrix4,
        }
    }

    /// Texture or sampler: handle types, which WGSL cannot store in `let`s.
    pub fn is_handle(self) -> bool {
        matches!(
            self,
            ValueType::Texture2D | ValueType::Cubemap | ValueType::Sampler
        )
    }

    /// A texture type (2D or cube): a handle that carries its own sampler, `_ST` and
    /// `_TexelSize`.
    pub fn is_texture(self) -> bool {
        matches!(self, ValueType::Texture2D | ValueType::Cubemap)
    }

    /// Whether a value of type `self` may connect to a port of type `to`.
    pub fn converts_to(self, to: ValueType) -> bool {
        self == to || (self.is_vector() && to.is_vector()) || (self.is_matrix() && to.is_matrix())
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Converts the WGSL expression `expr` of type `from` to type `to` (see the module docs).
/// `None` when the types do not convert.
pub fn convert_expr(expr: &str, from: ValueType, to: ValueType) -> Option<String> {
    use ValueType::*;
    if from == to {
        return Some(expr.to_string());
    }
    Some(match (from, to) {
        (Float, Vector2 | Vector3 | Vector4) => format!("{}({expr})", to.wgsl()),
        (Vector2 | Vector3 | Vector4, Float) => format!("({expr}).x"),
        (Vector3 | Vector4, Vector2) => format!("({expr}).xy"),
        (Vector4, Vector3) => format!("({expr}).xyz"),
        (Vector2, Vector3) => format!("vec3<f32>({expr}, 0.0)"),
        (Vector2, Vector4) => format!("vec4<f32>({expr}, 0.0, 1.0)"),
        (Vector3, Vector4) => format!("vec4<f32>({expr}, 1.0)"),
        (Matrix2 | Matrix3 | Matrix4, Matrix2 | Matrix3 | Matrix4) => {
            let (n, m) = (from.matrix_dim()?, to.matrix_dim()?);
            let column = |c: usize| {
                if c >= n {
                    // An identity column.
                    let mut unit = vec!["0.0"; m];
                    unit[c] = "1.0";
                    format!("vec{m}<f32>({})", unit.join(", "))
                } else if n > m {
                    format!("({expr})[{c}].{}", &"xyzw"[..m])
                } else if n == m {
                    format!("({expr})[{c}]")
                } else {
                    let zeros = vec!["0.0"; m - n].join(", ");
                    format!("vec{m}<f32>(({expr})[{c}], {zeros})")
                }
            };
            format!(
                "{}({})",
                to.wgsl(),
                (0..m).map(column).collect::<Vec<_>>().join(", ")
            )
        }
        _ => return None,
    })
}

/// Shader Graph's dynamic-vector resolution: the lowest width among `inputs` that is not a float,
/// or float when every input is a float or there are none. `Err` names the first input that
/// is not a float or vector.
pub fn resolve_dynamic_vector(inputs: &[ValueType]) -> Result<ValueType, ValueType> {
    if let Some(bad) = inputs.iter().find(|t| !t.is_vector()) {
        return Err(*bad);
    }
    Ok(inputs
        .iter()
        .filter_map(|t| t.width())
        .filter(|w| *w > 1)
        .min()
        .map(ValueType::vector)
        .unwrap_or(ValueType::Float))
}

/// A constant value. Matrices are stored as columns (WGSL's layout); graph files write them as
/// rows, as Unity's matrix fields show them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A float.
    Float(f32),
    /// A vector2.
    Vector2([f32; 2]),
    /// A vector3.
    Vector3([f32; 3]),
    /// A vector4.
    Vector4([f32; 4]),
    /// A 2x2 matrix, as two columns.
    Matrix2([[f32; 2]; 2]),
    /// A 3x3 matrix, as three columns.
    Matrix3([[f32; 3]; 3]),
    /// A 4x4 matrix, as four columns.
    Matrix4([[f32; 4]; 4]),
    /// A boolean.
    Boolean(bool),
    /// A gradient.
    Gradient(Gradient),
}

/// The most colour keys, and the most alpha keys, of a gradient (Unity's limit).
pub const GRADIENT_MAX_KEYS: usize = 8;

/// Unity's Gradient value: colour keys (linear r, g, b and time) and alpha keys (alpha and
/// time), each 1 to 8 sorted by time, and the mode. Unused key slots are 0, as in Unity's
/// generated `NewGradient(...)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient {
    /// Fixed mode (each key's value holds until the next key) rather than Blend.
    pub fixed: bool,
    /// Colour keys: (r, g, b, time).
    pub colors: [[f32; 4]; GRADIENT_MAX_KEYS],
    /// How many colour keys are used.
    pub color_count: usize,
    /// Alpha keys: (alpha, time).
    pub alphas: [[f32; 2]; GRADIENT_MAX_KEYS],
    /// How many alpha keys are used.
    pub alpha_count: usize,
}

impl Default for Gradient {
    /// The Gradient node's default: white at time 0 to black at time 1, alpha 1, Blend.
    fn default() -> Gradient {
        let mut colors = [[0.0; 4]; GRADIENT_MAX_KEYS];
        colors[0] = [1.0, 1.0, 1.0, 0.0];
        colors[1] = [0.0, 0.0, 0.0, 1.0];
        let mut alphas = [[0.0; 2]; GRADIENT_MAX_KEYS];
        alphas[0] = [1.0, 0.0];
        alphas[1] = [1.0, 1.0];
        Gradient {
            fixed: false,
            colors,
            color_count: 2,
            alphas,
            alpha_count: 2,
        }
    }
}

impl Gradient {
    /// A gradient from keys (sorted by time here, as Unity's `Gradient.SetKeys` does). `Err`
    /// when a list is empty or has more than 8 keys.
    pub fn new(fixed: bool, colors: &[[f32; 4]], alphas: &[[f32; 2]]) -> Result<Gradient, String> {
        for (what, n) in [("colour", colors.len()), ("alpha", alphas.len())] {
            if n == 0 || n > GRADIENT_MAX_KEYS {
                return Err(format!(
                    "a gradient has 1 to {GRADIENT_MAX_KEYS} {what} keys, this one has {n}; {}",
                    if n == 0 {
                        "add a key"
                    } else {
                        "remove keys (Unity's limit is 8)"
                    }
                ));
            }
        }
        let mut c = colors.to_vec();
        c.sort_by(|a, b| a[3].total_cmp(&b[3]));
        let mut a = alphas.to_vec();
        a.sort_by(|x, y| x[1].total_cmp(&y[1]));
        let mut g = Gradient {
            fixed,
            colors: [[0.0; 4]; GRADIENT_MAX_KEYS],
            color_count: c.len(),
            alphas: [[0.0; 2]; GRADIENT_MAX_KEYS],
            alpha_count: a.len(),
        };
        g.colors[..c.len()].copy_from_slice(&c);
        g.alphas[..a.len()].copy_from_slice(&a);
        Ok(g)
    }

    /// Unity's Sample Gradient (version 1, `Unity_SampleGradientV1`) at `time`: from the first
    /// key, each later key c blends in by `saturate((time - t[c-1]) / (t[c] - t[c-1]))`, or by
    /// `step(0.01, that)` in Fixed mode; HLSL's `lerp(a, b, w)` is `a + w (b - a)`.
    pub fn sample(&self, time: f32) -> [f32; 4] {
        let mode = if self.fixed { 1.0 } else { 0.0 };
        let weight = |prev: f32, cur: f32| {
            let pos = crate::eval::saturate((time - prev) / (cur - prev));
            let fixed = if pos >= 0.01 { 1.0 } else { 0.0 };
            pos + mode * (fixed - pos)
        };
        let mut rgb = [self.colors[0][0], self.colors[0][1], self.colors[0][2]];
        for c in 1..self.color_count {
            let w = weight(self.colors[c - 1][3], self.colors[c][3]);
            for (i, x) in rgb.iter_mut().enumerate() {
                *x += w * (self.colors[c][i] - *x);
            }
        }
        let mut alpha = self.alphas[0][0];
        for a in 1..self.alpha_count {
            let w = weight(self.alphas[a - 1][1], self.alphas[a][1]);
            alpha += w * (self.alphas[a][0] - alpha);
        }
        [rgb[0], rgb[1], rgb[2], alpha]
    }

    /// The WGSL constructor of the `sg_gradient` struct (as Unity's `NewGradient(...)`).
    pub fn wgsl(&self) -> String {
        let colors: Vec<String> = self
            .colors
            .iter()
            .map(|c| Value::Vector4(*c).wgsl())
            .collect();
        let alphas: Vec<String> = self
            .alphas
            .iter()
            .map(|a| Value::Vector2(*a).wgsl())
            .collect();
        format!(
            "sg_gradient({}, {}, {}, array<vec4<f32>, 8>({}), array<vec2<f32>, 8>({}))",
            if self.fixed { "1.0" } else { "0.0" },
            self.color_count,
            self.alpha_count,
            colors.join(", "),
            alphas.join(", ")
        )
    }

    /// The graph-file form: `{"mode": "blend", "colors": [[r, g, b, time], ...], "alphas":
    /// [[alpha, time], ...]}`.
    pub fn to_json(&self) -> serde_json::Value {
        let num = |x: f32| serde_json::json!(f64::from(x));
        serde_json::json!({
            "mode": if self.fixed { "fixed" } else { "blend" },
            "colors": self.colors[..self.color_count]
                .iter()
                .map(|c| c.iter().map(|x| num(*x)).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
            "alphas": self.alphas[..self.alpha_count]
                .iter()
                .map(|a| a.iter().map(|x| num(*x)).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
        })
    }

    /// Parses the graph-file form; `Err` says what is wrong and how to write it.
    pub fn from_json(json: &serde_json::Value) -> Result<Gradient, String> {
        use serde_json::Value as J;
        let J::Object(map) = json else {
            return Err(format!(
                "a gradient is an object, found {}",
                json_kind(json)
            ));
        };
        for key in map.keys() {
            if !matches!(key.as_str(), "mode" | "colors" | "alphas") {
                return Err(format!(
                    "a gradient has `mode`, `colors` and `alphas`, not `{key}`"
                ));
            }
        }
        let fixed = match map.get("mode") {
            None => false,
            Some(J::String(m)) if m.eq_ignore_ascii_case("blend") => false,
            Some(J::String(m)) if m.eq_ignore_ascii_case("fixed") => true,
            Some(other) => {
                return Err(format!(
                    "a gradient's `mode` is \"blend\" or \"fixed\", found {other}"
                ))
            }
        };
        fn keys<const N: usize>(
            map: &serde_json::Map<String, J>,
            key: &str,
            shape: &str,
        ) -> Result<Vec<[f32; N]>, String> {
            let Some(list) = map.get(key) else {
                return Err(format!("a gradient needs `{key}`: a list of {shape}"));
            };
            let J::Array(items) = list else {
                return Err(format!("a gradient's `{key}` is a list of {shape}"));
            };
            items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    let nums: Option<Vec<f32>> = item
                        .as_array()
                        .and_then(|a| a.iter().map(|x| x.as_f64().map(|x| x as f32)).collect());
                    match nums {
                        Some(n) if n.len() == N => {
                            let mut k = [0.0; N];
                            k.copy_from_slice(&n);
                            Ok(k)
                        }
                        _ => Err(format!("`{key}[{i}]` must be {shape}")),
                    }
                })
                .collect()
        }
        let colors = keys::<4>(map, "colors", "[r, g, b, time] (linear colour)")?;
        let alphas = keys::<2>(map, "alphas", "[alpha, time]")?;
        Gradient::new(fixed, &colors, &alphas)
    }
}

impl Value {
    /// Its type.
    pub fn ty(&self) -> ValueType {
        match self {
            Value::Float(_) => ValueType::Float,
            Value::Vector2(_) => ValueType::Vector2,
            Value::Vector3(_) => ValueType::Vector3,
            Value::Vector4(_) => ValueType::Vector4,
            Value::Matrix2(_) => ValueType::Matrix2,
            Value::Matrix3(_) => ValueType::Matrix3,
            Value::Matrix4(_) => ValueType::Matrix4,
            Value::Boolean(_) => ValueType::Boolean,
            Value::Gradient(_) => ValueType::Gradient,
        }
    }

    /// A float or vector from 1 to 4 channels.
    pub fn vector(channels: &[f32]) -> Value {
        match channels.len() {
            1 => Value::Float(channels[0]),
            2 => Value::Vector2([channels[0], channels[1]]),
            3 => Value::Vector3([channels[0], channels[1], channels[2]]),
            _ => Value::Vector4([channels[0], channels[1], channels[2], channels[3]]),
        }
    }

    /// A float or vector of type `ty` with every channel `x`.
    pub fn splat(ty: ValueType, x: f32) -> Value {
        Value::vector(&vec![x; ty.width().unwrap_or(1)])
    }

    /// The channels of a float or vector; a matrix's columns flattened; a boolean as 0 or 1.
    pub fn channels(&self) -> Vec<f32> {
        match self {
            Value::Float(x) => vec![*x],
            Value::Vector2(v) => v.to_vec(),
            Value::Vector3(v) => v.to_vec(),
            Value::Vector4(v) => v.to_vec(),
            Value::Matrix2(m) => m.iter().flatten().copied().collect(),
            Value::Matrix3(m) => m.iter().flatten().copied().collect(),
            Value::Matrix4(m) => m.iter().flatten().copied().collect(),
            Value::Boolean(b) => vec![f32::from(u8::from(*b))],
            // The key data, as Unity lays it out (type, lengths, colours, alphas).
            Value::Gradient(g) => {
                let mut c = vec![
                    f32::from(u8::from(g.fixed)),
                    g.color_count as f32,
                    g.alpha_count as f32,
                ];
                c.extend(g.colors.iter().flatten());
                c.extend(g.alphas.iter().flatten());
                c
            }
        }
    }

    /// The first channel (x) of a float or vector; 0/1 for a boolean.
    pub fn x(&self) -> f32 {
        self.channels()[0]
    }

    /// The boolean, or whether the first channel is non-zero.
    pub fn as_bool(&self) -> bool {
        match self {
            Value::Boolean(b) => *b,
            other => other.x() != 0.0,
        }
    }

    /// Converts with the graph's rules (module docs); `None` when the types do not convert.
    pub fn convert(&self, to: ValueType) -> Option<Value> {
        let from = self.ty();
        if from == to {
            return Some(*self);
        }
        if from.is_vector() && to.is_vector() {
            let c = self.channels();
            let w = to.width()?;
            if c.len() == 1 {
                return Some(Value::splat(to, c[0]));
            }
            let pad = [0.0, 0.0, 0.0, 1.0];
            let out: Vec<f32> = (0..w)
                .map(|i| c.get(i).copied().unwrap_or(pad[i]))
                .collect();
            return Some(Value::vector(&out));
        }
        let (n, m) = (from.matrix_dim()?, to.matrix_dim()?);
        // Element (column c, row r): the source's where it has one, else the identity's.
        let cols = self.matrix_columns()?;
        let at = |c: usize, r: usize| {
            if c < n && r < n {
                cols[c][r]
            } else if c == r {
                1.0
            } else {
                0.0
            }
        };
        Some(Value::matrix(m, &at))
    }

    /// A square matrix of `dim` rows (2 to 4) with element `at(column, row)`.
    pub fn matrix(dim: usize, at: &dyn Fn(usize, usize) -> f32) -> Value {
        match dim {
            2 => Value::Matrix2(std::array::from_fn(|c| std::array::from_fn(|r| at(c, r)))),
            3 => Value::Matrix3(std::array::from_fn(|c| std::array::from_fn(|r| at(c, r)))),
            _ => Value::Matrix4(std::array::from_fn(|c| std::array::from_fn(|r| at(c, r)))),
        }
    }

    /// A matrix's columns; `None` for other values.
    pub fn matrix_columns(&self) -> Option<Vec<Vec<f32>>> {
        match self {
            Value::Matrix2(m) => Some(m.iter().map(|c| c.to_vec()).collect()),
            Value::Matrix3(m) => Some(m.iter().map(|c| c.to_vec()).collect()),
            Value::Matrix4(m) => Some(m.iter().map(|c| c.to_vec()).collect()),
            _ => None,
        }
    }

    /// The value as a WGSL constructor (`vec3<f32>(1.0, 0.5, 0.0)`).
    pub fn wgsl(&self) -> String {
        let list = |c: &[f32]| {
            c.iter()
                .map(|x| float_literal(*x))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            Value::Float(x) => float_literal(*x),
            Value::Vector2(v) => format!("vec2<f32>({})", list(v)),
            Value::Vector3(v) => format!("vec3<f32>({})", list(v)),
            Value::Vector4(v) => format!("vec4<f32>({})", list(v)),
            Value::Matrix2(m) => format!(
                "mat2x2<f32>({})",
                m.iter()
                    .map(|c| format!("vec2<f32>({})", list(c)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Value::Matrix3(m) => format!(
                "mat3x3<f32>({})",
                m.iter()
                    .map(|c| format!("vec3<f32>({})", list(c)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Value::Matrix4(m) => format!(
                "mat4x4<f32>({})",
                m.iter()
                    .map(|c| format!("vec4<f32>({})", list(c)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Value::Boolean(b) => b.to_string(),
            Value::Gradient(g) => g.wgsl(),
        }
    }

    /// The value as a graph-file constant (matrices as rows). Non-finite channels, which JSON
    /// cannot hold, become `null`.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        let num = |x: f32| {
            serde_json::Number::from_f64(f64::from(x))
                .map(serde_json::Value::Number)
                .unwrap_or(serde_json::Value::Null)
        };
        let list = |c: &[f32]| serde_json::Value::Array(c.iter().map(|x| num(*x)).collect());
        match self {
            Value::Float(x) => num(*x),
            Value::Vector2(v) => list(v),
            Value::Vector3(v) => list(v),
            Value::Vector4(v) => list(v),
            Value::Matrix2(m) => json!((0..2)
                .map(|r| list(&[m[0][r], m[1][r]]))
                .collect::<Vec<_>>()),
            Value::Matrix3(m) => json!((0..3)
                .map(|r| list(&[m[0][r], m[1][r], m[2][r]]))
                .collect::<Vec<_>>()),
            Value::Matrix4(m) => json!((0..4)
                .map(|r| list(&[m[0][r], m[1][r], m[2][r], m[3][r]]))
                .collect::<Vec<_>>()),
            Value::Boolean(b) => json!(b),
            Value::Gradient(g) => g.to_json(),
        }
    }

    /// Parses a JSON constant as a value of type `ty` (numbers and arrays convert with the
    /// graph's rules, so `1` fills a vector and `[1, 0, 0, 1]` truncates into a vector3).
    /// Matrices are arrays of rows. `Err` says what was expected.
    pub fn from_json(json: &serde_json::Value, ty: ValueType) -> Result<Value, String> {
        let value = Value::parse_json(json)?;
        value.convert(ty).ok_or_else(|| {
            format!(
                "a {} constant cannot feed a {ty} port; write {}",
                value.ty(),
                example(ty)
            )
        })
    }

    /// Parses a JSON constant by its shape: number (float), array of 2-4 numbers (vector), array
    /// of 2 to 4 arrays of as many numbers (matrix rows), boolean.
    pub fn parse_json(json: &serde_json::Value) -> Result<Value, String> {
        use serde_json::Value as J;
        match json {
            J::Number(n) => Ok(Value::Float(n.as_f64().unwrap_or(0.0) as f32)),
            J::Object(_) => Ok(Value::Gradient(Gradient::from_json(json)?)),
            J::Bool(b) => Ok(Value::Boolean(*b)),
            J::Array(items) if items.iter().all(|i| i.is_number()) => {
                if !(1..=4).contains(&items.len()) {
                    return Err(format!(
                        "a vector constant has 1 to 4 numbers, this one has {}",
                        items.len()
                    ));
                }
                let c: Vec<f32> = items
                    .iter()
                    .map(|i| i.as_f64().unwrap_or_default() as f32)
                    .collect();
                Ok(Value::vector(&c))
            }
            J::Array(rows) if rows.iter().all(|r| r.is_array()) => {
                let n = rows.len();
                let parsed: Option<Vec<Vec<f32>>> = rows
                    .iter()
                    .map(|r| {
                        r.as_array()
                            .into_iter()
                            .flatten()
                            .map(|x| x.as_f64().map(|x| x as f32))
                            .collect()
                    })
                    .collect();
                match parsed {
                    Some(rows) if (2..=4).contains(&n) && rows.iter().all(|r| r.len() == n) => {
                        Ok(Value::matrix(n, &|c, r| rows[r][c]))
                    }
                    _ => Err(
                        "a matrix constant is 2 rows of 2 numbers, 3 rows of 3 or 4 rows of 4"
                            .into(),
                    ),
                }
            }
            other => Err(format!(
                "expected a number, an array of 2 to 4 numbers, an array of matrix rows, a boolean or a gradient object, found {}",
                json_kind(other)
            )),
        }
    }
}

/// "a string", "an object", ... for messages.
pub(crate) fn json_kind(v: &serde_json::Value) -> &'static str {
    use serde_json::Value as J;
    match v {
        J::Null => "null",
        J::Bool(_) => "a boolean",
        J::Number(_) => "a number",
        J::String(_) => "a string",
        J::Array(_) => "an array",
        J::Object(_) => "an object",
    }
}

/// An example constant of a type, for messages.
pub(crate) fn example(ty: ValueType) -> &'static str {
    match ty {
        ValueType::Float => "a number such as `0.5`",
        ValueType::Vector2 => "`[x, y]`",
        ValueType::Vector3 => "`[x, y, z]`",
        ValueType::Vector4 => "`[x, y, z, w]`",
        ValueType::Matrix2 => "2 rows of 2 numbers",
        ValueType::Matrix3 => "3 rows of 3 numbers",
        ValueType::Matrix4 => "4 rows of 4 numbers",
        ValueType::Boolean => "`true` or `false`",
        ValueType::Gradient => {
            "a gradient `{\"mode\": \"blend\", \"colors\": [[r, g, b, time], ...], \"alphas\": [[alpha, time], ...]}`"
        }
        ValueType::Texture2D => "an edge from a texture Property node",
        ValueType::Cubemap => "an edge from a cubemap Property or CubemapAsset node",
        ValueType::Sampler => "an edge from a sampler Property or SamplerState node",
    }
}

/// A WGSL float literal that round-trips `x` (always with a `.` or exponent; never inf/NaN,
/// which JSON cannot hold either: those become the largest finite value or 0).
pub fn float_literal(x: f32) -> String {
    let x = if x.is_nan() {
        0.0
    } else if x.is_infinite() {
        f32::MAX.copysign(x)
    } else {
        x
    };
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ValueType::*;

    #[test]
    fn promotion_fills_floats_and_pads_vectors_with_0001() {
        assert_eq!(
            Value::Float(2.0).convert(Vector3),
            Some(Value::Vector3([2.0; 3]))
        );
        assert_eq!(
            Value::Vector2([1.0, 2.0]).convert(Vector3),
            Some(Value::Vector3([1.0, 2.0, 0.0]))
        );
        assert_eq!(
            Value::Vector2([1.0, 2.0]).convert(Vector4),
            Some(Value::Vector4([1.0, 2.0, 0.0, 1.0]))
        );
        assert_eq!(
            Value::Vector3([1.0, 2.0, 3.0]).convert(Vector4),
            Some(Value::Vector4([1.0, 2.0, 3.0, 1.0]))
        );
        assert_eq!(convert_expr("a", Float, Vector4).unwrap(), "vec4<f32>(a)");
        assert_eq!(
            convert_expr("a", Vector2, Vector4).unwrap(),
            "vec4<f32>(a, 0.0, 1.0)"
        );
        assert_eq!(
            convert_expr("a", Vector3, Vector4).unwrap(),
            "vec4<f32>(a, 1.0)"
        );
        assert_eq!(
            convert_expr("a", Vector2, Vector3).unwrap(),
            "vec3<f32>(a, 0.0)"
        );
    }

    #[test]
    fn truncation_keeps_the_first_channels() {
        assert_eq!(
            Value::Vector4([1.0, 2.0, 3.0, 4.0]).convert(Vector3),
            Some(Value::Vector3([1.0, 2.0, 3.0]))
        );
        assert_eq!(
            Value::Vector4([1.0, 2.0, 3.0, 4.0]).convert(Float),
            Some(Value::Float(1.0))
        );
        assert_eq!(
            Value::Vector3([1.0, 2.0, 3.0]).convert(Vector2),
            Some(Value::Vector2([1.0, 2.0]))
        );
        assert_eq!(convert_expr("a", Vector4, Vector3).unwrap(), "(a).xyz");
        assert_eq!(convert_expr("a", Vector3, Float).unwrap(), "(a).x");
        assert_eq!(convert_expr("a", Vector4, Vector2).unwrap(), "(a).xy");
    }

    #[test]
    fn dynamic_vectors_take_the_lowest_non_float_width() {
        assert_eq!(resolve_dynamic_vector(&[]), Ok(Float));
        assert_eq!(resolve_dynamic_vector(&[Float, Float]), Ok(Float));
        assert_eq!(resolve_dynamic_vector(&[Float, Vector3]), Ok(Vector3));
        assert_eq!(resolve_dynamic_vector(&[Vector4, Vector3]), Ok(Vector3));
        assert_eq!(
            resolve_dynamic_vector(&[Vector4, Float, Vector2, Vector3]),
            Ok(Vector2)
        );
        assert_eq!(resolve_dynamic_vector(&[Vector4]), Ok(Vector4));
        assert_eq!(
            resolve_dynamic_vector(&[Vector4, Texture2D]),
            Err(Texture2D)
        );
        assert_eq!(resolve_dynamic_vector(&[Matrix3]), Err(Matrix3));
    }

    #[test]
    fn handles_and_booleans_do_not_convert() {
        assert!(!Boolean.converts_to(Float));
        assert!(!Float.converts_to(Boolean));
        assert!(!Texture2D.converts_to(Vector4));
        assert!(!Sampler.converts_to(Texture2D));
        assert!(!Vector4.converts_to(Matrix4));
        assert!(Matrix4.converts_to(Matrix3));
        assert_eq!(Value::Boolean(true).convert(Float), None);
        assert_eq!(convert_expr("t", Texture2D, Vector4), None);
    }

    #[test]
    fn matrix2_converts_to_and_from_the_larger_matrices() {
        let j = |s: &str| serde_json::from_str::<serde_json::Value>(s).unwrap();
        let m2 = Value::parse_json(&j("[[1, 2], [3, 4]]")).unwrap();
        // Rows in the file, columns in memory.
        assert_eq!(m2, Value::Matrix2([[1.0, 3.0], [2.0, 4.0]]));
        assert_eq!(
            m2.convert(Matrix3),
            Some(Value::Matrix3([
                [1.0, 3.0, 0.0],
                [2.0, 4.0, 0.0],
                [0.0, 0.0, 1.0]
            ]))
        );
        let m4 = m2.convert(Matrix4).unwrap();
        assert_eq!(m4.convert(Matrix2), Some(m2));
        assert_eq!(m2.to_json(), j("[[1.0, 2.0], [3.0, 4.0]]"));
        assert_eq!(
            convert_expr("m", Matrix2, Matrix3).unwrap(),
            "mat3x3<f32>(vec3<f32>((m)[0], 0.0), vec3<f32>((m)[1], 0.0), vec3<f32>(0.0, 0.0, 1.0))"
        );
        assert_eq!(
            convert_expr("m", Matrix4, Matrix2).unwrap(),
            "mat2x2<f32>((m)[0].xy, (m)[1].xy)"
        );
        assert!(Matrix2.converts_to(Matrix4));
        assert!(!Vector4.converts_to(Matrix2));
    }

    #[test]
    fn matrices_convert_between_sizes() {
        let m4 = Value::Matrix4([
            [1.0, 2.0, 3.0, 4.0],
            [5.0, 6.0, 7.0, 8.0],
            [9.0, 10.0, 11.0, 12.0],
            [13.0, 14.0, 15.0, 16.0],
        ]);
        let m3 = m4.convert(Matrix3).unwrap();
        assert_eq!(
            m3,
            Value::Matrix3([[1.0, 2.0, 3.0], [5.0, 6.0, 7.0], [9.0, 10.0, 11.0]])
        );
        let back = m3.convert(Matrix4).unwrap();
        assert_eq!(back.channels()[12..], [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn json_constants() {
        let j = |s: &str| serde_json::from_str::<serde_json::Value>(s).unwrap();
        assert_eq!(
            Value::from_json(&j("1"), Vector3),
            Ok(Value::Vector3([1.0; 3]))
        );
        assert_eq!(
            Value::from_json(&j("[1, 0, 0, 1]"), Vector3),
            Ok(Value::Vector3([1.0, 0.0, 0.0]))
        );
        // Rows in the file, columns in memory.
        let m = Value::from_json(&j("[[1, 2, 3], [4, 5, 6], [7, 8, 9]]"), Matrix3).unwrap();
        assert_eq!(
            m,
            Value::Matrix3([[1.0, 4.0, 7.0], [2.0, 5.0, 8.0], [3.0, 6.0, 9.0]])
        );
        assert!(Value::from_json(&j("true"), Float).is_err());
        assert!(Value::from_json(&j("\"x\""), Float).is_err());
        assert!(Value::from_json(&j("[1, 2, 3, 4, 5]"), Vector4).is_err());
    }

    #[test]
    fn float_literals_are_wgsl() {
        assert_eq!(float_literal(1.0), "1.0");
        assert_eq!(float_literal(-2.0), "-2.0");
        assert_eq!(float_literal(0.001), "0.001");
        assert_eq!(float_literal(1e-10), "1e-10");
        assert_eq!(float_literal(f32::INFINITY), format!("{:?}", f32::MAX));
    }
}
