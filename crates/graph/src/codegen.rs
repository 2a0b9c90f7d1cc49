//! WGSL generation for one pass of a resolved graph.
//!
//! The generated source mirrors Unity's generated shaders: a `GraphInputs` struct (Unity's
//! SurfaceDescriptionInputs) holding only the mesh and camera values the stage's nodes read,
//! `vertex_description` / `surface_description` functions computing the master-stack slots
//! (only nodes that reach a slot are emitted, each under a `// node` comment), then the entry
//! points. The fragment stage receives only the interpolators its fields need. Keyword nodes
//! become `#ifdef` blocks; sub graphs become functions; custom functions are included once.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::sync::Arc;

use crate::custom::CustomFunction;
use crate::error::{ErrorKind, GraphError};
use crate::format::GraphKind;
use crate::master::{Stage, Workflow};
use crate::nodes::{substitute, Binding, Code, Field, SubCall};
use crate::preview::{uniform_expr, unique_reference, FoundConstant};
use crate::resolve::{ResolvedGraph, Source};
use crate::subgraph::SubGraphFunction;
use crate::types::{convert_expr, Value, ValueType};

/// The `GraphInputs` field a binding reads.
pub(crate) fn binding_field(b: Binding) -> Field {
    match b {
        Binding::Uv0 => Field::Uv0,
        Binding::Uv1 => Field::Uv1,
        Binding::Uv2 => Field::Uv2,
        Binding::Uv3 => Field::Uv3,
        Binding::PositionOS => Field::PositionOS,
        Binding::NormalOS => Field::NormalOS,
        Binding::TangentOS => Field::TangentOS,
        Binding::PositionWS => Field::PositionWS,
        Binding::NormalWS => Field::NormalWS,
        Binding::ViewDirWS => Field::ViewDirWS,
        Binding::ViewDirOS => Field::ViewDirOS,
        Binding::ScreenPosition => Field::ScreenPosition,
    }
}

fn binding_expr(b: Binding) -> String {
    match b {
        Binding::Uv0 | Binding::Uv1 | Binding::Uv2 | Binding::Uv3 => {
            format!("IN.{}.xy", binding_field(b).member())
        }
        Binding::ScreenPosition => {
            "vec4<f32>(IN.screen_position.xy / IN.screen_position.w, 0.0, 0.0)".to_string()
        }
        other => format!("IN.{}", binding_field(other).member()),
    }
}

/// Nodes reachable (upstream) from `roots`.
pub(crate) fn reachable<'s>(
    g: &ResolvedGraph,
    roots: impl Iterator<Item = &'s Source>,
) -> BTreeSet<usize> {
    reachable_cut(g, roots, None)
}

/// Nodes reachable from `roots` without following input `cut` = (node, input port).
fn reachable_cut<'s>(
    g: &ResolvedGraph,
    roots: impl Iterator<Item = &'s Source>,
    cut: Option<(usize, usize)>,
) -> BTreeSet<usize> {
    reachable_filtered(g, roots, &|n, i| cut != Some((n, i)))
}

/// Nodes reachable from `roots` following only the inputs `follow(node, input)` accepts.
fn reachable_filtered<'s>(
    g: &ResolvedGraph,
    roots: impl Iterator<Item = &'s Source>,
    follow: &dyn Fn(usize, usize) -> bool,
) -> BTreeSet<usize> {
    let mut seen = BTreeSet::new();
    let mut stack: Vec<usize> = roots
        .filter_map(|s| match s {
            Source::Edge { node, .. } => Some(*node),
            _ => None,
        })
        .collect();
    while let Some(n) = stack.pop() {
        if !seen.insert(n) {
            continue;
        }
        for (i, s) in g.nodes[n].inputs.iter().enumerate() {
            if !follow(n, i) {
                continue;
            }
            if let Source::Edge { node, .. } = s {
                stack.push(*node);
            }
        }
    }
    seen
}

/// `GraphInputs` fields the nodes read (their own and their unconnected ports' bindings).
pub(crate) fn requirements(g: &ResolvedGraph, nodes: &BTreeSet<usize>) -> BTreeSet<Field> {
    let mut fields = BTreeSet::new();
    for &n in nodes {
        let node = &g.nodes[n];
        if let Some(spec) = &node.spec {
            fields.extend(spec.requires.iter().copied());
        }
        for s in &node.inputs {
            if let Source::Binding(b) = s {
                fields.insert(binding_field(*b));
            }
        }
    }
    fields
}

/// Vertex-to-fragment interpolators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Interp {
    PositionWS,
    NormalWS,
    TangentWS,
    Uv,
    ScreenPosition,
    Uv1,
    Uv2,
    Uv3,
    Color,
    VertexId,
}

impl Interp {
    fn member(self) -> &'static str {
        match self {
            Interp::PositionWS => "position_ws",
            Interp::NormalWS => "normal_ws",
            Interp::TangentWS => "tangent_ws",
            Interp::Uv => "uv",
            Interp::ScreenPosition => "screen_position",
            Interp::Uv1 => "uv1",
            Interp::Uv2 => "uv2",
            Interp::Uv3 => "uv3",
            Interp::Color => "color",
            Interp::VertexId => "vertex_id",
        }
    }
    fn ty(self) -> &'static str {
        match self {
            Interp::PositionWS | Interp::NormalWS => "vec3<f32>",
            Interp::Uv | Interp::Uv1 | Interp::Uv2 | Interp::Uv3 => "vec2<f32>",
            // An index is not interpolated: the fragment gets its triangle's provoking vertex.
            Interp::VertexId => "f32",
            _ => "vec4<f32>",
        }
    }
    /// The vertex stage's write.
    fn write(self) -> &'static str {
        match self {
            Interp::PositionWS => "output.position_ws = position_ws;",
            Interp::NormalWS => "output.normal_ws = transforms::object_to_world_normal(normal_os);",
            Interp::TangentWS => "output.tangent_ws = vec4<f32>(transforms::object_to_world_direction(tangent_os.xyz), tangent_os.w * transforms::odd_negative_scale());",
            Interp::Uv => "output.uv = input.uv;",
            Interp::ScreenPosition => "output.screen_position = sg_screen_position(output.position_cs);",
            Interp::Uv1 => "output.uv1 = extra.uv1_xy;",
            Interp::Uv2 => "output.uv2 = extra.uv2_xy;",
            Interp::Uv3 => "output.uv3 = extra.uv3_xy;",
            Interp::Color => "output.color = extra.color;",
            Interp::VertexId => "output.vertex_id = f32(input.vertex_id);",
        }
    }
}

fn field_deps(f: Field, stage: Stage) -> &'static [Field] {
    use Field::*;
    match (f, stage) {
        (PositionOS, Stage::Fragment) => &[PositionWS],
        (PositionWS, Stage::Vertex) => &[PositionOS],
        (PositionVS, _) => &[PositionWS],
        (NormalOS, Stage::Fragment) => &[NormalWS],
        (NormalWS, Stage::Vertex) => &[NormalOS],
        (NormalVS, _) => &[NormalWS],
        (TangentOS, Stage::Fragment) => &[TangentWS],
        (TangentWS, Stage::Vertex) => &[TangentOS],
        (TangentVS, _) => &[TangentWS],
        (BitangentWS, _) => &[NormalWS, TangentWS],
        (BitangentOS | BitangentVS, _) => &[BitangentWS],
        (ViewDirWS, _) => &[PositionWS],
        (ViewDirOS | ViewDirVS, _) => &[ViewDirWS],
        (ViewDirTS, _) => &[ViewDirWS, TangentWS, BitangentWS, NormalWS],
        (ScreenPosition, Stage::Vertex) => &[PositionWS],
        _ => &[],
    }
}

fn field_interps(f: Field) -> &'static [Interp] {
    match f {
        Field::PositionWS => &[Interp::PositionWS],
        Field::NormalWS => &[Interp::NormalWS],
        Field::TangentWS | Field::BitangentWS => &[Interp::TangentWS],
        Field::Uv0 => &[Interp::Uv],
        Field::ScreenPosition => &[Interp::ScreenPosition],
        Field::Uv1 => &[Interp::Uv1],
        Field::Uv2 => &[Interp::Uv2],
        Field::Uv3 => &[Interp::Uv3],
        Field::VertexColor => &[Interp::Color],
        Field::VertexId => &[Interp::VertexId],
        _ => &[],
    }
}

fn field_expr(f: Field, stage: Stage, two_sided: bool) -> &'static str {
    use Field::*;
    let v = stage == Stage::Vertex;
    match f {
        PositionOS if v => "input.position_os",
        PositionOS => "(globals::object.world_to_object * vec4<f32>(IN.position_ws, 1.0)).xyz",
        PositionWS if v => "transforms::object_to_world_position(IN.position_os)",
        PositionWS => "input.position_ws",
        PositionVS => "transforms::world_to_view(IN.position_ws)",
        NormalOS if v => "input.normal_os",
        NormalOS => "normalize(transpose(sg_mat3(globals::object.object_to_world)) * IN.normal_ws)",
        NormalWS if v => "transforms::object_to_world_normal(IN.normal_os)",
        NormalWS if two_sided => "normalize(input.normal_ws) * select(-1.0, 1.0, front_facing)",
        NormalWS => "normalize(input.normal_ws)",
        NormalVS => "normalize(sg_mat3(globals::frame.view) * IN.normal_ws)",
        TangentOS if v => "input.tangent_os.xyz",
        TangentOS => "normalize(sg_mat3(globals::object.world_to_object) * IN.tangent_ws)",
        TangentWS if v => "transforms::object_to_world_direction(IN.tangent_os)",
        TangentWS => "normalize(input.tangent_ws.xyz)",
        TangentVS => "normalize(sg_mat3(globals::frame.view) * IN.tangent_ws)",
        BitangentWS if v => {
            "cross(IN.normal_ws, IN.tangent_ws) * (input.tangent_os.w * transforms::odd_negative_scale())"
        }
        BitangentWS => "cross(IN.normal_ws, IN.tangent_ws) * input.tangent_ws.w",
        BitangentOS => "normalize(sg_mat3(globals::object.world_to_object) * IN.bitangent_ws)",
        BitangentVS => "normalize(sg_mat3(globals::frame.view) * IN.bitangent_ws)",
        ViewDirWS => "transforms::world_space_view_direction(IN.position_ws)",
        ViewDirOS => "normalize(sg_mat3(globals::object.world_to_object) * IN.view_dir_ws)",
        ViewDirVS => "normalize(sg_mat3(globals::frame.view) * IN.view_dir_ws)",
        ViewDirTS => "normalize(vec3<f32>(dot(IN.view_dir_ws, IN.tangent_ws), dot(IN.view_dir_ws, IN.bitangent_ws), dot(IN.view_dir_ws, IN.normal_ws)))",
        Uv0 => "vec4<f32>(input.uv, 0.0, 0.0)",
        ScreenPosition if v => "sg_screen_position(transforms::world_to_clip(IN.position_ws))",
        ScreenPosition => "input.screen_position",
        // Fragment-only node; the vertex stage never asks for it.
        FrontFace if v => "true",
        FrontFace => "front_facing",
        Uv1 if v => "vec4<f32>(extra.uv1_xy, 0.0, 0.0)",
        Uv2 if v => "vec4<f32>(extra.uv2_xy, 0.0, 0.0)",
        Uv3 if v => "vec4<f32>(extra.uv3_xy, 0.0, 0.0)",
        Uv1 => "vec4<f32>(input.uv1, 0.0, 0.0)",
        Uv2 => "vec4<f32>(input.uv2, 0.0, 0.0)",
        Uv3 => "vec4<f32>(input.uv3, 0.0, 0.0)",
        VertexColor if v => "extra.color",
        VertexColor => "input.color",
        VertexId if v => "f32(input.vertex_id)",
        VertexId => "input.vertex_id",
    }
}

/// `fields` plus their dependencies, dependencies first.
fn close_fields(fields: &BTreeSet<Field>, stage: Stage) -> Vec<Field> {
    fn visit(f: Field, stage: Stage, out: &mut Vec<Field>) {
        if out.contains(&f) {
            return;
        }
        for d in field_deps(f, stage) {
            visit(*d, stage, out);
        }
        out.push(f);
    }
    let mut out = Vec::new();
    for f in fields {
        visit(*f, stage, &mut out);
    }
    out
}

/// Which pass is generated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassKind {
    /// Lit: fragment_blinn_phong.
    ForwardLit,
    /// Depth into the shadow map (with a fragment stage only for alpha clipping).
    ShadowCaster,
    /// Unlit colour.
    Unlit,
    /// URP's DepthNormals prepass: depth and the world-space normal (the Lit stack's fragment
    /// Normal block in its space, else the mesh normal), with alpha clipping.
    DepthNormals,
    /// A node preview (Unlit, the node's value as colour).
    Preview,
    /// A full-screen graph's pass: the screen triangle, BaseColor and Alpha.
    FullScreen,
}

/// The fields a full-screen pass has, and how its fragment stage computes them: the screen
/// position from the triangle's uv, the world position from the camera depth texture (URP's
/// Fullscreen target does the same), the rest from those. A full-screen pass draws no mesh,
/// so mesh attributes (object space, normals, tangents, UV1-3, vertex colour and ID) and the
/// facing are refused.
fn full_screen_field_expr(f: Field) -> Option<&'static str> {
    use Field::*;
    Some(match f {
        Uv0 => "vec4<f32>(input.uv, 0.0, 0.0)",
        ScreenPosition => "vec4<f32>(input.uv, 0.0, 1.0)",
        PositionWS => {
            "fullscreen::reconstruct_position_ws(input.uv, globals::sample_scene_depth(input.uv))"
        }
        PositionVS => "transforms::world_to_view(IN.position_ws)",
        ViewDirWS => "transforms::world_space_view_direction(IN.position_ws)",
        ViewDirVS => "normalize(sg_mat3(globals::frame.view) * IN.view_dir_ws)",
        _ => return None,
    })
}

/// Nodes only a full-screen graph may use (Unity's URP Sample Buffer reads buffers only a
/// Full Screen Pass has).
const FULL_SCREEN_ONLY_NODES: &[&str] = &["URPSampleBuffer"];

/// What to preview.
#[derive(Debug, Clone)]
pub(crate) struct PreviewTarget {
    /// (node, output port) pairs: one for a node preview; several for a grid.
    pub outputs: Vec<(usize, usize)>,
    /// For a grid: its columns (cell `i` is pixel (i % columns, i / columns) of a
    /// columns x columns image on the preview quad); 0 for a single preview.
    pub columns: u32,
    pub keep_alpha: bool,
    /// Read the previewed graph's node constants from the material block
    /// (`crate::preview`) instead of writing them as literals.
    pub uniform_constants: bool,
}

/// One generated pass.
#[derive(Debug, Clone)]
pub(crate) struct GeneratedPass {
    pub source: String,
    pub has_fragment: bool,
    pub keywords_used: BTreeSet<String>,
    pub specular: bool,
    /// The specular workflow's `_SPECULAR_SETUP` define.
    pub specular_setup: bool,
    /// The constants read from the material block (uniform-constant previews), in the order
    /// the code reads them.
    pub constants: Vec<FoundConstant>,
}

struct Gen {
    customs: Vec<Arc<CustomFunction>>,
    /// The sub-graph functions to emit: each sub graph once per distinct call (dropdown
    /// choices and input connections).
    subgraphs: Vec<(Arc<SubGraphFunction>, SubCall)>,
    sub_names: HashMap<(usize, SubCall), String>,
    /// The call whose sub-graph function is being emitted (`None`: the graph itself).
    call: Option<SubCall>,
    keywords_used: BTreeSet<String>,
    errors: Vec<GraphError>,
    /// For uniform-constant previews, the address of the graph whose constants become
    /// uniforms (not those of its sub graphs), and the constants found so far.
    uniforms: Option<(usize, Vec<FoundConstant>)>,
}

fn ptr_key(s: &Arc<SubGraphFunction>) -> usize {
    Arc::as_ptr(s) as usize
}

impl Gen {
    /// The WGSL for constant `v` of input `i` of node `n`, held in variable `var`: a literal,
    /// or in a uniform-constant preview of `g` a read of its material field.
    fn constant_expr(
        &mut self,
        g: &ResolvedGraph,
        n: usize,
        port: &str,
        var: &str,
        v: &Value,
    ) -> String {
        // A gradient is a compile-time constant in Unity too (no material property holds one).
        if !self.uniforms_for(g) || v.ty() == ValueType::Gradient {
            return v.wgsl();
        }
        let Some((_, found)) = &mut self.uniforms else {
            return v.wgsl();
        };
        let node = &g.nodes[n];
        let reference = match found.iter().find(|f| f.variable == var) {
            Some(f) => f.reference.clone(),
            None => {
                let reference = unique_reference(var, v.ty(), &g.properties, found);
                found.push(FoundConstant {
                    node: node.id.clone(),
                    port: port.to_string(),
                    variable: var.to_string(),
                    reference: reference.clone(),
                    value: *v,
                });
                reference
            }
        };
        uniform_expr(&reference, v.ty())
    }

    /// Whether `g`'s constants are read from the material block (a uniform-constant preview
    /// of `g` itself, not of a sub graph it uses).
    fn uniforms_for(&self, g: &ResolvedGraph) -> bool {
        self.uniforms
            .as_ref()
            .is_some_and(|(top, _)| *top == g as *const ResolvedGraph as usize)
    }

    fn sub_name(&mut self, s: &Arc<SubGraphFunction>, call: SubCall) -> String {
        let key = (ptr_key(s), call);
        if let Some(n) = self.sub_names.get(&key) {
            return n.clone();
        }
        // Unity's style, `SG_Name`; helpers are lower-case `sg_*`, so the two never meet.
        let mut name = format!("SG_{}", s.name);
        let mut i = 2;
        while self.sub_names.values().any(|v| *v == name) {
            name = format!("SG_{}{i}", s.name);
            i += 1;
        }
        self.sub_names.insert(key.clone(), name.clone());
        self.subgraphs.push((s.clone(), key.1));
        name
    }

    fn port_var(g: &ResolvedGraph, n: usize, port: &str, input: bool) -> String {
        let node = &g.nodes[n];
        let Some(spec) = node.spec.as_ref() else {
            return format!("{}_{port}", node.var);
        };
        let clash = spec.inputs.iter().any(|p| p.name == port)
            && spec.outputs.iter().any(|p| p.name == port);
        let port: String = port
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        if clash && input {
            format!("{}_in_{port}", node.var)
        } else {
            format!("{}_{port}", node.var)
        }
    }

    /// (expression, sampler) of output `p` of node `n`.
    fn out_expr(g: &ResolvedGraph, n: usize, p: usize) -> (String, Option<String>) {
        let node = &g.nodes[n];
        // Code is generated only for graphs that resolved without errors: every node has a spec.
        let Some(spec) = node.spec.as_ref() else {
            return ("/* node without a spec */".into(), None);
        };
        match &spec.code {
            Code::Handle { expr, sampler } => (expr.clone(), sampler.clone()),
            Code::PassThrough if node.output_types[0].is_handle() => Self::input_expr(g, n, 0),
            // A texture output of a node that computes values too (Split Texture Transform's
            // TextureOnly) is its texture input, passed on.
            _ if node.output_types.get(p).is_some_and(|t| t.is_handle()) => {
                Self::input_expr(g, n, 0)
            }
            _ => (Self::port_var(g, n, &spec.outputs[p].name, false), None),
        }
    }

    /// Unity's per-texture `_ST` (`what` = `ST`) or `_TexelSize` (`TexelSize`) of texture input
    /// `i` of node `n`: `material.<reference>_ST` for a texture property, the `<param>_ST`
    /// parameter inside a sub graph, and the identity `_ST` for Split Texture Transform's
    /// TextureOnly (Unity resets its scaleTranslate).
    fn texture_transform(g: &ResolvedGraph, n: usize, i: usize, what: &str) -> String {
        if let Some(Source::Edge { node: m, port }) = g.nodes[n].inputs.get(i) {
            let from = &g.nodes[*m];
            let through = from.output_types.get(*port).is_some_and(|t| t.is_handle())
                && from
                    .spec
                    .as_ref()
                    .is_some_and(|s| !matches!(s.code, Code::Handle { .. }));
            if through {
                if from.type_name == "SplitTextureTransform" && what == "ST" {
                    return "vec4<f32>(1.0, 1.0, 0.0, 0.0)".into();
                }
                return Self::texture_transform(g, *m, 0, what);
            }
        }
        let (expr, sampler) = Self::input_expr(g, n, i);
        if sampler.as_deref()
            == Some(penumbra_shader::MaterialLayout::texture_sampler_name(&expr).as_str())
        {
            format!("material.{expr}_{what}")
        } else {
            format!("{expr}_{what}")
        }
    }

    /// (expression converted to the port's type, sampler for textures) of input `i` of `n`.
    fn input_expr(g: &ResolvedGraph, n: usize, i: usize) -> (String, Option<String>) {
        let node = &g.nodes[n];
        let Some(spec) = node.spec.as_ref() else {
            return ("/* node without a spec */".into(), None);
        };
        let want = node.input_types[i];
        match &node.inputs[i] {
            Source::Edge { node: m, port } => {
                let (e, s) = Self::out_expr(g, *m, *port);
                let from = g.nodes[*m].output_types[*port];
                if from.is_handle() {
                    (e, s)
                } else {
                    (convert_expr(&e, from, want).unwrap_or(e), None)
                }
            }
            Source::Constant(_) => (Self::port_var(g, n, &spec.inputs[i].name, true), None),
            Source::Binding(b) => {
                let e = binding_expr(*b);
                (convert_expr(&e, b.ty(), want).unwrap_or(e), None)
            }
            Source::TextureSampler => {
                // The node's (first) texture input: `Texture`, or Unity's `Heightmap`.
                let t = spec
                    .inputs
                    .iter()
                    .position(
                        |p| matches!(p.ty, crate::nodes::PortType::Fixed(t) if t.is_texture()),
                    )
                    .unwrap_or(0);
                let (_, s) = Self::input_expr(g, n, t);
                (
                    s.unwrap_or_else(|| "/* texture has no sampler */".into()),
                    None,
                )
            }
            Source::Missing => ("/* missing */".into(), None),
        }
    }

    /// Emits the code of node `n` of graph `g`.
    fn emit_node(&mut self, g: &ResolvedGraph, n: usize, out: &mut String) {
        let node = &g.nodes[n];
        let Some(spec) = node.spec.as_ref() else {
            return;
        };
        let detail = match &spec.code {
            Code::Keyword { reference, .. } => format!(" {reference}"),
            Code::Custom(c) => format!(" {}", c.function),
            Code::SubGraph(s) => format!(" {}", s.graph.doc.path.display()),
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "    // node `{}` ({}{detail})",
            node.id, node.type_name
        );
        for (i, source) in node.inputs.iter().enumerate() {
            if let Source::Constant(v) = source {
                if !node.input_types[i].is_handle() {
                    let var = Self::port_var(g, n, &spec.inputs[i].name, true);
                    let value = self.constant_expr(g, n, &spec.inputs[i].name, &var, v);
                    let _ = writeln!(out, "    let {var} = {value};");
                }
            }
        }
        // A Color, Boolean or Matrix node's value, in a uniform-constant preview.
        if let Some(v) = spec.value_setting.filter(|_| self.uniforms_for(g)) {
            let var = Self::port_var(g, n, &spec.outputs[0].name, false);
            let value = self.constant_expr(g, n, "value", &var, &v);
            let _ = writeln!(out, "    let {var} = {value};");
            return;
        }
        // `{Port#ST}` / `{Port#TexelSize}`: a texture input's Unity transform values.
        let inputs = |name: &str| match name.split_once('#') {
            Some((port, what)) => spec
                .input(port)
                .map(|i| Self::texture_transform(g, n, i, what)),
            None => spec.input(name).map(|i| Self::input_expr(g, n, i).0),
        };
        let outputs = |name: &str| spec.output(name).map(|_| Self::port_var(g, n, name, false));
        let prefix = format!("{}__", node.var);
        let fail = |this: &mut Self, m: String| {
            this.errors.push(
                GraphError::new(ErrorKind::Invalid, &g.doc.path, m)
                    .at_node(&node.id)
                    .at(g.doc.node_location(&node.id)),
            );
        };
        match &spec.code {
            Code::Exprs(_) | Code::Typed(_) => match match &spec.code {
                Code::Typed(f) => f(&node.input_types, node.output_types[0]),
                Code::Exprs(f) => f(node.ty),
                _ => Ok(Vec::new()),
            } {
                Ok(exprs) => {
                    for (p, e) in exprs.iter().enumerate() {
                        match substitute(e, &inputs, &outputs, node.ty, &prefix) {
                            Ok(text) => {
                                let _ = writeln!(
                                    out,
                                    "    let {} = {text};",
                                    Self::port_var(g, n, &spec.outputs[p].name, false)
                                );
                            }
                            Err(m) => fail(self, m),
                        }
                    }
                }
                Err(m) => fail(self, m),
            },
            Code::Lines(f) => {
                match f(node.ty).and_then(|t| substitute(&t, &inputs, &outputs, node.ty, &prefix)) {
                    Ok(text) => {
                        for line in text.lines() {
                            let _ = writeln!(out, "    {line}");
                        }
                    }
                    Err(m) => fail(self, m),
                }
            }
            Code::Handle { .. } => {}
            Code::PassThrough => {
                if !node.output_types[0].is_handle() {
                    let _ = writeln!(
                        out,
                        "    let {} = {};",
                        Self::port_var(g, n, "Out", false),
                        Self::input_expr(g, n, 0).0
                    );
                }
            }
            Code::Keyword { .. } => {} // emitted by emit_block
            Code::Choice(c) => {
                let picked = SubCall::pick(self.call.as_ref(), *c);
                let _ = writeln!(
                    out,
                    "    let {} = {};",
                    Self::port_var(g, n, "Out", false),
                    Self::input_expr(g, n, picked).0
                );
            }
            Code::Custom(c) => {
                match self.customs.iter().find(|o| o.key() == c.key()) {
                    Some(o)
                        if o.definition() != c.definition()
                            && matches!(c.source, crate::custom::CustomSource::Inline { .. }) =>
                    {
                        fail(
                            self,
                            format!(
                                "inline custom function `{}` is also defined, differently, by node `{}`; give one of them another `function` name",
                                c.function, o.node
                            ),
                        );
                    }
                    Some(_) => {}
                    None => self.customs.push(c.clone()),
                }
                let mut args: Vec<String> = Vec::new();
                for (i, _) in spec.inputs.iter().enumerate() {
                    args.push(Self::input_expr(g, n, i).0);
                }
                for (p, port) in spec.outputs.iter().enumerate() {
                    let var = Self::port_var(g, n, &port.name, false);
                    let _ = writeln!(out, "    var {var}: {};", node.output_types[p].wgsl());
                    args.push(format!("&{var}"));
                }
                let _ = writeln!(out, "    {}({});", c.function, args.join(", "));
            }
            Code::SubGraph(s) => {
                let call = SubCall {
                    dropdowns: spec.dropdowns.clone(),
                    connected: node
                        .inputs
                        .iter()
                        .map(|i| matches!(i, Source::Edge { .. }))
                        .collect(),
                };
                let name = self.sub_name(s, call);
                let mut args: Vec<String> = Vec::new();
                for (i, _) in spec.inputs.iter().enumerate() {
                    let light = s
                        .graph
                        .sub_inputs
                        .get(i)
                        .filter(|_| spec.per_light)
                        .and_then(|input| crate::subgraph::light_input_expr(&input.name));
                    if let Some(field) = light {
                        args.push(field.to_string());
                        continue;
                    }
                    let (e, sampler) = Self::input_expr(g, n, i);
                    args.push(e);
                    if node.input_types[i].is_texture() {
                        args.push(sampler.unwrap_or_else(|| "/* no sampler */".into()));
                        args.push(Self::texture_transform(g, n, i, "ST"));
                        args.push(Self::texture_transform(g, n, i, "TexelSize"));
                    }
                }
                args.push("IN".into());
                if spec.per_light {
                    self.emit_per_light_call(g, n, s, &name, &args, &prefix, out);
                    return;
                }
                let result = format!("{prefix}out");
                let _ = writeln!(out, "    let {result} = {name}({});", args.join(", "));
                for (p, slot) in s.graph.slots.iter().enumerate() {
                    let _ = writeln!(
                        out,
                        "    let {} = {result}.{};",
                        Self::port_var(g, n, &spec.outputs[p].name, false),
                        slot.slot.member
                    );
                }
            }
        }
    }

    /// A per-light SubGraph node (the Custom Lighting stage): the sub graph called once for
    /// the main light and, with `_CLUSTER_LIGHT_LOOP`, once for each additional light of the
    /// pixel's cluster that reaches it (as fragment_blinn_phong loops), each output summed.
    /// `args` already hold `light.*` for the light inputs.
    #[allow(clippy::too_many_arguments)]
    fn emit_per_light_call(
        &self,
        g: &ResolvedGraph,
        n: usize,
        s: &Arc<SubGraphFunction>,
        name: &str,
        args: &[String],
        prefix: &str,
        out: &mut String,
    ) {
        let spec_outputs = match g.nodes[n].spec.as_ref() {
            Some(spec) => &spec.outputs,
            None => return,
        };
        let vars: Vec<(String, &str)> = s
            .graph
            .slots
            .iter()
            .enumerate()
            .filter_map(|(p, slot)| {
                spec_outputs.get(p).map(|port| {
                    (
                        Self::port_var(g, n, &port.name, false),
                        slot.slot.member.as_str(),
                    )
                })
            })
            .collect();
        for ((var, _), slot) in vars.iter().zip(&s.graph.slots) {
            let ty = slot.slot.ty.wgsl();
            let _ = writeln!(out, "    var {var}: {ty} = {ty}();");
        }
        let call = args.join(", ");
        let add = |out: &mut String, indent: &str| {
            let _ = writeln!(out, "{indent}let {prefix}lit = {name}({call});");
            for (var, member) in &vars {
                let _ = writeln!(out, "{indent}{var} += {prefix}lit.{member};");
            }
        };
        out.push_str("    // Custom Lighting: the sub graph per light, summed (main light first).\n    {\n        let light = lighting::get_main_light_at(shadows::transform_world_to_shadow_coord(IN.position_ws), IN.position_ws);\n");
        add(out, "        ");
        out.push_str("    }\n#ifdef _CLUSTER_LIGHT_LOOP\n    {\n        let cluster = lights::light_cluster_index(IN.position_ws, lights::light_cluster_screen_position(IN.position_ws));\n        let count = lights::light_cluster_light_count(cluster);\n        for (var i = 0u; i < count; i++) {\n            let index = lights::light_cluster_light_index(cluster, i);\n            if (lighting::additional_light_reaches(index, IN.position_ws)) {\n                let light = lighting::get_additional_light_by_index(index, IN.position_ws);\n");
        add(out, "                ");
        out.push_str("            }\n        }\n    }\n#endif\n");
    }

    /// Emits nodes `set` of `g` (reachable from `roots`) in dependency order. Nodes that only
    /// one input of a Keyword node uses are emitted inside that side of its `#ifdef`, so a
    /// variant contains only the code its keywords select (as Unity's preprocessor branches).
    fn emit_nodes(
        &mut self,
        g: &ResolvedGraph,
        set: &BTreeSet<usize>,
        roots: &[Source],
        out: &mut String,
    ) {
        // Claims: node -> (keyword node, side), the innermost (smallest) exclusive side.
        let mut claims: HashMap<usize, (usize, usize)> = HashMap::new();
        let mut sizes: HashMap<usize, usize> = HashMap::new();
        for &k in set {
            if !matches!(
                g.nodes[k].spec.as_ref().map(|s| &s.code),
                Some(Code::Keyword { .. })
            ) {
                continue;
            }
            for side in 0..g.nodes[k].inputs.len() {
                let without = reachable_cut(g, roots.iter(), Some((k, side)));
                let exclusive: Vec<usize> = set
                    .iter()
                    .copied()
                    .filter(|x| !without.contains(x))
                    .collect();
                for x in &exclusive {
                    if sizes.get(x).is_none_or(|s| exclusive.len() < *s) {
                        sizes.insert(*x, exclusive.len());
                        claims.insert(*x, (k, side));
                    }
                }
            }
        }
        self.emit_block(g, set, &claims, None, out);
    }

    fn emit_block(
        &mut self,
        g: &ResolvedGraph,
        set: &BTreeSet<usize>,
        claims: &HashMap<usize, (usize, usize)>,
        context: Option<(usize, usize)>,
        out: &mut String,
    ) {
        for &n in &g.order {
            if !set.contains(&n) || claims.get(&n).copied() != context {
                continue;
            }
            let node = &g.nodes[n];
            let Some((
                spec,
                Code::Keyword {
                    reference,
                    conditions,
                },
            )) = node.spec.as_ref().map(|s| (s, &s.code))
            else {
                self.emit_node(g, n, out);
                continue;
            };
            self.keywords_used.insert(reference.clone());
            let _ = writeln!(out, "    // node `{}` (Keyword {reference})", node.id);
            for (i, source) in node.inputs.iter().enumerate() {
                if let Source::Constant(v) = source {
                    let var = Self::port_var(g, n, &spec.inputs[i].name, true);
                    let value = self.constant_expr(g, n, &spec.inputs[i].name, &var, v);
                    let _ = writeln!(out, "    let {var} = {value};");
                }
            }
            let var = Self::port_var(g, n, "Out", false);
            // One `#ifdef` per tested keyword, nested in the `#else` of the one before; the
            // last input is the innermost `#else` (Unity's `#if ... #elif ... #else`).
            for (side, condition) in conditions.iter().enumerate() {
                let _ = writeln!(out, "#ifdef {condition}");
                self.emit_block(g, set, claims, Some((n, side)), out);
                let _ = writeln!(
                    out,
                    "    let {var} = {};\n#else",
                    Self::input_expr(g, n, side).0
                );
            }
            let last = conditions.len();
            self.emit_block(g, set, claims, Some((n, last)), out);
            let _ = writeln!(out, "    let {var} = {};", Self::input_expr(g, n, last).0);
            for _ in conditions {
                let _ = writeln!(out, "#endif");
            }
        }
    }

    /// The expression for a slot (converted to its type).
    fn slot_expr(
        g: &ResolvedGraph,
        source: &Option<Source>,
        ty: ValueType,
        default: &Value,
    ) -> String {
        match source {
            Some(Source::Edge { node, port }) => {
                let (e, _) = Self::out_expr(g, *node, *port);
                let from = g.nodes[*node].output_types[*port];
                convert_expr(&e, from, ty).unwrap_or(e)
            }
            Some(Source::Constant(v)) => v.convert(ty).unwrap_or(*v).wgsl(),
            _ => default.wgsl(),
        }
    }

    /// WGSL of every sub graph used so far (and those they use).
    fn subgraph_functions(&mut self) -> String {
        let mut out = String::new();
        let mut done = 0;
        while done < self.subgraphs.len() {
            let (s, call) = self.subgraphs[done].clone();
            done += 1;
            let name = self.sub_name(&s, call.clone());
            let sg = &s.graph;
            let out_struct = format!("{name}_Output");
            let _ = writeln!(
                out,
                "// ---- sub graph {} ({})",
                sg.doc.name,
                sg.doc.path.display()
            );
            let _ = writeln!(out, "struct {out_struct} {{");
            for slot in &sg.slots {
                let _ = writeln!(out, "    {}: {},", slot.slot.member, slot.slot.ty.wgsl());
            }
            out.push_str("}\n");
            let mut params: Vec<String> = Vec::new();
            for input in &sg.sub_inputs {
                params.push(format!("{}: {}", input.param, input.ty.wgsl()));
                if input.ty.is_texture() {
                    // The texture's sampler and Unity's `_ST` / `_TexelSize` travel with it.
                    params.push(format!("{}_sampler: sampler", input.param));
                    params.push(format!("{}_ST: vec4<f32>", input.param));
                    params.push(format!("{}_TexelSize: vec4<f32>", input.param));
                }
            }
            params.push("IN: GraphInputs".into());
            let _ = writeln!(out, "fn {name}({}) -> {out_struct} {{", params.join(", "));
            let mut body = String::new();
            let roots: Vec<Source> = sg.slots.iter().filter_map(|x| x.source.clone()).collect();
            // Only the inputs this call's choices pick are generated.
            let picked = reachable_filtered(sg, roots.iter(), &|node, input| match sg.nodes[node]
                .spec
                .as_ref()
                .map(|s| &s.code)
            {
                Some(Code::Choice(c)) => SubCall::pick(Some(&call), *c) == input,
                _ => true,
            });
            let saved = self.call.replace(call);
            self.emit_nodes(sg, &picked, &roots, &mut body);
            self.call = saved;
            out.push_str(&body);
            let _ = writeln!(out, "    var result: {out_struct};");
            for slot in &sg.slots {
                let _ = writeln!(
                    out,
                    "    result.{} = {};",
                    slot.slot.member,
                    Self::slot_expr(sg, &slot.source, slot.slot.ty, &slot.slot.default)
                );
            }
            out.push_str("    return result;\n}\n\n");
        }
        out
    }
}

/// The preview colour of an expression of type `ty` (Shader Graph's preview rules).
fn preview_color(expr: &str, sampler: Option<&str>, ty: ValueType, keep_alpha: bool) -> String {
    match ty {
        ValueType::Float => format!("vec4<f32>(vec3<f32>({expr}), 1.0)"),
        ValueType::Vector2 => format!("vec4<f32>({expr}, 0.0, 1.0)"),
        ValueType::Vector3 => format!("vec4<f32>({expr}, 1.0)"),
        ValueType::Vector4 if keep_alpha => expr.to_string(),
        ValueType::Vector4 => format!("vec4<f32>(({expr}).xyz, 1.0)"),
        ValueType::Boolean => {
            format!("select(vec4<f32>(0.0, 0.0, 0.0, 1.0), vec4<f32>(1.0), {expr})")
        }
        ValueType::Texture2D => format!(
            "textureSample({expr}, {}, IN.uv0.xy)",
            sampler.unwrap_or("/* no sampler */")
        ),
        _ => "vec4<f32>(0.0)".to_string(),
    }
}

/// Whether a slot is left at its default or set to a constant equal to `v`.
fn is_constant(source: &Option<Source>, v: &Value) -> bool {
    match source {
        None => true,
        Some(Source::Constant(c)) => c == v,
        _ => false,
    }
}

/// Unity's Fragment Normal Space: which normal block a lit graph's fragment normal comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NormalSpace {
    Tangent,
    Object,
    World,
}

/// The graph's `fragment_normal_space`, refusing an unknown value and a normal block of another
/// space (Unity shows only the block of the chosen space).
fn fragment_normal_space(
    g: &ResolvedGraph,
    is_set: &dyn Fn(&str) -> bool,
    errors: &mut Vec<GraphError>,
) -> Option<NormalSpace> {
    let written = g.doc.settings.fragment_normal_space.as_deref();
    let space = match written {
        None | Some("tangent") => NormalSpace::Tangent,
        Some("object") => NormalSpace::Object,
        Some("world") => NormalSpace::World,
        Some(other) => {
            errors.push(
                GraphError::new(
                    ErrorKind::Invalid,
                    &g.doc.path,
                    format!("setting `fragment_normal_space` is `{other}`; expected one of `tangent`, `object`, `world`"),
                )
                .at_port("fragment_normal_space")
                .at(g.doc.locate("fragment_normal_space", other)),
            );
            return None;
        }
    };
    let wanted = match space {
        NormalSpace::Tangent => "NormalTS",
        NormalSpace::Object => "NormalOS",
        NormalSpace::World => "NormalWS",
    };
    for (block, setting) in [
        ("NormalTS", "tangent"),
        ("NormalOS", "object"),
        ("NormalWS", "world"),
    ] {
        if block != wanted && is_set(block) {
            errors.push(
                GraphError::new(
                    ErrorKind::Invalid,
                    &g.doc.path,
                    format!(
                        "output `{block}` is set, but the fragment normal space is `{}`; set \"fragment_normal_space\": \"{setting}\" or remove `{block}`",
                        written.unwrap_or("tangent")
                    ),
                )
                .at_port(block),
            );
            return None;
        }
    }
    Some(space)
}

/// The graph's `workflow`, refusing an unknown value and a block the workflow's stack does not
/// show (Metallic outside the metallic workflow, Specular in it).
fn lit_workflow(
    g: &ResolvedGraph,
    is_set: &dyn Fn(&str) -> bool,
    errors: &mut Vec<GraphError>,
) -> Option<Workflow> {
    let written = g.doc.settings.workflow.as_deref();
    let Some(workflow) = Workflow::parse(written) else {
        let names: Vec<&str> = Workflow::ALL.iter().map(|(_, n)| *n).collect();
        errors.push(
            GraphError::new(
                ErrorKind::Invalid,
                &g.doc.path,
                format!(
                    "setting `workflow` is `{}`; expected one of `{}`",
                    written.unwrap_or_default(),
                    names.join("`, `")
                ),
            )
            .at_port("workflow")
            .at(g.doc.locate("workflow", written.unwrap_or_default())),
        );
        return None;
    };
    for (block, fix) in [
        ("Metallic", "set \"workflow\": \"metallic\""),
        (
            "Specular",
            "set \"workflow\": \"specular\" (F0 as a colour) or \"simple\"",
        ),
    ] {
        if !workflow.has_block(block) && is_set(block) {
            errors.push(
                GraphError::new(
                    ErrorKind::Invalid,
                    &g.doc.path,
                    format!(
                        "output `{block}` is set, but the `{}` workflow has no {block} block; {fix}, or remove `{block}`",
                        written.unwrap_or("simple")
                    ),
                )
                .at_port(block),
            );
            return None;
        }
    }
    Some(workflow)
}

/// Generates one pass. Errors (fragment-only nodes in the vertex stage, code errors) are
/// appended to `errors`; `None` when the pass could not be generated. With `uniforms`, the
/// graph's node constants are read from the material block; the list holds the constants
/// earlier passes of the same shader found (their references are kept, so every pass reads a
/// constant from the same field), and the pass's `constants` returns it extended.
pub(crate) fn generate_pass(
    g: &ResolvedGraph,
    kind: PassKind,
    preview: Option<PreviewTarget>,
    uniforms: Option<Vec<FoundConstant>>,
    errors: &mut Vec<GraphError>,
) -> Option<GeneratedPass> {
    let settings = &g.doc.settings;
    let alpha_clip = settings.alpha_clip.unwrap_or(false);
    let two_sided = settings.two_sided.unwrap_or(false);
    let slot_index = |name: &str| g.slots.iter().position(|s| s.slot.name == name);
    let is_set = |name: &str| slot_index(name).is_some_and(|i| g.slots[i].source.is_some());
    // Checked once, with the lit forward pass (the other passes have no fragment normal).
    let (normal_space, workflow) = if kind == PassKind::ForwardLit {
        (
            fragment_normal_space(g, &is_set, errors)?,
            lit_workflow(g, &is_set, errors)?,
        )
    } else if kind == PassKind::DepthNormals && g.doc.kind == GraphKind::Lit {
        // The forward pass reports a bad setting; this pass only follows it.
        (
            fragment_normal_space(g, &is_set, &mut Vec::new())?,
            Workflow::Simple,
        )
    } else {
        (NormalSpace::Tangent, Workflow::Simple)
    };

    // Slots this pass computes.
    let vertex_slots: Vec<usize> = if kind == PassKind::Preview {
        Vec::new()
    } else {
        ["Position", "Normal", "Tangent"]
            .iter()
            .filter(|s| is_set(s))
            .filter_map(|s| slot_index(s))
            .collect()
    };
    let fragment_names: Vec<&str> = match (kind, g.doc.kind) {
        (PassKind::ForwardLit, _) => {
            let mut v = vec!["BaseColor"];
            match normal_space {
                NormalSpace::Tangent if is_set("NormalTS") => v.push("NormalTS"),
                NormalSpace::Object if is_set("NormalOS") => v.push("NormalOS"),
                NormalSpace::World if is_set("NormalWS") => v.push("NormalWS"),
                _ => {}
            }
            v.push("Emission");
            v.push(if workflow == Workflow::Metallic {
                "Metallic"
            } else {
                "Specular"
            });
            v.extend(["Smoothness", "Occlusion", "Alpha"]);
            if alpha_clip {
                v.push("AlphaClipThreshold");
            }
            v
        }
        (PassKind::Unlit, _) => {
            let mut v = vec!["Color", "Alpha"];
            if alpha_clip {
                v.push("AlphaClipThreshold");
            }
            v
        }
        (PassKind::ShadowCaster, _) if alpha_clip => vec!["Alpha", "AlphaClipThreshold"],
        (PassKind::FullScreen, _) => vec!["BaseColor", "Alpha"],
        (PassKind::DepthNormals, kind) => {
            let mut v = Vec::new();
            if kind == GraphKind::Lit {
                match normal_space {
                    NormalSpace::Tangent if is_set("NormalTS") => v.push("NormalTS"),
                    NormalSpace::Object if is_set("NormalOS") => v.push("NormalOS"),
                    NormalSpace::World if is_set("NormalWS") => v.push("NormalWS"),
                    _ => {}
                }
            }
            if alpha_clip {
                v.extend(["Alpha", "AlphaClipThreshold"]);
            }
            v
        }
        _ => Vec::new(),
    };
    let fragment_slots: Vec<usize> = fragment_names
        .iter()
        .filter_map(|s| slot_index(s))
        .collect();
    let has_fragment = kind != PassKind::ShadowCaster || alpha_clip;

    // Reachable nodes per stage.
    let vertex_nodes = reachable(
        g,
        vertex_slots
            .iter()
            .filter_map(|i| g.slots[*i].source.as_ref()),
    );
    let preview_sources: Option<Vec<Source>> = preview.as_ref().map(|p| {
        p.outputs
            .iter()
            .map(|&(node, port)| Source::Edge { node, port })
            .collect()
    });
    let fragment_nodes = match &preview_sources {
        Some(s) => reachable(g, s.iter()),
        None => reachable(
            g,
            fragment_slots
                .iter()
                .filter_map(|i| g.slots[*i].source.as_ref()),
        ),
    };

    // Fragment-only nodes must not reach the vertex stage.
    let mut ok = true;
    for &n in &vertex_nodes {
        let node = &g.nodes[n];
        if let Some(why) = node.spec.as_ref().and_then(|s| s.fragment_only.clone()) {
            let via: Vec<&str> = vertex_slots
                .iter()
                .filter(|i| {
                    let set = reachable(g, g.slots[**i].source.iter());
                    set.contains(&n)
                })
                .map(|i| g.slots[*i].slot.name.as_str())
                .collect();
            errors.push(
                GraphError::new(
                    ErrorKind::FragmentOnly,
                    &g.doc.path,
                    format!(
                        "`{}` is fragment-only ({why}), but it reaches the vertex stage through the {} slot; use a vertex-safe node (SampleTexture2DLOD for textures) or disconnect it from the vertex block",
                        node.type_name,
                        via.join(", ")
                    ),
                )
                .at_node(&node.id)
                .at(g.doc.node_location(&node.id)),
            );
            ok = false;
        }
    }
    // Full-screen nodes only in full-screen graphs, and full-screen graphs only with the
    // fields a screen triangle has.
    for &n in fragment_nodes.iter().chain(&vertex_nodes) {
        let node = &g.nodes[n];
        let full_screen_only = FULL_SCREEN_ONLY_NODES.contains(&node.type_name.as_str());
        let refusal = if kind == PassKind::FullScreen {
            requirements(g, &BTreeSet::from([n]))
                .into_iter()
                .find(|f| full_screen_field_expr(*f).is_none())
                .map(|f| {
                    format!(
                        "`{}` reads the mesh's `{}`, but a full-screen graph draws one screen-covering triangle, not a mesh; full-screen graphs have the screen position, UV0 (= the screen position), and the world position and view direction rebuilt from the camera depth",
                        node.type_name,
                        f.member()
                    )
                })
        } else if full_screen_only && !matches!(kind, PassKind::Preview) {
            Some(format!(
                "`{}` reads the buffers of a Full Screen Pass; use it in a graph of kind `fullscreen` (drawn by a `full_screen_pass` render feature)",
                node.type_name
            ))
        } else {
            None
        };
        if let Some(message) = refusal {
            errors.push(
                GraphError::new(ErrorKind::Invalid, &g.doc.path, message)
                    .at_node(&node.id)
                    .at(g.doc.node_location(&node.id)),
            );
            ok = false;
        }
    }
    if !ok {
        return None;
    }

    // Fields per stage.
    let mut vertex_fields = requirements(g, &vertex_nodes);
    let mut fragment_fields = requirements(g, &fragment_nodes);
    let lit_lighting = kind == PassKind::ForwardLit;
    // The fragment Normal block is honoured by the lit forward pass and the Lit DepthNormals.
    let lit_normals =
        lit_lighting || (kind == PassKind::DepthNormals && g.doc.kind == GraphKind::Lit);
    let normal_ts = lit_normals && normal_space == NormalSpace::Tangent && is_set("NormalTS");
    let normal_os = lit_normals && normal_space == NormalSpace::Object && is_set("NormalOS");
    let normal_ws = lit_normals && normal_space == NormalSpace::World && is_set("NormalWS");
    if kind == PassKind::Unlit {
        // URP's Unlit forward pass fogs too (MixFog at the fragment's world position).
        fragment_fields.insert(Field::PositionWS);
    }
    if lit_lighting {
        fragment_fields.extend([Field::PositionWS, Field::NormalWS, Field::ViewDirWS]);
    }
    if kind == PassKind::DepthNormals {
        fragment_fields.insert(Field::NormalWS);
    }
    if normal_ts {
        fragment_fields.extend([Field::TangentWS, Field::BitangentWS]);
    }
    if let Some(p) = &preview {
        let texture = p
            .outputs
            .iter()
            .any(|&(n, port)| g.nodes[n].output_types[port] == ValueType::Texture2D);
        if texture || p.columns > 0 {
            fragment_fields.insert(Field::Uv0);
        }
    }
    // Custom functions and sub graphs read their fields through IN too (sub graph
    // requirements are part of the SubGraph node's spec).
    let vertex_order = close_fields(&vertex_fields, Stage::Vertex);
    let fragment_order = if has_fragment {
        close_fields(&fragment_fields, Stage::Fragment)
    } else {
        Vec::new()
    };
    let full_screen = kind == PassKind::FullScreen;
    vertex_fields.extend(vertex_order.iter().copied());
    fragment_fields.extend(fragment_order.iter().copied());
    let mut interps: BTreeSet<Interp> = BTreeSet::new();
    for f in fragment_order.iter().filter(|_| !full_screen) {
        interps.extend(field_interps(*f).iter().copied());
    }
    let all_fields: BTreeSet<Field> = vertex_fields.union(&fragment_fields).copied().collect();

    let mut gen = Gen {
        customs: Vec::new(),
        subgraphs: Vec::new(),
        sub_names: HashMap::new(),
        call: None,
        keywords_used: BTreeSet::new(),
        errors: Vec::new(),
        uniforms: uniforms.map(|found| (g as *const ResolvedGraph as usize, found)),
    };

    // Description functions.
    let mut functions = String::new();
    if !vertex_slots.is_empty() {
        let _ = writeln!(
            functions,
            "// The vertex block: object-space position, normal and tangent."
        );
        functions.push_str("fn vertex_description(IN: GraphInputs) -> VertexDescription {\n");
        let roots: Vec<Source> = vertex_slots
            .iter()
            .filter_map(|i| g.slots[*i].source.clone())
            .collect();
        gen.emit_nodes(g, &vertex_nodes, &roots, &mut functions);
        functions.push_str("    var description: VertexDescription;\n");
        for &i in &vertex_slots {
            let s = &g.slots[i];
            let _ = writeln!(
                functions,
                "    description.{} = {};",
                s.slot.member,
                Gen::slot_expr(g, &s.source, s.slot.ty, &s.slot.default)
            );
        }
        functions.push_str("    return description;\n}\n\n");
    }
    if has_fragment {
        let _ = writeln!(functions, "// The fragment block.");
        functions.push_str("fn surface_description(IN: GraphInputs) -> SurfaceDescription {\n");
        let roots: Vec<Source> = match &preview_sources {
            Some(s) => s.clone(),
            None => fragment_slots
                .iter()
                .filter_map(|i| g.slots[*i].source.clone())
                .collect(),
        };
        gen.emit_nodes(g, &fragment_nodes, &roots, &mut functions);
        functions.push_str("    var surface: SurfaceDescription;\n");
        if let Some(p) = &preview {
            let colour = |&(n, port): &(usize, usize)| {
                let (e, s) = Gen::out_expr(g, n, port);
                let ty = g.nodes[n].output_types[port];
                preview_color(&e, s.as_deref(), ty, p.keep_alpha)
            };
            if p.columns == 0 {
                let _ = writeln!(
                    functions,
                    "    surface.preview = {};",
                    colour(&p.outputs[0])
                );
            } else {
                // A grid: the cell under this pixel picks its output (no control flow).
                let c = p.columns;
                let _ = writeln!(
                    functions,
                    "    let sg_cell = u32(floor(IN.uv0.x * {c}.0)) + {c}u * u32(floor(IN.uv0.y * {c}.0));\n    surface.preview = vec4<f32>(0.0);"
                );
                for (i, o) in p.outputs.iter().enumerate() {
                    let _ = writeln!(
                        functions,
                        "    surface.preview = select(surface.preview, {}, sg_cell == {i}u);",
                        colour(o)
                    );
                }
            }
        }
        for &i in &fragment_slots {
            let s = &g.slots[i];
            let _ = writeln!(
                functions,
                "    surface.{} = {};",
                s.slot.member,
                Gen::slot_expr(g, &s.source, s.slot.ty, &s.slot.default)
            );
        }
        functions.push_str("    return surface;\n}\n\n");
    }
    let subgraph_code = gen.subgraph_functions();
    errors.append(&mut gen.errors);

    // Assemble.
    let mut src = String::new();
    let pass_name = match kind {
        PassKind::ForwardLit => "ForwardLit",
        PassKind::ShadowCaster => "ShadowCaster",
        PassKind::Unlit => "Unlit",
        PassKind::DepthNormals => "DepthNormals",
        PassKind::Preview => "Preview",
        PassKind::FullScreen => "FullScreen",
    };
    let _ = writeln!(
        src,
        "// {}: pass {pass_name}, generated by penumbra-graph from {}.\n// Edit the graph, not this file. Nodes appear under `// node` comments.",
        g.doc.name,
        g.doc.path.display()
    );
    if let Some(p) = &preview {
        for &(n, port) in &p.outputs {
            let _ = writeln!(
                src,
                "// Preview of node `{}`, output `{}`.",
                g.nodes[n].id,
                g.nodes[n].output_name(port)
            );
        }
    }
    src.push_str("#import penumbra::globals\n#import penumbra::transforms\n#import penumbra::shadows\n#import penumbra::lights\n#import penumbra::lighting\n#import penumbra::fog\n#import penumbra::environment\n");
    if workflow != Workflow::Simple {
        src.push_str("#import penumbra::pbr\n");
    }
    if matches!(kind, PassKind::FullScreen | PassKind::Preview) {
        src.push_str("#import penumbra::fullscreen\n");
    }
    let mut imports: Vec<String> = Vec::new();
    for c in &gen.customs {
        for i in c.imports() {
            if !imports.contains(&i) {
                imports.push(i);
            }
        }
    }
    // A custom function importing a module the pass imports already would be an ambiguous
    // import for naga_oil: write each once.
    for i in &imports {
        if !src.lines().any(|line| line.trim() == i.trim()) {
            let _ = writeln!(src, "{i}");
        }
    }
    src.push('\n');
    if !full_screen {
        src.push_str("// Vertex to fragment: only what the fragment stage's nodes need.\nstruct Varyings {\n    @builtin(position) position_cs: vec4<f32>,\n");
        for (loc, i) in interps.iter().enumerate() {
            let flat = if *i == Interp::VertexId {
                "@interpolate(flat) "
            } else {
                ""
            };
            let _ = writeln!(
                src,
                "    @location({loc}) {flat}{}: {},",
                i.member(),
                i.ty()
            );
        }
        // The instance, so the fragment stage reads the same object values (URP's
        // UNITY_TRANSFER_INSTANCE_ID).
        let _ = writeln!(
            src,
            "    @location({}) @interpolate(flat) instance_id: u32,",
            interps.len()
        );
        src.push_str("}\n\n");
    }
    src.push_str("// Mesh and camera values the nodes read (Unity's SurfaceDescriptionInputs).\nstruct GraphInputs {\n");
    if all_fields.is_empty() {
        src.push_str("    unused: f32,\n");
    }
    for f in &all_fields {
        let _ = writeln!(src, "    {}: {},", f.member(), f.ty().wgsl());
    }
    src.push_str("}\n\n");
    if !vertex_slots.is_empty() {
        src.push_str("struct VertexDescription {\n");
        for &i in &vertex_slots {
            let _ = writeln!(
                src,
                "    {}: {},",
                g.slots[i].slot.member,
                g.slots[i].slot.ty.wgsl()
            );
        }
        src.push_str("}\n\n");
    }
    if has_fragment {
        src.push_str("struct SurfaceDescription {\n");
        if preview.is_some() {
            src.push_str("    preview: vec4<f32>,\n");
        }
        for &i in &fragment_slots {
            let _ = writeln!(
                src,
                "    {}: {},",
                g.slots[i].slot.member,
                g.slots[i].slot.ty.wgsl()
            );
        }
        if preview.is_none() && fragment_slots.is_empty() {
            src.push_str("    unused: f32,\n");
        }
        src.push_str("}\n\n");
    }

    // Entry points.
    let mut entries = String::new();
    if full_screen {
        entries.push_str("// URP's full-screen triangle.\n@vertex\nfn vertex(@builtin(vertex_index) vertex_index: u32) -> fullscreen::FullScreenVaryings {\n    return fullscreen::full_screen_triangle(vertex_index);\n}\n\n@fragment\nfn fragment(input: fullscreen::FullScreenVaryings) -> @location(0) vec4<f32> {\n    var IN: GraphInputs;\n");
        for f in &fragment_order {
            let expr = full_screen_field_expr(*f).unwrap_or("0.0");
            let _ = writeln!(entries, "    IN.{} = {expr};", f.member());
        }
        entries.push_str("    let surface = surface_description(IN);\n    return vec4<f32>(surface.base_color, surface.alpha);\n}\n");
        if functions.contains("globals::object.") {
            errors.push(GraphError::new(
                ErrorKind::Invalid,
                &g.doc.path,
                "a node of this full-screen graph reads the drawn object's values (the Object node or an object-space transform), but a full-screen pass draws no object; remove it",
            ));
            return None;
        }
    } else {
        // The second vertex stream (colour, UV1-UV3) is a parameter only where a field reads it.
        let extra = if vertex_order
            .iter()
            .chain(&fragment_order)
            .any(|f| f.extra_stream())
        {
            ", extra: globals::ExtraAttributes"
        } else {
            ""
        };
        let _ = writeln!(
        entries,
        "@vertex\nfn vertex(input: globals::Attributes{extra}) -> Varyings {{\n    globals::setup_instance_id(input.instance_id);"
    );
        if !vertex_slots.is_empty() {
            entries.push_str("    var IN: GraphInputs;\n");
            for f in &vertex_order {
                let _ = writeln!(
                    entries,
                    "    IN.{} = {};",
                    f.member(),
                    field_expr(*f, Stage::Vertex, two_sided)
                );
            }
            entries.push_str("    let description = vertex_description(IN);\n");
        }
        let vertex_member = |name: &str, fallback: &str| {
            if vertex_slots.iter().any(|i| g.slots[*i].slot.name == name) {
                match name {
                    "Tangent" => "vec4<f32>(description.tangent, input.tangent_os.w)".to_string(),
                    other => format!("description.{}", other.to_lowercase()),
                }
            } else {
                fallback.to_string()
            }
        };
        let _ = writeln!(
            entries,
            "    let position_os = {};",
            vertex_member("Position", "input.position_os")
        );
        let _ = writeln!(
            entries,
            "    let normal_os = {};",
            vertex_member("Normal", "input.normal_os")
        );
        let _ = writeln!(
            entries,
            "    let tangent_os = {};",
            vertex_member("Tangent", "input.tangent_os")
        );
        entries.push_str("    let position_ws = transforms::object_to_world_position(position_os);\n    var output: Varyings;\n    output.instance_id = input.instance_id;\n");
        if kind == PassKind::ShadowCaster {
            entries.push_str("    // ApplyShadowBias and the near-plane clamp, as URP's ShadowCaster pass.\n    output.position_cs = shadows::shadow_caster_clip_position(position_ws, transforms::object_to_world_normal(normal_os));\n");
        } else {
            entries.push_str("    output.position_cs = transforms::world_to_clip(position_ws);\n");
        }
        for i in &interps {
            let _ = writeln!(entries, "    {}", i.write());
        }
        entries.push_str("    return output;\n}\n\n");

        if has_fragment {
            let front = if two_sided || fragment_order.contains(&Field::FrontFace) {
                ", @builtin(front_facing) front_facing: bool"
            } else {
                ""
            };
            let ret = match kind {
                PassKind::ShadowCaster => "",
                _ => " -> @location(0) vec4<f32>",
            };
            let _ = writeln!(
            entries,
            "@fragment\nfn fragment(input: Varyings{front}){ret} {{\n    globals::setup_instance_id(input.instance_id);"
        );
            entries.push_str("    var IN: GraphInputs;\n");
            for f in &fragment_order {
                let _ = writeln!(
                    entries,
                    "    IN.{} = {};",
                    f.member(),
                    field_expr(*f, Stage::Fragment, two_sided)
                );
            }
            entries.push_str("    let surface = surface_description(IN);\n");
            if alpha_clip && kind != PassKind::Preview {
                entries.push_str("    // Alpha clipping (Unity's clip(Alpha - AlphaClipThreshold)).\n    if surface.alpha < surface.alpha_clip_threshold {\n        discard;\n    }\n");
            }
            match kind {
                PassKind::ForwardLit => {
                    entries.push_str("    var input_data: lighting::InputData;\n    input_data.position_ws = IN.position_ws;\n");
                    if normal_ts {
                        entries.push_str("    // Normal (tangent space) to world space with the interpolated tangent frame.\n    input_data.normal_ws = normalize(surface.normal_ts.x * IN.tangent_ws + surface.normal_ts.y * IN.bitangent_ws + surface.normal_ts.z * IN.normal_ws);\n");
                    } else if normal_os {
                        entries.push_str("    // Normal (object space) to world space, as URP's TransformObjectToWorldNormal.\n    input_data.normal_ws = normalize(transforms::object_to_world_normal(surface.normal_os_block));\n");
                    } else if normal_ws {
                        entries.push_str(
                            "    input_data.normal_ws = normalize(surface.normal_ws_block);\n",
                        );
                    } else {
                        entries.push_str("    input_data.normal_ws = IN.normal_ws;\n");
                    }
                    entries.push_str("    input_data.view_direction_ws = IN.view_dir_ws;\n    input_data.shadow_coord = shadows::transform_world_to_shadow_coord(IN.position_ws);\n");
                    entries.push_str("    var surface_data = lighting::default_surface_data();\n    surface_data.albedo = surface.base_color;\n");
                    if normal_ts {
                        entries.push_str("    surface_data.normal_ts = surface.normal_ts;\n");
                    }
                    entries.push_str("    surface_data.emission = surface.emission;\n");
                    entries.push_str(if workflow == Workflow::Metallic {
                        "    surface_data.metallic = surface.metallic;\n"
                    } else {
                        "    surface_data.specular = surface.specular;\n"
                    });
                    entries.push_str("    surface_data.smoothness = surface.smoothness;\n    surface_data.occlusion = surface.occlusion;\n    surface_data.alpha = surface.alpha;\n");
                    entries.push_str(if workflow == Workflow::Simple {
                        "    let lit = lighting::fragment_blinn_phong(input_data, surface_data);\n"
                    } else {
                        "    let lit = pbr::fragment_pbr(input_data, surface_data);\n"
                    });
                    entries.push_str("    // URP's MixFog, after lighting.\n    return vec4<f32>(fog::mix_fog(lit.rgb, IN.position_ws), lit.a);\n");
                }
                PassKind::Unlit => {
                    // URP's UniversalFragmentUnlit with its surface keywords (AlphaModulate for
                    // multiply blending, then the premultiply of Premultiply blending).
                    if crate::compile::surface(g, &mut Vec::new()).blend.is_some() {
                        entries.push_str("    var color = surface.color;\n#ifdef _ALPHAMODULATE_ON\n    color = mix(vec3<f32>(1.0), color, surface.alpha);\n#endif\n#ifdef _ALPHAPREMULTIPLY_ON\n    color *= surface.alpha;\n#endif\n    return vec4<f32>(fog::mix_fog(color, IN.position_ws), surface.alpha);\n");
                    } else {
                        entries.push_str("    return vec4<f32>(fog::mix_fog(surface.color, IN.position_ws), surface.alpha);\n");
                    }
                }
                PassKind::Preview => entries.push_str("    return surface.preview;\n"),
                PassKind::DepthNormals => {
                    // The normal the lit forward pass shades with (URP's DepthNormalsOnlyPass).
                    let normal = if normal_ts {
                        "surface.normal_ts.x * IN.tangent_ws + surface.normal_ts.y * IN.bitangent_ws + surface.normal_ts.z * IN.normal_ws"
                    } else if normal_os {
                        "transforms::object_to_world_normal(surface.normal_os_block)"
                    } else if normal_ws {
                        "surface.normal_ws_block"
                    } else {
                        "IN.normal_ws"
                    };
                    let _ = writeln!(
                        entries,
                        "    return globals::encode_scene_normal({normal});"
                    );
                }
                PassKind::ShadowCaster | PassKind::FullScreen => {}
            }
            entries.push_str("}\n");
        }
    }

    // Helpers used anywhere in the code (with their dependencies).
    let body = format!("{functions}{subgraph_code}{entries}");
    let mut used: Vec<&'static str> = Vec::new();
    fn add(name: &'static str, used: &mut Vec<&'static str>) {
        if used.contains(&name) {
            return;
        }
        if let Some((_, deps, _)) = crate::helpers::helper(name) {
            for d in *deps {
                add(d, used);
            }
        }
        used.push(name);
    }
    let custom_code: String = gen.customs.iter().map(|c| c.definition() + "\n").collect();
    for (name, _, _) in crate::helpers::all() {
        if body.contains(&format!("{name}(")) {
            add(name, &mut used);
        }
    }
    if !used.is_empty() {
        src.push_str("// ---- helper functions (Unity Shader Graph's node functions in WGSL)\n");
        for helper in used.iter().filter_map(|name| crate::helpers::helper(name)) {
            src.push_str(helper.2);
        }
        src.push('\n');
    }
    src.push_str(&custom_code);
    src.push_str(&body);

    let specular = kind == PassKind::ForwardLit
        && workflow == Workflow::Simple
        && !is_constant(
            &slot_index("Specular").and_then(|i| g.slots[i].source.clone()),
            &Value::Vector3([0.0; 3]),
        );
    let mut keywords_used = gen.keywords_used;
    for (s, _) in &gen.subgraphs {
        keywords_used.extend(s.keywords_used.iter().cloned());
    }
    Some(GeneratedPass {
        source: src,
        has_fragment,
        keywords_used,
        specular,
        specular_setup: workflow == Workflow::Specular,
        constants: gen.uniforms.map(|(_, found)| found).unwrap_or_default(),
    })
}
