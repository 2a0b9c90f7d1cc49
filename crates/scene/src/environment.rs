//! The scene environment (`[environment]`): an equirectangular HDR image or six cube faces,
//! baked on the CPU at load into what the renderer uploads: a cubemap whose mip 0 is the
//! environment and mips 1 to 6 its GGX prefiltered reflections by roughness (URP's reflection
//! probe cube, `UNITY_SPECCUBE_LOD_STEPS` = 6), and the L2 spherical harmonics of its
//! irradiance (Unity's ambient probe, what URP's `SampleSH` evaluates).
//!
//! Cube faces follow the GPU convention wgpu samples with (Vulkan, D3D and OpenGL agree): layer
//! order +X, -X, +Y, -Y, +Z, -Z, and within face `f` texel (x, y) (y down the image) looks along
//! [`cube_texel_direction`]. An equirectangular image's centre column looks down -Z (where the
//! default camera looks), its right half towards +X, its top row up (+Y): [`equirect_uv`].

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use crate::error::SceneError;

/// URP's `UNITY_SPECCUBE_LOD_STEPS`: the prefiltered mip of perceptual roughness 1.
pub const SPECCUBE_LOD_STEPS: u32 = 6;

/// The cube face sizes `resolution` may take (powers of two). 64 is the least that still has
/// a 1x1 mip at `SPECCUBE_LOD_STEPS`; the bake grows with the square of the size
/// (docs/benchmarks.md, "Environment bake").
pub const MIN_RESOLUTION: u32 = 64;
/// See [`MIN_RESOLUTION`].
pub const MAX_RESOLUTION: u32 = 1024;

/// Where the environment's radiance comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvironmentSource {
    /// An equirectangular (latitude-longitude) image, `.hdr`, `.exr` or `.png`.
    Equirect(PathBuf),
    /// Six square face images of equal size, in the order +X, -X, +Y, -Y, +Z, -Z.
    Cubemap(Box<[PathBuf; 6]>),
}

/// `[environment]` of a scene file (docs/scene-format.md).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentDesc {
    /// The image or images, resolved against the scene's folder.
    pub source: EnvironmentSource,
    /// Whether the environment is drawn as the background (URP's skybox).
    pub skybox: bool,
    /// Multiplies the radiance everywhere it is used: skybox, ambient, reflections (Unity's
    /// skybox Exposure).
    pub intensity: f32,
    /// Degrees the environment turns about +Y (counter-clockwise seen from above).
    pub rotation: f32,
    /// Cube face size in texels of mip 0 (a power of two, 64 to 1024).
    pub resolution: u32,
    /// The scene file and the 1-based line and column of the source field, for errors.
    pub origin: (PathBuf, Option<(usize, usize)>),
    /// The source field's name (`environment.equirect` or `environment.cubemap`).
    pub field: &'static str,
}

/// One mip level of a cubemap: six faces of `size` x `size` linear RGB texels, face after
/// face, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct CubeLevel {
    /// Face width and height.
    pub size: u32,
    /// 6 * size * size texels.
    pub texels: Vec<Vec3>,
}

/// The baked environment the renderer uploads.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentMap {
    /// Mip 0 (the environment, rotated and scaled by intensity) to mip
    /// [`SPECCUBE_LOD_STEPS`], each GGX-prefiltered for the perceptual roughness URP's
    /// `PerceptualRoughnessToMipmapLevel` gives that mip.
    pub levels: Vec<CubeLevel>,
    /// L2 spherical harmonics, cosine-convolved and divided by pi as Unity's ambient probe:
    /// `evaluate_sh(sh, n)` is the diffuse lighting of normal n (a constant environment of
    /// radiance c gives c). Order: Y00, Y1-1 (y), Y10 (z), Y11 (x), Y2-2, Y2-1, Y20, Y21, Y22.
    pub sh: [Vec3; 9],
    /// Whether to draw it as the background.
    pub skybox: bool,
}

/// The real L2 spherical-harmonic basis at unit direction n (the standard normalization, as
/// Sloan's "Stupid SH tricks"), in [`EnvironmentMap::sh`]'s order.
pub fn sh_basis(n: Vec3) -> [f32; 9] {
    [
        0.282_094_8,
        0.488_602_5 * n.y,
        0.488_602_5 * n.z,
        0.488_602_5 * n.x,
        1.092_548_4 * n.x * n.y,
        1.092_548_4 * n.y * n.z,
        0.315_391_6 * (3.0 * n.z * n.z - 1.0),
        1.092_548_4 * n.x * n.z,
        0.546_274_2 * (n.x * n.x - n.y * n.y),
    ]
}

/// The CPU reference of the shader library's `sample_sh`: sum of sh[i] * Y_i(n).
pub fn evaluate_sh(sh: &[Vec3; 9], n: Vec3) -> Vec3 {
    sh_basis(n)
        .iter()
        .zip(sh)
        .fold(Vec3::ZERO, |sum, (y, c)| sum + *c * *y)
}

/// The direction (normalized) texel (x, y) of face `face` (0..6: +X, -X, +Y, -Y, +Z, -Z) of a
/// `size` cube looks along, through the texel's centre.
pub fn cube_texel_direction(face: usize, x: u32, y: u32, size: u32) -> Vec3 {
    let u = 2.0 * (x as f32 + 0.5) / size as f32 - 1.0;
    let v = 2.0 * (y as f32 + 0.5) / size as f32 - 1.0;
    cube_face_direction(face, u, v).normalize()
}

/// The unnormalized direction of face coordinates u, v in -1..1 (v down the image).
fn cube_face_direction(face: usize, u: f32, v: f32) -> Vec3 {
    match face {
        0 => Vec3::new(1.0, -v, -u),
        1 => Vec3::new(-1.0, -v, u),
        2 => Vec3::new(u, 1.0, v),
        3 => Vec3::new(u, -1.0, -v),
        4 => Vec3::new(u, -v, 1.0),
        _ => Vec3::new(-u, -v, -1.0),
    }
}

/// The face and face coordinates (u, v in 0..1, v down) a direction hits: the inverse of
/// [`cube_texel_direction`].
pub fn cube_face_uv(d: Vec3) -> (usize, Vec2) {
    let a = d.abs();
    let (face, s, t, m) = if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 {
            (0, -d.z, -d.y, a.x)
        } else {
            (1, d.z, -d.y, a.x)
        }
    } else if a.y >= a.z {
        if d.y > 0.0 {
            (2, d.x, d.z, a.y)
        } else {
            (3, d.x, -d.z, a.y)
        }
    } else if d.z > 0.0 {
        (4, d.x, -d.y, a.z)
    } else {
        (5, -d.x, -d.y, a.z)
    };
    let m = m.max(f32::MIN_POSITIVE);
    (face, Vec2::new(0.5 * (s / m + 1.0), 0.5 * (t / m + 1.0)))
}

/// Where direction d falls in an equirectangular image (u, v in 0..1, (0, 0) top-left): u = 0.5
/// looks down -Z and grows towards +X; v = 0 is straight up.
pub fn equirect_uv(d: Vec3) -> Vec2 {
    let d = d.normalize_or(Vec3::NEG_Z);
    let u = 0.5 + d.x.atan2(-d.z) / std::f32::consts::TAU;
    let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
    Vec2::new(u, v)
}

/// The direction of equirectangular coordinates (u, v): the inverse of [`equirect_uv`].
pub fn equirect_direction(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * std::f32::consts::TAU;
    let theta = uv.y * std::f32::consts::PI;
    Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

/// The solid angle of the cube-face square from (x0, y0) to (x1, y1) in face coordinates
/// (-1..1), exactly: the area integral of the projected square.
fn face_solid_angle(x0: f32, y0: f32, x1: f32, y1: f32) -> f32 {
    let area = |x: f32, y: f32| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    area(x1, y1) - area(x0, y1) - area(x1, y0) + area(x0, y0)
}

impl CubeLevel {
    fn texel(&self, face: usize, x: u32, y: u32) -> Vec3 {
        let s = self.size as usize;
        let index = face * s * s + y as usize * s + x as usize;
        self.texels.get(index).copied().unwrap_or(Vec3::ZERO)
    }

    /// The level's colour towards d, bilinear within the face hit (clamped at its edges).
    pub fn sample(&self, d: Vec3) -> Vec3 {
        let (face, uv) = cube_face_uv(d);
        let size = self.size as f32;
        let p = uv * size - 0.5;
        let x0 = p.x.floor();
        let y0 = p.y.floor();
        let fx = p.x - x0;
        let fy = p.y - y0;
        let clamp = |v: f32| v.clamp(0.0, size - 1.0) as u32;
        let (xa, xb, ya, yb) = (clamp(x0), clamp(x0 + 1.0), clamp(y0), clamp(y0 + 1.0));
        let top = self.texel(face, xa, ya).lerp(self.texel(face, xb, ya), fx);
        let bottom = self.texel(face, xa, yb).lerp(self.texel(face, xb, yb), fx);
        top.lerp(bottom, fy)
    }

    /// The next smaller level: each texel the mean of the four it covers.
    fn downsample(&self) -> CubeLevel {
        let size = (self.size / 2).max(1);
        let mut texels = Vec::with_capacity(6 * (size * size) as usize);
        for face in 0..6 {
            for y in 0..size {
                for x in 0..size {
                    let (sx, sy) = (2 * x, 2 * y);
                    let sum = self.texel(face, sx, sy)
                        + self.texel(face, sx + 1, sy)
                        + self.texel(face, sx, sy + 1)
                        + self.texel(face, sx + 1, sy + 1);
                    texels.push(sum * 0.25);
                }
            }
        }
        CubeLevel { size, texels }
    }
}

/// A decoded source image: linear RGB, rows top to bottom.
#[derive(Debug, Clone)]
pub struct LinearImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// width * height linear RGB pixels.
    pub pixels: Vec<Vec3>,
}

impl LinearImage {
    fn pixel(&self, x: i64, y: i64) -> Vec3 {
        let x = x.rem_euclid(self.width as i64) as usize;
        let y = y.clamp(0, self.height as i64 - 1) as usize;
        self.pixels
            .get(y * self.width as usize + x)
            .copied()
            .unwrap_or(Vec3::ZERO)
    }

    /// Bilinear at (u, v) in 0..1, wrapping horizontally (the seam at u = 0 and 1) and clamped
    /// vertically: an equirectangular lookup.
    fn sample_equirect(&self, uv: Vec2) -> Vec3 {
        let p = Vec2::new(uv.x * self.width as f32, uv.y * self.height as f32) - 0.5;
        let x0 = p.x.floor();
        let y0 = p.y.floor();
        let (fx, fy) = (p.x - x0, p.y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.pixel(x0, y0).lerp(self.pixel(x0 + 1, y0), fx);
        let bottom = self.pixel(x0, y0 + 1).lerp(self.pixel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }
}

/// Decodes an image to linear RGB: float formats (Radiance `.hdr`, OpenEXR) as they are, 8- and
/// 16-bit formats (PNG) sRGB-decoded. `what` names the image in errors (the scene file, line
/// and field); nothing is cached.
pub fn load_linear_image(
    path: &Path,
    what: &dyn Fn(String) -> SceneError,
) -> Result<LinearImage, SceneError> {
    use crate::gltf_import::MAX_TEXTURE_DIMENSION;
    let bytes = std::fs::read(path).map_err(|e| {
        what(format!(
            "cannot read `{}`: {e}; check the path (relative to the scene file's folder)",
            path.display()
        ))
    })?;
    let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| what(format!("cannot read `{}`: {e}", path.display())))?;
    let undecodable = |e: image::ImageError| {
        what(format!(
            "cannot decode `{}`: {e}; use a Radiance .hdr, an OpenEXR .exr or a PNG image",
            path.display()
        ))
    };
    let header = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .ok()
        .and_then(|r| r.into_dimensions().ok());
    if let Some((w, h)) = header {
        if w > MAX_TEXTURE_DIMENSION || h > MAX_TEXTURE_DIMENSION {
            return Err(what(format!(
                "`{}` is {w}x{h} pixels, larger than the {MAX_TEXTURE_DIMENSION}x{MAX_TEXTURE_DIMENSION} \
                 Penumbra reads; scale it down",
                path.display()
            )));
        }
    }
    let decoded = reader.decode().map_err(undecodable)?;
    let float = matches!(
        decoded,
        image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_)
    );
    let rgb = decoded.to_rgb32f();
    let (width, height) = rgb.dimensions();
    if width == 0 || height == 0 {
        return Err(what(format!("`{}` has no pixels", path.display())));
    }
    let pixels = rgb
        .pixels()
        .map(|p| {
            let c = Vec3::new(p.0[0], p.0[1], p.0[2]);
            let c = if float { c } else { srgb_to_linear(c) };
            // NaN or infinite texels would spread through every prefiltered mip and the SH.
            Vec3::select(c.is_finite_mask(), c.max(Vec3::ZERO), Vec3::ZERO)
        })
        .collect();
    Ok(LinearImage {
        width,
        height,
        pixels,
    })
}

fn srgb_to_linear(c: Vec3) -> Vec3 {
    let f = |x: f32| {
        if x <= 0.04045 {
            x / 12.92
        } else {
            ((x + 0.055) / 1.055).powf(2.4)
        }
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// An environment's radiance before baking.
#[derive(Debug, Clone)]
pub enum RadianceSource {
    /// An equirectangular image.
    Equirect(LinearImage),
    /// Six square faces of one size (+X, -X, +Y, -Y, +Z, -Z).
    Cubemap(CubeLevel),
}

impl RadianceSource {
    /// The radiance towards direction d (in the source's own frame), bilinear.
    pub fn sample(&self, d: Vec3) -> Vec3 {
        match self {
            RadianceSource::Equirect(image) => image.sample_equirect(equirect_uv(d)),
            RadianceSource::Cubemap(level) => level.sample(d),
        }
    }

    /// Projects the radiance onto the L2 SH basis, each source pixel a constant over its exact
    /// solid angle; `to_world` turns a source direction into the world's.
    fn project_sh(&self, to_world: &dyn Fn(Vec3) -> Vec3) -> [Vec3; 9] {
        let mut sh = [Vec3::ZERO; 9];
        let mut add = |d: Vec3, radiance: Vec3, weight: f32| {
            for (c, y) in sh.iter_mut().zip(sh_basis(to_world(d))) {
                *c += radiance * (y * weight);
            }
        };
        // A small image's pixels are split into k x k parts (each with its exact solid angle)
        // so the basis varies little within each part: the projection then stays within
        // 1e-4 of the integral however coarse the image is.
        match self {
            RadianceSource::Equirect(image) => {
                let k = 256u32.div_ceil(image.width).clamp(1, 16);
                let (w, h) = ((image.width * k) as f32, (image.height * k) as f32);
                let d_phi = std::f32::consts::TAU / w;
                for y in 0..image.height * k {
                    let theta0 = y as f32 / h * std::f32::consts::PI;
                    let theta1 = (y + 1) as f32 / h * std::f32::consts::PI;
                    let weight = d_phi * (theta0.cos() - theta1.cos());
                    for x in 0..image.width * k {
                        let uv = Vec2::new((x as f32 + 0.5) / w, (y as f32 + 0.5) / h);
                        let radiance = image.pixel((x / k) as i64, (y / k) as i64);
                        add(equirect_direction(uv), radiance, weight);
                    }
                }
            }
            RadianceSource::Cubemap(level) => {
                let k = 64u32.div_ceil(level.size).clamp(1, 16);
                let s = level.size * k;
                let step = 2.0 / s as f32;
                for face in 0..6 {
                    for y in 0..s {
                        for x in 0..s {
                            let (x0, y0) = (x as f32 * step - 1.0, y as f32 * step - 1.0);
                            let weight = face_solid_angle(x0, y0, x0 + step, y0 + step);
                            add(
                                cube_texel_direction(face, x, y, s),
                                level.texel(face, x / k, y / k),
                                weight,
                            );
                        }
                    }
                }
            }
        }
        // Unity's ambient probe: convolved with the clamped cosine (pi, 2pi/3, pi/4 per band)
        // and divided by pi, so diffuse = albedo * SH(n).
        let bands = [
            1.0,
            2.0 / 3.0,
            2.0 / 3.0,
            2.0 / 3.0,
            0.25,
            0.25,
            0.25,
            0.25,
            0.25,
        ];
        for (c, a) in sh.iter_mut().zip(bands) {
            *c *= a;
        }
        sh
    }
}

/// URP's PerceptualRoughnessToMipmapLevel inverted: the perceptual roughness whose reflection
/// mip `mip` holds, from mip = r (1.7 - 0.7 r) * LOD_STEPS.
pub fn mip_perceptual_roughness(mip: u32) -> f32 {
    let m = mip as f32 / SPECCUBE_LOD_STEPS as f32;
    (1.7 - (2.89 - 2.8 * m).max(0.0).sqrt()) / 1.4
}

/// GGX importance samples per prefiltered texel. Each reads the source at the mip whose texel
/// matches the sample's solid angle (filtered importance sampling), so few samples suffice.
const PREFILTER_SAMPLES: u32 = 64;

/// The i-th of n points of the Hammersley set.
fn hammersley(i: u32, n: u32) -> Vec2 {
    Vec2::new(
        i as f32 / n as f32,
        i.reverse_bits() as f32 * 2.328_306_4e-10,
    )
}

/// One texel of a prefiltered mip: the GGX lobe of roughness alpha (perceptual squared) about
/// n, with Karis' split-sum assumption n = v = r, weighted by n.l.
fn prefilter_texel(chain: &[CubeLevel], n: Vec3, alpha: f32) -> Vec3 {
    let up = if n.y.abs() < 0.999 { Vec3::Y } else { Vec3::X };
    let tangent = up.cross(n).normalize();
    let bitangent = n.cross(tangent);
    let a2 = alpha * alpha;
    let base = chain.first().map_or(1, |l| l.size) as f32;
    let texel_solid_angle = 4.0 * std::f32::consts::PI / (6.0 * base * base);
    let max_lod = (chain.len().max(1) - 1) as f32;
    let mut sum = Vec3::ZERO;
    let mut weight = 0.0;
    for i in 0..PREFILTER_SAMPLES {
        let xi = hammersley(i, PREFILTER_SAMPLES);
        let phi = std::f32::consts::TAU * xi.x;
        let cos_theta = ((1.0 - xi.y) / (1.0 + (a2 - 1.0) * xi.y)).max(0.0).sqrt();
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let h =
            tangent * (sin_theta * phi.cos()) + bitangent * (sin_theta * phi.sin()) + n * cos_theta;
        let l = h * (2.0 * n.dot(h)) - n;
        let n_dot_l = n.dot(l);
        if n_dot_l <= 0.0 {
            continue;
        }
        let n_dot_h = cos_theta;
        let denom = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
        let d = a2 / (std::f32::consts::PI * denom * denom);
        // pdf(l) = D(h) (n.h) / (4 v.h), and v.h = n.h when v = n.
        let pdf = (d * 0.25).max(1e-6);
        let sample_solid_angle = 1.0 / (PREFILTER_SAMPLES as f32 * pdf);
        let lod = (0.5 * (sample_solid_angle / texel_solid_angle).log2() + 1.0).clamp(0.0, max_lod);
        sum += sample_chain(chain, l, lod) * n_dot_l;
        weight += n_dot_l;
    }
    if weight > 0.0 {
        sum / weight
    } else {
        Vec3::ZERO
    }
}

/// Trilinear lookup in a box-filtered chain.
fn sample_chain(chain: &[CubeLevel], d: Vec3, lod: f32) -> Vec3 {
    let lower = lod.floor() as usize;
    let t = lod - lower as f32;
    let a = chain.get(lower).map_or(Vec3::ZERO, |l| l.sample(d));
    match chain.get(lower + 1) {
        Some(next) if t > 0.0 => a.lerp(next.sample(d), t),
        _ => a,
    }
}

/// A level of `size` filled with f(direction) at each texel's centre, on every core.
fn fill_level(size: u32, f: &(dyn Fn(Vec3) -> Vec3 + Sync)) -> CubeLevel {
    fill_level_texels(size, &|face, x, y| {
        f(cube_texel_direction(face, x, y, size))
    })
}

/// A level of `size` filled with f(face, x, y), on every core.
fn fill_level_texels(size: u32, f: &(dyn Fn(usize, u32, u32) -> Vec3 + Sync)) -> CubeLevel {
    let rows_total = (6 * size) as usize;
    let mut texels = vec![Vec3::ZERO; rows_total * size as usize];
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(rows_total);
    let rows_per = rows_total.div_ceil(threads.max(1));
    std::thread::scope(|scope| {
        for (chunk_index, chunk) in texels.chunks_mut(rows_per * size as usize).enumerate() {
            scope.spawn(move || {
                for (i, texel) in chunk.iter_mut().enumerate() {
                    let row = chunk_index * rows_per + i / size as usize;
                    let face = row / size as usize;
                    let y = (row % size as usize) as u32;
                    let x = (i % size as usize) as u32;
                    *texel = f(face, x, y);
                }
            });
        }
    });
    CubeLevel { size, texels }
}

/// The source resampled to a cube of `resolution` (supersampled when the source is finer), each
/// world direction reading the source at `to_source` of it, scaled by `scale`.
fn resample(
    source: &RadianceSource,
    resolution: u32,
    to_source: &(dyn Fn(Vec3) -> Vec3 + Sync),
    scale: f32,
) -> CubeLevel {
    let source_texels_per_face = match source {
        RadianceSource::Equirect(image) => image.width / 4,
        RadianceSource::Cubemap(level) => level.size,
    };
    let samples = (source_texels_per_face / resolution).clamp(1, 4);
    let step = 2.0 / resolution as f32;
    let sub = step / samples as f32;
    fill_level_texels(resolution, &|face, x, y| {
        let mut sum = Vec3::ZERO;
        for sy in 0..samples {
            for sx in 0..samples {
                let u = x as f32 * step - 1.0 + (sx as f32 + 0.5) * sub;
                let v = y as f32 * step - 1.0 + (sy as f32 + 0.5) * sub;
                sum += source.sample(to_source(cube_face_direction(face, u, v).normalize()));
            }
        }
        sum * (scale / (samples * samples) as f32)
    })
}

/// A cubemap texture (a material's Cubemap property) from a radiance source, mip 0 to 1 x 1:
/// six faces as they are, or an equirectangular image resampled to faces of a quarter of its
/// width (at least 1); each further mip the box-filtered half of the one before, as the
/// renderer's 2D textures. No rotation, intensity or prefiltering (that is the environment's).
pub fn cube_mips(source: &RadianceSource) -> Vec<CubeLevel> {
    let level0 = match source {
        RadianceSource::Cubemap(level) => level.clone(),
        RadianceSource::Equirect(image) => {
            resample(source, (image.width / 4).max(1), &|d: Vec3| d, 1.0)
        }
    };
    let mut chain = vec![level0];
    while let Some(next) = chain
        .last()
        .filter(|l| l.size > 1)
        .map(CubeLevel::downsample)
    {
        chain.push(next);
    }
    chain
}

/// Bakes a radiance source: mip 0 resampled to `resolution` (supersampled when the source is
/// finer), rotated by `rotation` degrees about +Y and scaled by `intensity`; the prefiltered
/// mips; the SH.
pub fn bake(
    source: &RadianceSource,
    resolution: u32,
    rotation: f32,
    intensity: f32,
    skybox: bool,
) -> EnvironmentMap {
    let (sin, cos) = rotation.to_radians().sin_cos();
    // World direction to source direction: the environment turns by +rotation, so a world
    // direction reads the source turned back by it.
    let to_source = move |d: Vec3| Vec3::new(cos * d.x - sin * d.z, d.y, sin * d.x + cos * d.z);
    let to_world = move |d: Vec3| Vec3::new(cos * d.x + sin * d.z, d.y, -sin * d.x + cos * d.z);
    let level0 = resample(source, resolution, &to_source, intensity);
    // The box-filtered chain the prefilter's samples read.
    let mut chain = vec![level0];
    while chain.last().is_some_and(|l| l.size > 1) {
        if let Some(next) = chain.last().map(CubeLevel::downsample) {
            chain.push(next);
        }
    }
    let mut levels = Vec::with_capacity(SPECCUBE_LOD_STEPS as usize + 1);
    if let Some(first) = chain.first() {
        levels.push(first.clone());
    }
    for mip in 1..=SPECCUBE_LOD_STEPS {
        let roughness = mip_perceptual_roughness(mip);
        let alpha = (roughness * roughness).max(1e-3);
        let size = (resolution >> mip).max(1);
        levels.push(fill_level(size, &|n| prefilter_texel(&chain, n, alpha)));
    }
    let sh = source.project_sh(&to_world).map(|c| c * intensity);
    EnvironmentMap { levels, sh, skybox }
}

impl EnvironmentMap {
    /// The colour of mip `lod` (fractional: trilinear) towards d, as the GPU samples it.
    pub fn sample(&self, d: Vec3, lod: f32) -> Vec3 {
        sample_chain(&self.levels, d, lod.max(0.0))
    }

    /// Unity's `_GlossyEnvironmentColor`: the ambient probe's constant (L0) term, the
    /// environment's mean radiance; URP's fallback when a reflection has no probe.
    pub fn glossy_environment_color(&self) -> Vec3 {
        self.sh[0] * sh_basis(Vec3::Y)[0]
    }
}

impl EnvironmentDesc {
    /// Loads the images and bakes them. Errors name the scene file, the field's line and the
    /// image file.
    pub fn load(&self) -> Result<EnvironmentMap, SceneError> {
        let (scene_file, location) = &self.origin;
        let field = self.field;
        let what = |message: String| {
            SceneError::invalid(scene_file, *location, format!("`{field}`: {message}"))
        };
        let source = self.source.load_radiance(&what)?;
        Ok(bake(
            &source,
            self.resolution,
            self.rotation,
            self.intensity,
            self.skybox,
        ))
    }
}

impl EnvironmentSource {
    /// Loads the image or the six faces as linear radiance (float images as they are, 8-bit
    /// ones sRGB-decoded): what `[environment]` and a material's Cubemap property share.
    /// `what` wraps messages with the place (scene file and field, or graph and property);
    /// every message names the image file.
    pub fn load_radiance(
        &self,
        what: &dyn Fn(String) -> SceneError,
    ) -> Result<RadianceSource, SceneError> {
        Ok(match self {
            EnvironmentSource::Equirect(path) => {
                let image = load_linear_image(path, &what)?;
                if image.width < 2 || image.height < 1 {
                    return Err(what(format!(
                    "`{}` is {}x{} pixels; an equirectangular image needs at least 2x1 (usually 2:1)",
                    path.display(),
                    image.width,
                    image.height
                )));
                }
                RadianceSource::Equirect(image)
            }
            EnvironmentSource::Cubemap(paths) => {
                let mut size = None;
                let mut texels = Vec::new();
                for (face, path) in paths.iter().enumerate() {
                    let image = load_linear_image(path, &what)?;
                    let name = FACE_NAMES.get(face).copied().unwrap_or("?");
                    if image.width != image.height {
                        return Err(what(format!(
                        "face {face} ({name}), `{}`, is {}x{} pixels; cube faces must be square",
                        path.display(),
                        image.width,
                        image.height
                    )));
                    }
                    match size {
                        None => size = Some(image.width),
                        Some(s) if s != image.width => {
                            return Err(what(format!(
                        "face {face} ({name}), `{}`, is {}x{} pixels but face 0 is {s}x{s}; \
                             all six faces must be the same size",
                        path.display(),
                        image.width,
                        image.height
                    )))
                        }
                        Some(_) => {}
                    }
                    texels.extend(image.pixels);
                }
                RadianceSource::Cubemap(CubeLevel {
                    size: size.unwrap_or(1),
                    texels,
                })
            }
        })
    }
}

/// The faces' names in `cubemap`'s order.
pub const FACE_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

#[cfg(test)]
mod tests {
    use super::*;

    fn equirect(width: u32, height: u32, f: impl Fn(u32, u32) -> Vec3) -> RadianceSource {
        let pixels = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect();
        RadianceSource::Equirect(LinearImage {
            width,
            height,
            pixels,
        })
    }

    #[test]
    fn cube_directions_round_trip() {
        for face in 0..6 {
            for (x, y) in [(0, 0), (3, 7), (15, 15)] {
                let d = cube_texel_direction(face, x, y, 16);
                let (f, uv) = cube_face_uv(d);
                assert_eq!(f, face);
                let back = (uv * 16.0 - 0.5).round();
                assert_eq!((back.x as u32, back.y as u32), (x, y), "face {face}");
            }
        }
        for uv in [Vec2::new(0.3, 0.2), Vec2::new(0.8, 0.7)] {
            assert!((equirect_uv(equirect_direction(uv)) - uv).length() < 1e-5);
        }
        // The image centre looks down -Z, a quarter to the right +X.
        assert!((equirect_direction(Vec2::new(0.5, 0.5)) - Vec3::NEG_Z).length() < 1e-6);
        assert!((equirect_direction(Vec2::new(0.75, 0.5)) - Vec3::X).length() < 1e-6);
        // The cube's faces cover the sphere: their solid angles add to 4 pi.
        let total: f32 = (0..8)
            .flat_map(|y| (0..8).map(move |x| (x, y)))
            .map(|(x, y)| {
                let s = 0.25;
                face_solid_angle(
                    x as f32 * s - 1.0,
                    y as f32 * s - 1.0,
                    (x + 1) as f32 * s - 1.0,
                    (y + 1) as f32 * s - 1.0,
                )
            })
            .sum();
        assert!(
            (total * 6.0 - 4.0 * std::f32::consts::PI).abs() < 1e-4,
            "{total}"
        );
    }

    #[test]
    fn constant_environment_gives_its_colour_for_every_normal() {
        let c = Vec3::new(0.25, 0.5, 2.0);
        for source in [
            equirect(32, 16, |_, _| c),
            equirect(8, 4, |_, _| c),
            RadianceSource::Cubemap(CubeLevel {
                size: 8,
                texels: vec![c; 6 * 64],
            }),
        ] {
            let map = bake(&source, 64, 30.0, 1.0, false);
            for n in [
                Vec3::X,
                Vec3::NEG_Y,
                Vec3::new(0.3, -0.5, 0.8).normalize(),
                Vec3::Z,
            ] {
                let e = evaluate_sh(&map.sh, n);
                assert!((e - c).abs().max_element() < 1e-3, "{n}: {e}");
            }
            // Every prefiltered mip of a constant environment is that constant.
            for (mip, level) in map.levels.iter().enumerate() {
                let v = level.sample(Vec3::new(0.2, 0.9, -0.3));
                assert!((v - c).abs().max_element() < 1e-4, "mip {mip}: {v}");
            }
            assert!((map.glossy_environment_color() - c).abs().max_element() < 1e-3);
        }
    }

    #[test]
    fn two_colour_sky_matches_the_analytic_sh() {
        // Upper hemisphere a, lower b: L00 = Y00 2 pi (a + b), L10 = 0.4886 pi (a - b), the
        // rest 0; convolved and divided by pi, SH(n) = (a + b) / 2 + (a - b) / 2 n.y.
        let a = Vec3::new(1.0, 0.6, 0.2);
        let b = Vec3::new(0.05, 0.1, 0.3);
        let analytic = |n: Vec3| (a + b) * 0.5 + (a - b) * (0.5 * n.y);
        let sources = [
            equirect(64, 32, |_, y| if y < 16 { a } else { b }),
            RadianceSource::Cubemap(fill_level(32, &|d| if d.y > 0.0 { a } else { b })),
        ];
        for source in &sources {
            let map = bake(source, 64, 0.0, 1.0, false);
            for n in [Vec3::Y, Vec3::NEG_Y, Vec3::X, Vec3::new(0.6, 0.0, -0.8)] {
                let e = evaluate_sh(&map.sh, n);
                assert!(
                    (e - analytic(n)).abs().max_element() < 1e-3,
                    "{n}: {e} vs {}",
                    analytic(n)
                );
            }
        }
        // +Y sees only a, -Y only b, a horizontal normal half each.
        assert!((analytic(Vec3::Y) - a).length() < 1e-6);
        assert!((analytic(Vec3::X) - (a + b) * 0.5).length() < 1e-6);
    }

    #[test]
    fn mip_zero_is_the_source_and_rotation_turns_it() {
        // A smooth equirect gradient: exact under bilinear lookup away from the poles.
        let source = equirect(256, 128, |x, y| {
            Vec3::new(x as f32 / 256.0, y as f32 / 128.0, 0.5)
        });
        let map = bake(&source, 64, 0.0, 2.0, true);
        for d in [
            Vec3::new(0.3, 0.2, -0.9),
            Vec3::new(-0.7, -0.1, 0.2),
            Vec3::new(0.1, 0.5, 0.8),
        ] {
            let d = d.normalize();
            let expected = source.sample(d) * 2.0;
            let got = map.sample(d, 0.0);
            assert!(
                (got - expected).abs().max_element() < 0.02,
                "{d}: {got} vs {expected}"
            );
        }
        // Turned 90 degrees about +Y: what was towards -Z is now towards -X.
        let turned = bake(&source, 64, 90.0, 1.0, true);
        let got = turned.sample(Vec3::NEG_X, 0.0);
        let expected = source.sample(Vec3::NEG_Z);
        assert!(
            (got - expected).abs().max_element() < 0.02,
            "{got} vs {expected}"
        );
        assert_eq!(map.levels.len(), 7);
        assert_eq!(
            map.levels.iter().map(|l| l.size).collect::<Vec<_>>(),
            [64, 32, 16, 8, 4, 2, 1]
        );
    }

    #[test]
    fn prefiltered_mips_blur_a_bright_spot_and_keep_its_energy_centred() {
        // A small bright cap around +Z: mip 0 is sharp; rougher mips spread it, so the value at
        // the cap falls and the value 40 degrees off it rises.
        let source = RadianceSource::Cubemap(fill_level(64, &|d| {
            if d.z > 0.98 {
                Vec3::splat(50.0)
            } else {
                Vec3::ZERO
            }
        }));
        let map = bake(&source, 64, 0.0, 1.0, false);
        let off = Vec3::new(0.64, 0.0, 0.77).normalize();
        let centre: Vec<f32> = (0..7).map(|m| map.sample(Vec3::Z, m as f32).x).collect();
        let aside: Vec<f32> = (0..7).map(|m| map.sample(off, m as f32).x).collect();
        assert!(centre[0] > 49.0, "{centre:?}");
        assert!(centre.windows(2).all(|w| w[1] <= w[0] + 1e-3), "{centre:?}");
        assert!(aside[6] > aside[1] && aside[1] < 0.5, "{aside:?}");
        assert!((mip_perceptual_roughness(6) - 1.0).abs() < 1e-6);
        let r = mip_perceptual_roughness(3);
        assert!((r * (1.7 - 0.7 * r) * 6.0 - 3.0).abs() < 1e-5);
    }
}
