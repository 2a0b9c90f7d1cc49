//! Unity's Input/Lighting nodes that read the scene environment (`penumbra::environment`):
//! Reflection Probe (the reflection cube, URP's unity_SpecCube0) and Baked GI (the ambient
//! probe's SH; Penumbra has no lightmaps). A node preview has no environment: the cube is
//! black and the SH is the preview's gradient ambient, which the CPU references give.

use glam::Vec3;

use super::library::{bound, float, out, V3};
use super::{Binding, Category, Code, NodeDef, NodeSpec};
use crate::eval::{v3, val3};

/// Unity's gradient ambient at n without normalizing (environment.wgsl's ambient_gradient).
fn ambient_gradient(n: Vec3, sky: Vec3, equator: Vec3, ground: Vec3) -> Vec3 {
    let t = n.y.clamp(-1.0, 1.0);
    if t >= 0.0 {
        equator.lerp(sky, t)
    } else {
        equator.lerp(ground, -t)
    }
}

pub(super) static NODES: &[NodeDef] = &[
    // URP's shadergraph_LWReflectionProbe: reflect(-ViewDir, Normal) into unity_SpecCube0 at
    // mip LOD. Unity binds object-space defaults (and samples the world-space cube with
    // them); so does Penumbra, for the same result.
    node!("ReflectionProbe", Input, [], |_| Ok(NodeSpec::new(
        vec![
            bound("ViewDir", Binding::ViewDirOS),
            bound("Normal", Binding::NormalOS),
            float("LOD", 0.0)
        ],
        vec![out("Out", V3)],
        Code::expr("environment::sample_environment(reflect(-{ViewDir}, {Normal}), {LOD})")
    )
    .eval(|_| Ok(vec![val3(Vec3::ZERO)])))),
    // URP's SampleSH at Normal (shadergraph_LWBakedGI without lightmaps: Position and the
    // lightmap UVs are accepted and unused).
    node!("BakedGI", Input, [], |_| Ok(NodeSpec::new(
        vec![
            bound("Position", Binding::PositionWS),
            bound("Normal", Binding::NormalWS),
            bound("StaticUV", Binding::Uv1),
            bound("DynamicUV", Binding::Uv2)
        ],
        vec![out("Out", V3)],
        Code::expr("environment::sample_sh({Normal})")
    )
    .eval(|a| {
        let c = a.ctx;
        Ok(vec![val3(ambient_gradient(
            v3(&a.inputs[1]),
            c.ambient_sky,
            c.ambient_equator,
            c.ambient_ground,
        ))])
    }))),
];
