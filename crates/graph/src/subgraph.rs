//! Sub graphs: a resolved `kind: subgraph` graph used by SubGraph nodes, compiled to one WGSL
//! function per pass (`fn SG_NAME(inputs..., IN: GraphInputs) -> SG_NAME_Output`).

use std::collections::{BTreeSet, HashMap};
use std::sync::Arc;

use crate::codegen::{reachable, requirements};
use crate::nodes::{Code, Field, NodeSpec, PortDefault, PortSpec, PortType};
use crate::resolve::{ResolvedGraph, Source};
use crate::types::{Value, ValueType};

/// A sub graph as a function.
#[derive(Debug)]
pub struct SubGraphFunction {
    /// The resolved sub graph.
    pub graph: ResolvedGraph,
    /// The function's base name (`main_lighting`), made unique per pass.
    pub name: String,
    /// Nodes reachable from the outputs.
    pub nodes: BTreeSet<usize>,
    /// `GraphInputs` fields its nodes read (including nested sub graphs).
    pub requires: BTreeSet<Field>,
    /// Why it is fragment-only (naming the inner node), if it is.
    pub fragment_only: Option<String>,
    /// Keywords its Keyword nodes (including nested) test.
    pub keywords_used: BTreeSet<String>,
    /// Sampler states its SamplerState nodes (including nested) need.
    pub sampler_states: Vec<(String, String)>,
    /// Hidden texture properties its Texture2DAsset nodes (including nested) need.
    pub texture_assets: Vec<penumbra_shader::PropertyDesc>,
}

impl SubGraphFunction {
    /// Analyses a resolved sub graph.
    pub fn new(graph: ResolvedGraph) -> SubGraphFunction {
        let roots: Vec<Source> = graph
            .slots
            .iter()
            .filter_map(|s| s.source.clone())
            .collect();
        let nodes = reachable(&graph, roots.iter());
        let requires = requirements(&graph, &nodes);
        let mut fragment_only = None;
        let mut keywords_used = BTreeSet::new();
        let mut sampler_states = Vec::new();
        let mut texture_assets = Vec::new();
        for &n in &nodes {
            let node = &graph.nodes[n];
            let Some(spec) = &node.spec else { continue };
            if fragment_only.is_none() {
                if let Some(why) = &spec.fragment_only {
                    fragment_only = Some(format!(
                        "it contains node `{}` ({}) in {}, which {why}",
                        node.id,
                        node.type_name,
                        graph.doc.path.display()
                    ));
                }
            }
            match &spec.code {
                Code::Keyword { reference, .. } => {
                    keywords_used.insert(reference.clone());
                }
                Code::SubGraph(s) => {
                    keywords_used.extend(s.keywords_used.iter().cloned());
                    sampler_states.extend(s.sampler_states.iter().cloned());
                    texture_assets.extend(s.texture_assets.iter().cloned());
                }
                _ => {}
            }
            if let Some(state) = &spec.sampler_state {
                sampler_states.push(state.clone());
            }
            if let Some(asset) = &spec.texture_asset {
                texture_assets.push(asset.clone());
            }
        }
        let name = crate::resolve::sanitize(&graph.doc.name);
        SubGraphFunction {
            graph,
            name,
            nodes,
            requires,
            fragment_only,
            keywords_used,
            sampler_states,
            texture_assets,
        }
    }

    /// The SubGraph node's ports and code, with its choice of option for each dropdown
    /// (`dropdowns`, in the sub graph's order).
    pub fn node_spec(self: &Arc<Self>, dropdowns: Vec<usize>) -> NodeSpec {
        let inputs = self
            .graph
            .sub_inputs
            .iter()
            .map(|i| {
                PortSpec::new(
                    &i.name,
                    PortType::Fixed(i.ty),
                    match i.default {
                        Some(v) => PortDefault::Value(v),
                        None => PortDefault::Required,
                    },
                )
            })
            .collect();
        let outputs = self
            .graph
            .slots
            .iter()
            .map(|s| {
                PortSpec::new(
                    &s.slot.name,
                    PortType::Fixed(s.slot.ty),
                    PortDefault::Required,
                )
            })
            .collect();
        let mut spec = NodeSpec::new(inputs, outputs, Code::SubGraph(self.clone()));
        spec.requires = self.requires.iter().copied().collect();
        spec.fragment_only = self.fragment_only.clone();
        spec.dropdowns = dropdowns.clone();
        let me = self.clone();
        spec.eval(move |a| {
            let mut ctx = a.ctx.clone();
            ctx.properties = HashMap::new();
            ctx.sub_call = Some(crate::nodes::SubCall {
                dropdowns: dropdowns.clone(),
                connected: a.connected.to_vec(),
            });
            for (input, value) in me.graph.sub_inputs.iter().zip(a.inputs) {
                ctx.properties.insert(input.name.clone(), *value);
            }
            let mut memo = HashMap::new();
            let mut out = Vec::new();
            for slot in &me.graph.slots {
                let v = match &slot.source {
                    Some(Source::Edge { node, port }) => {
                        me.graph.eval_node(*node, &ctx, &mut memo)?[*port]
                    }
                    Some(Source::Constant(v)) => *v,
                    _ => slot.slot.default,
                };
                out.push(
                    v.convert(slot.slot.ty)
                        .unwrap_or(Value::splat(slot.slot.ty, 0.0)),
                );
            }
            Ok(out)
        })
    }
}

/// The inputs a per-light sub graph (the Custom Lighting stage) receives from each light, by
/// name and type: the `Light` struct's fields (direction towards the light, colour x
/// intensity, distance attenuation, shadow attenuation).
pub const LIGHT_INPUTS: [(&str, ValueType, &str); 4] = [
    ("LightDirection", ValueType::Vector3, "light.direction"),
    ("LightColor", ValueType::Vector3, "light.color"),
    (
        "DistanceAttenuation",
        ValueType::Float,
        "light.distance_attenuation",
    ),
    (
        "ShadowAttenuation",
        ValueType::Float,
        "light.shadow_attenuation",
    ),
];

/// The light field a per-light sub graph's input takes, if it is one of LIGHT_INPUTS.
pub fn light_input_expr(name: &str) -> Option<&'static str> {
    LIGHT_INPUTS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, _, e)| *e)
}

/// Refuses a sub graph used per light that lacks one of LIGHT_INPUTS or has it with another
/// type, naming the input and the fix.
pub fn check_light_inputs(function: &SubGraphFunction) -> Result<(), String> {
    let inputs = &function.graph.sub_inputs;
    for (name, ty, _) in LIGHT_INPUTS {
        match inputs.iter().find(|i| i.name == name) {
            Some(i) if i.ty == ty => {}
            Some(i) => {
                return Err(format!(
                    "`per_light`: the sub graph `{}` has input `{name}` of type {}, but the light gives it as {}; change the input's type",
                    function.graph.doc.path.display(),
                    i.ty.name(),
                    ty.name()
                ))
            }
            None => {
                return Err(format!(
                    "`per_light`: the sub graph `{}` has no input `{name}` ({}); a Custom Lighting sub graph takes the light as inputs {}",
                    function.graph.doc.path.display(),
                    ty.name(),
                    LIGHT_INPUTS
                        .iter()
                        .map(|(n, t, _)| format!("`{n}` ({})", t.name()))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
        }
    }
    if function.graph.slots.is_empty() {
        return Err(format!(
            "`per_light`: the sub graph `{}` has no outputs to sum over the lights; add an output (the light's colour contribution)",
            function.graph.doc.path.display()
        ));
    }
    Ok(())
}

impl SubGraphFunction {
    /// The spec of a per-light SubGraph node: the sub graph's spec with its light inputs
    /// (LIGHT_INPUTS) bound by the compiler, run once per light in the fragment stage. Its CPU
    /// reference sees the main light only (previews have no additional lights).
    pub fn per_light_node_spec(self: &Arc<Self>, dropdowns: Vec<usize>) -> NodeSpec {
        let mut spec = self.node_spec(dropdowns);
        spec.per_light = true;
        spec.fragment_only = Some("sums the lights that reach each pixel".into());
        if !spec.requires.contains(&crate::nodes::Field::PositionWS) {
            spec.requires.push(crate::nodes::Field::PositionWS);
        }
        let light_ports: Vec<(usize, usize)> = self
            .graph
            .sub_inputs
            .iter()
            .enumerate()
            .filter_map(|(port, input)| {
                LIGHT_INPUTS
                    .iter()
                    .position(|(n, _, _)| *n == input.name)
                    .map(|which| (port, which))
            })
            .collect();
        // The light inputs take the light, not an edge: never required.
        for &(port, _) in &light_ports {
            let ty = self.graph.sub_inputs.get(port).map(|i| i.ty);
            if let (Some(input), Some(ty)) = (spec.inputs.get_mut(port), ty) {
                input.default = PortDefault::Value(Value::splat(ty, 0.0));
            }
        }
        if let Some(inner) = spec.eval.take() {
            spec.eval = Some(Arc::new(move |a: &crate::nodes::EvalArgs<'_>| {
                let c = a.ctx;
                let mut inputs = a.inputs.to_vec();
                for &(port, which) in &light_ports {
                    if let Some(slot) = inputs.get_mut(port) {
                        *slot = match which {
                            0 => Value::Vector3(c.main_light_direction.to_array()),
                            1 => Value::Vector3(c.main_light_color.to_array()),
                            2 => Value::Float(1.0),
                            _ => Value::Float(c.main_light_shadow),
                        };
                    }
                }
                let args = crate::nodes::EvalArgs {
                    inputs: &inputs,
                    ..*a
                };
                inner(&args)
            }));
        }
        spec
    }
}
