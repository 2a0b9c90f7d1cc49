//! CPU references of the node formulas (f32 math), for tests that compare a node's GPU value
//! (a one-node preview read back as EXR) with its documented formula.
//!
//! [`EvalContext`] holds the mesh, camera and light values the input nodes read; the defaults
//! describe one point on a unit sphere seen by a camera at (0, 0, 3) looking down -Z.
//! [`evaluate`] evaluates a node output of a graph whose inputs are constants or input nodes.

use std::collections::HashMap;

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use crate::types::{Value, ValueType};

/// Mesh, camera, light and material values for evaluating input nodes on the CPU. Directions
/// follow the shader library: `main_light_direction` points towards the light.
#[derive(Debug, Clone)]
pub struct EvalContext {
    /// Object-space vertex position.
    pub position_os: Vec3,
    /// Object-space vertex normal.
    pub normal_os: Vec3,
    /// Object-space tangent; w is the bitangent sign.
    pub tangent_os: Vec4,
    /// UV0.
    pub uv: Vec2,
    /// UV1, UV2, UV3 (copies of UV0 on a mesh without them).
    pub extra_uvs: [Vec2; 3],
    /// Vertex colour (white on a mesh without colours).
    pub vertex_color: Vec4,
    /// The vertex's index in its mesh.
    pub vertex_id: u32,
    /// The instance's index within its instanced draw (Shader Graph's Instance ID).
    pub instance_id: u32,
    /// Object-space bounds of the mesh (min, max).
    pub bounds_os: (Vec3, Vec3),
    /// Near and far plane distances (far is infinite for the default infinite projection).
    pub near_far: (f32, f32),
    /// An orthographic camera's half width and half height; `None` for a perspective camera.
    pub orthographic: Option<Vec2>,
    /// Object to world.
    pub object_to_world: Mat4,
    /// World to view (the camera looks down -Z).
    pub view: Mat4,
    /// View to clip (reversed Z).
    pub projection: Mat4,
    /// Camera position, world space.
    pub camera_position: Vec3,
    /// (seconds, sin, cos, delta).
    pub time: Vec4,
    /// (width, height, 1 / width, 1 / height).
    pub screen_size: Vec4,
    /// Towards the main light, normalized.
    pub main_light_direction: Vec3,
    /// Main light colour x intensity.
    pub main_light_color: Vec3,
    /// Main light shadow attenuation at the point (1 = lit).
    pub main_light_shadow: f32,
    /// Ambient sky colour.
    pub ambient_sky: Vec3,
    /// Ambient equator colour.
    pub ambient_equator: Vec3,
    /// Ambient ground colour.
    pub ambient_ground: Vec3,
    /// The frame's fog, as its uniforms hold it: rgb colour, w mode (0 none, 1 linear,
    /// 2 exponential, 3 exponential squared).
    pub fog_color: Vec4,
    /// Unity's unity_FogParams (density / sqrt(ln 2), density / ln 2, -1 / (end - start),
    /// end / (end - start)).
    pub fog_params: Vec4,
    /// Material values by property reference (else the property default is used).
    pub properties: HashMap<String, Value>,
    /// Enabled keywords (else each keyword's default).
    pub keywords: Option<Vec<String>>,
    /// Inside a sub graph evaluated for a SubGraph node: that node's dropdown choices and
    /// input connections (`None`: the defaults).
    pub sub_call: Option<crate::nodes::SubCall>,
}

impl Default for EvalContext {
    fn default() -> Self {
        let camera_position = Vec3::new(0.0, 0.0, 3.0);
        EvalContext {
            position_os: Vec3::new(0.0, 0.0, 1.0),
            normal_os: Vec3::new(0.0, 0.0, 1.0),
            tangent_os: Vec4::new(1.0, 0.0, 0.0, 1.0),
            uv: Vec2::new(0.5, 0.5),
            extra_uvs: [Vec2::new(0.5, 0.5); 3],
            vertex_color: Vec4::ONE,
            vertex_id: 0,
            instance_id: 0,
            // The unit sphere's bounds.
            bounds_os: (Vec3::splat(-1.0), Vec3::splat(1.0)),
            near_far: (0.1, f32::INFINITY),
            orthographic: None,
            object_to_world: Mat4::IDENTITY,
            view: Mat4::look_at_rh(camera_position, Vec3::ZERO, Vec3::Y),
            projection: Mat4::perspective_infinite_reverse_rh(1.0, 1.0, 0.1),
            camera_position,
            time: Vec4::new(0.0, 0.0, 1.0, 1.0 / 60.0),
            screen_size: Vec4::new(256.0, 256.0, 1.0 / 256.0, 1.0 / 256.0),
            main_light_direction: Vec3::new(0.5, 0.5, 0.0).normalize(),
            main_light_color: Vec3::ONE,
            main_light_shadow: 1.0,
            ambient_sky: Vec3::new(0.5, 0.6, 0.8),
            ambient_equator: Vec3::new(0.4, 0.4, 0.4),
            ambient_ground: Vec3::new(0.2, 0.15, 0.1),
            // Previews have no fog.
            fog_color: Vec4::ZERO,
            fog_params: Vec4::ZERO,
            properties: HashMap::new(),
            keywords: None,
            sub_call: None,
        }
    }
}

fn mat3(m: Mat4) -> Mat3 {
    Mat3::from_mat4(m)
}

impl EvalContext {
    /// World-space position (object_to_world_position).
    pub fn position_ws(&self) -> Vec3 {
        self.object_to_world.transform_point3(self.position_os)
    }
    /// View-space position.
    pub fn position_vs(&self) -> Vec3 {
        self.view.transform_point3(self.position_ws())
    }
    /// World-space normal (inverse transpose, normalized).
    pub fn normal_ws(&self) -> Vec3 {
        (mat3(self.object_to_world.inverse()).transpose() * self.normal_os).normalize()
    }
    /// World-space tangent (normalized).
    pub fn tangent_ws(&self) -> Vec3 {
        (mat3(self.object_to_world) * self.tangent_os.truncate()).normalize()
    }
    /// World-space bitangent: cross(N, T) x sign x odd-negative-scale.
    pub fn bitangent_ws(&self) -> Vec3 {
        let odd = if mat3(self.object_to_world).determinant() < 0.0 {
            -1.0
        } else {
            1.0
        };
        self.normal_ws().cross(self.tangent_ws()) * (self.tangent_os.w * odd)
    }
    /// Normalized direction towards the camera.
    pub fn view_dir_ws(&self) -> Vec3 {
        (self.camera_position - self.position_ws()).normalize()
    }
    /// World to object.
    pub fn world_to_object(&self) -> Mat4 {
        self.object_to_world.inverse()
    }
    /// A world-space direction in object space, normalized.
    pub fn dir_to_object(&self, v: Vec3) -> Vec3 {
        (mat3(self.world_to_object()) * v).normalize()
    }
    /// A world-space direction in view space, normalized.
    pub fn dir_to_view(&self, v: Vec3) -> Vec3 {
        (mat3(self.view) * v).normalize()
    }
    /// A world-space vector in tangent space (dot with T, B, N).
    pub fn to_tangent(&self, v: Vec3) -> Vec3 {
        Vec3::new(
            v.dot(self.tangent_ws()),
            v.dot(self.bitangent_ws()),
            v.dot(self.normal_ws()),
        )
    }
    /// Raw screen position: clip (x, y) remapped to [0, w] with y down, z, w.
    pub fn screen_position(&self) -> Vec4 {
        let c = self.projection * self.view * self.position_ws().extend(1.0);
        Vec4::new(0.5 * (c.x + c.w), 0.5 * (c.w - c.y), c.z, c.w)
    }
    /// The camera's forward direction (its -Z axis) in world space.
    pub fn camera_direction(&self) -> Vec3 {
        // Row 2 of the view rotation is the camera's +Z axis.
        let v = mat3(self.view).transpose();
        -v.z_axis.normalize()
    }
    /// Shader Graph's View Vector in world space (URP's GetWorldSpaceViewDir): towards the
    /// camera, unnormalized; for an orthographic camera its backward axis.
    pub fn view_vector_ws(&self) -> Vec3 {
        if self.orthographic.is_some() {
            -self.camera_direction()
        } else {
            self.camera_position - self.position_ws()
        }
    }
    /// World-space bounds of the transformed mesh (min, max).
    pub fn world_bounds(&self) -> (Vec3, Vec3) {
        let m = self.object_to_world;
        let center = m.transform_point3((self.bounds_os.0 + self.bounds_os.1) * 0.5);
        let half = (self.bounds_os.1 - self.bounds_os.0) * 0.5;
        let extent = (m.x_axis.truncate() * half.x).abs()
            + (m.y_axis.truncate() * half.y).abs()
            + (m.z_axis.truncate() * half.z).abs();
        (center - extent, center + extent)
    }
    /// A port binding's value, as the compiled shader computes it.
    pub fn binding(&self, b: crate::nodes::Binding) -> Value {
        match b {
            crate::nodes::Binding::ScreenPosition => {
                let s = self.screen_position();
                Value::Vector4([s.x / s.w, s.y / s.w, 0.0, 0.0])
            }
            other => self.field(crate::codegen::binding_field(other)),
        }
    }

    /// A field's value, as the compiled shader computes it.
    pub fn field(&self, field: crate::nodes::Field) -> Value {
        use crate::nodes::Field::*;
        let v3 = |v: Vec3| Value::Vector3(v.to_array());
        match field {
            PositionOS => v3(self.position_os),
            PositionWS => v3(self.position_ws()),
            PositionVS => v3(self.position_vs()),
            NormalOS => v3(self.normal_os),
            NormalWS => v3(self.normal_ws()),
            NormalVS => v3(self.dir_to_view(self.normal_ws())),
            TangentOS => v3(self.tangent_os.truncate()),
            TangentWS => v3(self.tangent_ws()),
            TangentVS => v3(self.dir_to_view(self.tangent_ws())),
            BitangentOS => v3(self.dir_to_object(self.bitangent_ws())),
            BitangentWS => v3(self.bitangent_ws()),
            BitangentVS => v3(self.dir_to_view(self.bitangent_ws())),
            ViewDirOS => v3(self.dir_to_object(self.view_dir_ws())),
            ViewDirWS => v3(self.view_dir_ws()),
            ViewDirVS => v3(self.dir_to_view(self.view_dir_ws())),
            ViewDirTS => v3(self.to_tangent(self.view_dir_ws()).normalize()),
            Uv0 => Value::Vector4([self.uv.x, self.uv.y, 0.0, 0.0]),
            ScreenPosition => Value::Vector4(self.screen_position().to_array()),
            // The context's point faces the camera.
            FrontFace => Value::Boolean(true),
            Uv1 | Uv2 | Uv3 => {
                let uv = self.extra_uvs[match field {
                    Uv1 => 0,
                    Uv2 => 1,
                    _ => 2,
                }];
                Value::Vector4([uv.x, uv.y, 0.0, 0.0])
            }
            VertexColor => Value::Vector4(self.vertex_color.to_array()),
            VertexId => Value::Float(self.vertex_id as f32),
        }
    }
}

/// Applies `f` to every channel.
pub fn map1(a: &Value, f: impl Fn(f32) -> f32) -> Value {
    let c: Vec<f32> = a.channels().into_iter().map(f).collect();
    Value::vector(&c)
}

/// Channel `i` of a value, broadcasting floats.
fn ch(c: &[f32], i: usize) -> f32 {
    if c.len() == 1 {
        c[0]
    } else {
        c[i]
    }
}

/// Applies `f` channel by channel; a float operand is broadcast.
pub fn map2(a: &Value, b: &Value, f: impl Fn(f32, f32) -> f32) -> Value {
    let (ca, cb) = (a.channels(), b.channels());
    let n = ca.len().max(cb.len());
    let out: Vec<f32> = (0..n).map(|i| f(ch(&ca, i), ch(&cb, i))).collect();
    Value::vector(&out)
}

/// Applies `f` channel by channel; float operands are broadcast.
pub fn map3(a: &Value, b: &Value, c: &Value, f: impl Fn(f32, f32, f32) -> f32) -> Value {
    let (ca, cb, cc) = (a.channels(), b.channels(), c.channels());
    let n = ca.len().max(cb.len()).max(cc.len());
    let out: Vec<f32> = (0..n)
        .map(|i| f(ch(&ca, i), ch(&cb, i), ch(&cc, i)))
        .collect();
    Value::vector(&out)
}

/// A vector3 value as glam.
pub fn v3(v: &Value) -> Vec3 {
    let c = v.channels();
    Vec3::new(c[0], *c.get(1).unwrap_or(&0.0), *c.get(2).unwrap_or(&0.0))
}

/// glam to a vector3 value.
pub fn val3(v: Vec3) -> Value {
    Value::Vector3(v.to_array())
}

/// GPU-style pow: exp2(y * log2(x)), so x < 0 gives NaN, pow(0, y < 0) is +inf and
/// pow(0, 0) is NaN (GPUs differ there; docs/nodes.md calls it undefined).
pub fn pow_gpu(x: f32, y: f32) -> f32 {
    if x < 0.0 || x.is_nan() || y.is_nan() {
        return f32::NAN;
    }
    if x == 0.0 {
        return if y > 0.0 {
            0.0
        } else if y < 0.0 {
            f32::INFINITY
        } else {
            f32::NAN
        };
    }
    (y * x.log2()).exp2()
}

/// HLSL/WGSL saturate; NaN stays NaN (GPUs differ, documented as undefined).
pub fn saturate(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

/// WGSL smoothstep(low, high, x). Equal edges divide by a zero width, taken as +0 whatever
/// its sign: WGSL need not keep the sign of zero and lavapipe does not (edges +0 and -0 from a
/// Flip gave the GPU 1 and the CPU 0), so a zero-width edge is a step, 1 above and 0 below.
pub fn smoothstep(low: f32, high: f32, x: f32) -> f32 {
    let width = high - low;
    let width = if width == 0.0 { 0.0 } else { width };
    let t = saturate((x - low) / width);
    t * t * (3.0 - 2.0 * t)
}

/// WGSL step(edge, x): 1 when x >= edge.
pub fn step(edge: f32, x: f32) -> f32 {
    if x >= edge {
        1.0
    } else {
        0.0
    }
}

/// HLSL frac / WGSL fract: x - floor(x).
pub fn fract(x: f32) -> f32 {
    x - x.floor()
}

/// Unity's sRGB-to-linear (ColorspaceConversion RGB to Linear), per channel.
pub fn srgb_to_linear(c: f32) -> f32 {
    let lo = c / 12.92;
    // Unity's 1.192092896e-07 is f32::EPSILON.
    let hi = pow_gpu(((c + 0.055) / 1.055).abs().max(f32::EPSILON), 2.4);
    if c <= 0.04045 {
        lo
    } else {
        hi
    }
}

/// Unity's linear-to-sRGB (ColorspaceConversion Linear to RGB), per channel.
pub fn linear_to_srgb(c: f32) -> f32 {
    let lo = c * 12.92;
    let hi = pow_gpu(c.abs().max(f32::EPSILON), 1.0 / 2.4) * 1.055 - 0.055;
    if c <= 0.0031308 {
        lo
    } else {
        hi
    }
}

fn lerp4(a: Vec4, b: Vec4, t: f32) -> Vec4 {
    a * (1.0 - t) + b * t
}

/// Unity's RGB to HSV with its epsilon `e` (1e-10 in ColorspaceConversion, 1e-4 in Hue).
pub fn rgb_to_hsv(c: Vec3, e: f32) -> Vec3 {
    let k = Vec4::new(0.0, -1.0 / 3.0, 2.0 / 3.0, -1.0);
    let p = lerp4(
        Vec4::new(c.z, c.y, k.w, k.z),
        Vec4::new(c.y, c.z, k.x, k.y),
        step(c.z, c.y),
    );
    let q = lerp4(
        Vec4::new(p.x, p.y, p.w, c.x),
        Vec4::new(c.x, p.y, p.z, p.x),
        step(p.x, c.x),
    );
    let d = q.x - q.w.min(q.y);
    Vec3::new(
        (q.z + (q.w - q.y) / (6.0 * d + e)).abs(),
        d / (q.x + e),
        q.x,
    )
}

/// Unity's HSV to RGB.
pub fn hsv_to_rgb(c: Vec3) -> Vec3 {
    let k = Vec4::new(1.0, 2.0 / 3.0, 1.0 / 3.0, 3.0);
    let p = Vec3::new(
        (fract(c.x + k.x) * 6.0 - k.w).abs(),
        (fract(c.x + k.y) * 6.0 - k.w).abs(),
        (fract(c.x + k.z) * 6.0 - k.w).abs(),
    );
    let s = |x: f32| saturate(x - k.x);
    let kx = Vec3::splat(k.x);
    let sat = Vec3::new(s(p.x), s(p.y), s(p.z));
    c.z * (kx * (1.0 - c.y) + sat * c.y)
}

// ---- Core RP's Hashes.hlsl and the noise nodes ----------------------------------------------

/// Hashes.hlsl `Hash_Tchou_2_1_uint`: wrapping u32 arithmetic.
pub fn hash_tchou_2_1_uint(v: [u32; 2]) -> u32 {
    let y = v[1] ^ 1103515245;
    let mut x = v[0].wrapping_add(y);
    x = x.wrapping_mul(y);
    x ^= x >> 5;
    x.wrapping_mul(0x27d4eb2d)
}

/// Hashes.hlsl `Hash_Tchou_2_2_uint`.
pub fn hash_tchou_2_2_uint(v: [u32; 2]) -> [u32; 2] {
    let mut y = v[1] ^ 1103515245;
    let mut x = v[0].wrapping_add(y);
    x = x.wrapping_mul(y);
    x ^= x >> 5;
    x = x.wrapping_mul(0x27d4eb2d);
    y ^= x << 3;
    [x, y]
}

/// `(uint2)(int2)round(p)`: float to int (rounded), reinterpreted as unsigned.
fn to_uint2(p: Vec2) -> [u32; 2] {
    [
        p.x.round_ties_even() as i32 as u32,
        p.y.round_ties_even() as i32 as u32,
    ]
}

/// `(r >> 8) * (1.0 / float(0x00ffffff))`: 24 bits to [0, 1].
fn unit24(r: u32) -> f32 {
    (r >> 8) as f32 * (1.0 / 16777215.0f32)
}

/// Hashes.hlsl `Hash_Tchou_2_1_float`.
pub fn hash_tchou_2_1(p: Vec2) -> f32 {
    unit24(hash_tchou_2_1_uint(to_uint2(p)))
}

/// Hashes.hlsl `Hash_Tchou_2_2_float`.
pub fn hash_tchou_2_2(p: Vec2) -> Vec2 {
    let r = hash_tchou_2_2_uint(to_uint2(p));
    Vec2::new(unit24(r[0]), unit24(r[1]))
}

/// Hashes.hlsl `Hash_LegacySine_2_1_float` (desktop: no fmod of the angle).
// Unity's literal, digit for digit (its f32 is what Unity's shader gets).
#[allow(clippy::excessive_precision)]
pub fn hash_legacy_sine_2_1(p: Vec2) -> f32 {
    fract((p.x * 12.9898 + p.y * 78.233).sin() * 43758.5453)
}

/// Hashes.hlsl `Hash_LegacySine_2_2_float`: `frac(sin(mul(p, float2x2(15.27, 47.63, 99.41,
/// 89.98))))`, with no multiplier.
pub fn hash_legacy_sine_2_2(p: Vec2) -> Vec2 {
    let a = Vec2::new(p.x * 15.27 + p.y * 99.41, p.x * 47.63 + p.y * 89.98);
    Vec2::new(fract(a.x.sin()), fract(a.y.sin()))
}

/// Hashes.hlsl `Hash_LegacyMod_2_1_float` (the mod-289 permutation; `%` is HLSL's fmod).
pub fn hash_legacy_mod_2_1(p: Vec2) -> f32 {
    let i = Vec2::new(p.x % 289.0, p.y % 289.0);
    let x = (34.0 * i.x + 1.0) * i.x % 289.0 + i.y;
    let x = (34.0 * x + 1.0) * x % 289.0;
    fract(x / 41.0) * 2.0 - 1.0
}

/// HLSL lerp: `a + t * (b - a)`.
fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + t * (b - a)
}

/// Unity's Gradient Noise (`Unity_GradientNoise_{Deterministic|LegacyMod}`).
pub fn gradient_noise(uv: Vec2, scale: f32, legacy: bool) -> f32 {
    let dir = |p: Vec2| {
        let x = if legacy {
            hash_legacy_mod_2_1(p)
        } else {
            hash_tchou_2_1(p)
        };
        Vec2::new(x - (x + 0.5).floor(), x.abs() - 0.5).normalize()
    };
    let p = uv * scale;
    let ip = p.floor();
    let mut fp = p - ip;
    let d00 = dir(ip).dot(fp);
    let d01 = dir(ip + Vec2::new(0.0, 1.0)).dot(fp - Vec2::new(0.0, 1.0));
    let d10 = dir(ip + Vec2::new(1.0, 0.0)).dot(fp - Vec2::new(1.0, 0.0));
    let d11 = dir(ip + Vec2::new(1.0, 1.0)).dot(fp - Vec2::new(1.0, 1.0));
    fp = fp * fp * fp * (fp * (fp * 6.0 - 15.0) + 10.0);
    lerp(lerp(d00, d01, fp.y), lerp(d10, d11, fp.y), fp.x) + 0.5
}

/// Unity's Simple Noise value noise at one octave (`Unity_SimpleNoise_ValueNoise_*`).
pub fn value_noise(uv: Vec2, legacy: bool) -> f32 {
    let hash = |p: Vec2| {
        if legacy {
            hash_legacy_sine_2_1(p)
        } else {
            hash_tchou_2_1(p)
        }
    };
    let i = uv.floor();
    let f = uv - i;
    let f = f * f * (3.0 - 2.0 * f);
    let r0 = hash(i);
    let r1 = hash(i + Vec2::new(1.0, 0.0));
    let r2 = hash(i + Vec2::new(0.0, 1.0));
    let r3 = hash(i + Vec2::new(1.0, 1.0));
    lerp(lerp(r0, r1, f.x), lerp(r2, r3, f.x), f.y)
}

/// Unity's Simple Noise: three octaves at UV × Scale / 1, 2, 4 weighted 1/8, 1/4, 1/2.
pub fn simple_noise(uv: Vec2, scale: f32, legacy: bool) -> f32 {
    let mut t = 0.0;
    for (freq, amp) in [(1.0, 0.125), (2.0, 0.25), (4.0, 0.5)] {
        t += value_noise(uv * (scale / freq), legacy) * amp;
    }
    t
}

/// Unity's Voronoi: (Out, Cells) from a 3 × 3 cell search with a strict `<`; each cell's point
/// is `(sin(h.y × AngleOffset), cos(h.x × AngleOffset)) × 0.5 + 0.5` for its hash h.
pub fn voronoi(uv: Vec2, angle_offset: f32, cell_density: f32, legacy: bool) -> (f32, f32) {
    let g = (uv * cell_density).floor();
    let f = uv * cell_density - g;
    let mut res = (8.0f32, 0.0f32);
    for y in -1..=1 {
        for x in -1..=1 {
            let lattice = Vec2::new(x as f32, y as f32);
            let h = if legacy {
                hash_legacy_sine_2_2(lattice + g)
            } else {
                hash_tchou_2_2(lattice + g)
            };
            let offset = Vec2::new(
                (h.y * angle_offset).sin() * 0.5 + 0.5,
                (h.x * angle_offset).cos() * 0.5 + 0.5,
            );
            let d = (lattice + offset - f).length();
            if d < res.0 {
                res = (d, offset.x);
            }
        }
    }
    res
}

/// Evaluates output `port` of node `node` of a resolved graph on the CPU (see
/// [`crate::ResolvedGraph::evaluate`]).
pub fn evaluate(
    graph: &crate::ResolvedGraph,
    node: &str,
    port: &str,
    ctx: &EvalContext,
) -> Result<Value, String> {
    graph.evaluate(node, port, ctx)
}

/// The value class used to compare GPU and CPU results of edge cases: NaN and infinities compare
/// by class, finite values within 1e-4 x max(1, |value|).
pub fn close(a: f32, b: f32) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    if a.is_infinite() || b.is_infinite() {
        return a == b;
    }
    (a - b).abs() <= 1e-4 * 1f32.max(b.abs())
}

/// Whether two values match channel by channel with [`close`].
pub fn values_close(a: &Value, b: &Value) -> bool {
    let (ca, cb) = (a.channels(), b.channels());
    ca.len() == cb.len() && ca.iter().zip(&cb).all(|(x, y)| close(*x, *y))
}

/// A preview colour of a value, as Shader Graph shows it: float (x, x, x, 1), vector2
/// (x, y, 0, 1), vector3 and vector4 (x, y, z, 1), boolean 0/1 grey; with `keep_alpha` a vector4
/// keeps its w (for exact readback).
pub fn preview_color(v: &Value, keep_alpha: bool) -> [f32; 4] {
    let c = v.channels();
    match v.ty() {
        ValueType::Float | ValueType::Boolean => [c[0], c[0], c[0], 1.0],
        ValueType::Vector2 => [c[0], c[1], 0.0, 1.0],
        ValueType::Vector3 => [c[0], c[1], c[2], 1.0],
        ValueType::Vector4 => [c[0], c[1], c[2], if keep_alpha { c[3] } else { 1.0 }],
        _ => [0.0, 0.0, 0.0, 0.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gpu_pow_edges() {
        assert_eq!(pow_gpu(2.0, -1.0), 0.5);
        assert_eq!(pow_gpu(0.0, -1.0), f32::INFINITY);
        assert_eq!(pow_gpu(0.0, 2.0), 0.0);
        assert!(pow_gpu(-2.0, 2.0).is_nan());
        assert!(close(pow_gpu(3.0, 2.0), 9.0));
    }

    #[test]
    fn hsv_round_trip() {
        let c = Vec3::new(0.2, 0.7, 0.4);
        let hsv = rgb_to_hsv(c, 1e-10);
        assert!(close(hsv.z, 0.7));
        let back = hsv_to_rgb(hsv);
        assert!((back - c).abs().max_element() < 1e-5, "{back}");
        // Grey: saturation 0, value = the grey.
        let g = rgb_to_hsv(Vec3::splat(0.5), 1e-10);
        assert!(close(g.y, 0.0) && close(g.z, 0.5));
    }

    #[test]
    fn srgb_round_trip() {
        for x in [0.0, 0.002, 0.04, 0.2, 0.5, 1.0] {
            assert!(close(srgb_to_linear(linear_to_srgb(x)), x), "{x}");
        }
        assert!(close(srgb_to_linear(0.5), 0.21404114));
    }

    #[test]
    fn default_context_is_a_front_facing_point() {
        let ctx = EvalContext::default();
        assert!(close(ctx.view_dir_ws().z, 1.0));
        assert!(close(ctx.bitangent_ws().y, 1.0));
        let s = ctx.screen_position();
        // The sphere's front point is at the centre of the screen.
        assert!(close(s.x / s.w, 0.5) && close(s.y / s.w, 0.5));
    }

    #[test]
    fn comparison_by_class() {
        assert!(close(f32::NAN, f32::NAN));
        assert!(!close(f32::NAN, 1.0));
        assert!(close(f32::INFINITY, f32::INFINITY));
        assert!(!close(f32::INFINITY, f32::NEG_INFINITY));
        assert!(close(1000.0, 1000.05));
        assert!(!close(1.0, 1.001));
    }
}
