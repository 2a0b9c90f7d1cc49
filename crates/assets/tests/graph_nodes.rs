//! Shader graph nodes on the GPU: every pure node's outputs over generated inputs and edge cases
//! (penumbra_graph::test_support; constant inputs bound with `let`), 256 one-node cases per
//! preview grid rendered to a 16 x 16 EXR on the preview quad, against their CPU reference
//! (`ResolvedGraph::evaluate`) within 1e-4 x max(1, |v|) (looser for sine hashes), NaN and
//! infinity by class; type rules
//! (promotion, truncation) on the GPU; and the cel graph (ramp rows, diffuse bands, Use Fresnel,
//! every node's preview). Needs a GPU adapter (lavapipe on CPU-only machines); fails without one.

mod common;

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Arc;

use common::{gpu, render_graph_preview};
use penumbra_graph::eval::{preview_color, values_close, EvalContext};
use penumbra_graph::nodes::library;
use penumbra_graph::test_support::{
    self, close_within, gpu_not_generated, random_graph, PoolNode, Source,
};
use penumbra_graph::{
    compile_preview_grid, compile_preview_with, single_node_graph, CompiledGraph, PreviewOptions,
    ResolvedGraph, Value,
};
use penumbra_render::{GpuContext, OutputImage, OutputKind, PreviewMesh};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use serde_json::{json, Map, Value as J};

const SIZE: u32 = 8;

/// Renders a compiled preview to float RGBA (width, rgba).
fn render(ctx: &GpuContext, compiled: CompiledGraph, mesh: PreviewMesh, size: u32) -> Vec<f32> {
    match render_graph_preview(ctx, compiled, Some(mesh), size, OutputKind::Exr)
        .unwrap_or_else(|e| panic!("preview render: {e}"))
    {
        OutputImage::Float {
            rgba,
            width,
            height,
        } => {
            assert_eq!((width, height), (size, size));
            rgba
        }
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    }
}

fn pixel(rgba: &[f32], size: u32, x: u32, y: u32) -> [f32; 4] {
    let i = ((y * size + x) * 4) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]]
}

fn colour_close(got: [f32; 4], want: [f32; 4]) -> bool {
    values_close(&Value::Vector4(got), &Value::Vector4(want))
}

// ---- every node ---------------------------------------------------------------------------------

/// Cells per side of a comparison grid: one pipeline and one render check up to 256 outputs.
const GRID: u32 = 16;

/// Renders a grid of (node id, output) previews of `graph` and compares each cell with the CPU
/// reference. Returns the number of comparisons.
fn check_grid(
    ctx: &GpuContext,
    graph: &Arc<ResolvedGraph>,
    cells: &[(String, String, String, f32)],
    failures: &mut Vec<String>,
) -> usize {
    let outputs: Vec<(&str, &str)> = cells
        .iter()
        .map(|(n, p, _, _)| (n.as_str(), p.as_str()))
        .collect();
    let compiled = compile_preview_grid(graph, &outputs, GRID, true)
        .unwrap_or_else(|e| panic!("grid of {}: {e}", cells[0].2));
    let rgba = render(ctx, compiled, PreviewMesh::Quad, GRID);
    for (i, (node, port, label, tol)) in cells.iter().enumerate() {
        let want = graph
            .evaluate(node, port, &EvalContext::default())
            .unwrap_or_else(|e| panic!("{label} {port}: CPU reference: {e}"));
        let expected = preview_color(&want, true);
        let got = pixel(&rgba, GRID, i as u32 % GRID, i as u32 / GRID);
        if !(0..4).all(|c| close_within(got[c], expected[c], *tol)) {
            failures.push(format!(
                "{label} port {port}: GPU {got:?}, CPU {expected:?} ({want:?})"
            ));
        }
    }
    cells.len()
}

/// Every node's outputs over generated inputs and edge cases (test_support's tables) against
/// its CPU reference, many cases per grid render.
#[test]
fn every_node_matches_its_cpu_reference_on_the_gpu() {
    let ctx = gpu();
    let mut covered = BTreeSet::new();
    let mut cases = Vec::new();
    for def in library() {
        if gpu_not_generated(def.name).is_some() {
            continue;
        }
        cases.extend(test_support::gpu_cases(def.name));
        covered.insert(def.name);
    }
    // Pack cases into grids of at most GRID x GRID outputs.
    let mut failures = Vec::new();
    let mut checked = 0;
    let mut grids = 0;
    let mut start = 0;
    while start < cases.len() {
        let mut end = start;
        let mut cells = 0;
        while end < cases.len() {
            let n = outputs_of(&cases[end]);
            if cells + n > (GRID * GRID) as usize {
                break;
            }
            cells += n;
            end += 1;
        }
        let chunk = &cases[start..end];
        let graph = test_support::grid_graph(chunk).unwrap_or_else(|e| panic!("{e}"));
        let mut cells = Vec::new();
        for (i, case) in chunk.iter().enumerate() {
            let id = format!("c{i}");
            let spec = graph.nodes[graph.node(&id).unwrap()].spec.clone().unwrap();
            let tol = test_support::gpu_tolerance(case.node_type, &case.settings);
            let node = &graph.nodes[graph.node(&id).unwrap()];
            for (port, ty) in spec.outputs.iter().zip(&node.output_types) {
                // A matrix or handle has no preview colour: comparing it would prove nothing.
                assert!(
                    !ty.is_matrix() && !ty.is_handle(),
                    "{} output {} is a {ty}: list the node in GPU_NOT_GENERATED with how it is checked",
                    case.node_type,
                    port.name
                );
                cells.push((id.clone(), port.name.clone(), case.label(), tol));
            }
        }
        checked += check_grid(&ctx, &graph, &cells, &mut failures);
        grids += 1;
        start = end;
    }

    // UV on the quad: uv (0, 0) is the top-left, so pixel (x, y) has uv ((x + .5) / 8, (y + .5) / 8).
    let graph = single_node_graph("UV", Map::new(), &[]).unwrap();
    let compiled = compile_preview_with(
        &graph,
        PreviewOptions {
            node: "node",
            port: None,
            keep_alpha: true,
        },
    )
    .unwrap();
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
    for (x, y) in [(0, 0), (7, 0), (0, 7), (3, 5)] {
        let eval_ctx = EvalContext {
            uv: glam::Vec2::new((x as f32 + 0.5) / 8.0, (y as f32 + 0.5) / 8.0),
            ..EvalContext::default()
        };
        let want = preview_color(&graph.evaluate("node", "Out", &eval_ctx).unwrap(), true);
        let got = pixel(&rgba, SIZE, x, y);
        if !colour_close(got, want) {
            failures.push(format!("UV at pixel ({x}, {y}): GPU {got:?}, CPU {want:?}"));
        }
        checked += 1;
    }
    covered.insert("UV");

    // No CPU reference: derivatives of a constant are 0; the white default texture samples 1;
    // the preview quad faces the camera.
    for (name, want) in [
        ("DDX", [0.0, 0.0, 0.0, 1.0]),
        ("DDY", [0.0, 0.0, 0.0, 1.0]),
        ("DDXY", [0.0, 0.0, 0.0, 1.0]),
        ("SampleTexture2D", [1.0; 4]),
        ("SampleTexture2DLOD", [1.0; 4]),
        ("IsFrontFace", [1.0; 4]),
    ] {
        if penumbra_graph::nodes::node_def(name).is_none() {
            continue;
        }
        let inputs = if name.starts_with("DD") {
            vec![("In", v3(0.5, -2.0, 3.0))]
        } else {
            Vec::new()
        };
        let graph = single_node_graph(name, Map::new(), &inputs).unwrap();
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node: "node",
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        let got = pixel(&rgba, SIZE, 4, 4);
        if !colour_close(got, want) {
            failures.push(format!("{name}: GPU {got:?}, want {want:?}"));
        }
        checked += 1;
        covered.insert(name);
    }

    let library_names: BTreeSet<&str> = library().iter().map(|d| d.name).collect();
    let missing: Vec<&&str> = library_names
        .iter()
        .filter(|n| !covered.contains(*n) && gpu_not_generated(n).is_none())
        .collect();
    println!(
        "graph nodes on the GPU: {} of {} node types compared, {} one-node cases in {grids} grid \
         renders, {checked} comparisons; checked otherwise: {:?}",
        covered.len(),
        library_names.len(),
        cases.len(),
        test_support::GPU_NOT_GENERATED
    );
    assert!(
        missing.is_empty(),
        "node types neither tested nor listed: {missing:?}"
    );
    assert!(checked > 1000, "only {checked} comparisons");
    assert!(
        failures.is_empty(),
        "{} of {checked} GPU values differ from the CPU reference:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn v3(x: f32, y: f32, z: f32) -> Value {
    Value::Vector3([x, y, z])
}

fn outputs_of(case: &test_support::NodeCase) -> usize {
    let def = penumbra_graph::nodes::node_def(case.node_type).unwrap();
    let spec = (def.build)(&penumbra_graph::nodes::Settings::new(&case.settings)).unwrap();
    spec.outputs.len()
}

// ---- type rules -----------------------------------------------------------------------------------

fn graph_from(json: J) -> Arc<ResolvedGraph> {
    let text = serde_json::to_string(&json).unwrap();
    penumbra_graph::parse(
        &text,
        Path::new("types.graph.json"),
        &penumbra_graph::FsFiles,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// `from` (a Float, Vector2 or Vector4 constant node) connected to `to`'s port, previewed.
fn render_connection(
    ctx: &GpuContext,
    source: J,
    target: J,
    to_port: &str,
) -> ([f32; 4], [f32; 4]) {
    let graph = graph_from(json!({
        "format": 1,
        "kind": "unlit",
        "name": "type rules",
        "nodes": [source, target],
        "edges": [{"from": "src.Out", "to": format!("dst.{to_port}")}],
    }));
    let want = graph
        .evaluate("dst", "Out", &EvalContext::default())
        .unwrap();
    let compiled = compile_preview_with(
        &graph,
        PreviewOptions {
            node: "dst",
            port: None,
            keep_alpha: true,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let rgba = render(ctx, compiled, PreviewMesh::Quad, SIZE);
    (pixel(&rgba, SIZE, 4, 4), preview_color(&want, true))
}

#[test]
fn type_rules_promote_truncate_and_resolve_on_the_gpu() {
    let ctx = gpu();
    // A vector3 port: ColorspaceConversion between the same spaces returns its input.
    let identity3 =
        json!({"id": "dst", "type": "ColorspaceConversion", "from": "linear", "to": "linear"});

    // Promotion: a float into a vector3 port fills every channel.
    let (got, want) = render_connection(
        &ctx,
        json!({"id": "src", "type": "Float", "inputs": {"X": 0.7}}),
        identity3.clone(),
        "In",
    );
    assert!(
        colour_close(got, [0.7, 0.7, 0.7, 1.0]),
        "promotion: GPU {got:?}"
    );
    assert!(
        colour_close(want, [0.7, 0.7, 0.7, 1.0]),
        "promotion: CPU {want:?}"
    );

    // Truncation: a vector4 into a vector3 port takes xyz (the preview's alpha is then 1).
    let (got, want) = render_connection(
        &ctx,
        json!({"id": "src", "type": "Vector4", "inputs": {"X": 0.1, "Y": 0.2, "Z": 0.3, "W": 0.4}}),
        identity3,
        "In",
    );
    assert!(
        colour_close(got, [0.1, 0.2, 0.3, 1.0]),
        "truncation: GPU {got:?}"
    );
    assert!(
        colour_close(want, [0.1, 0.2, 0.3, 1.0]),
        "truncation: CPU {want:?}"
    );

    // Truncation into a vector2 port (Remap's InMinMax): a vector4 (0, 2, 9, 9) is the range
    // (0, 2), so In 1 maps to the middle of OutMinMax (0, 1).
    let (got, want) = render_connection(
        &ctx,
        json!({"id": "src", "type": "Vector4", "inputs": {"X": 0.0, "Y": 2.0, "Z": 9.0, "W": 9.0}}),
        json!({"id": "dst", "type": "Remap", "inputs": {"In": 1.0}}),
        "InMinMax",
    );
    assert!(
        colour_close(got, [0.5, 0.5, 0.5, 1.0]),
        "vector2 truncation: GPU {got:?}"
    );
    assert!(colour_close(want, got), "vector2 truncation: CPU {want:?}");

    // Dynamic vector: a vector2 into Add.A with a float constant B resolves Add to vector2
    // (the constant fills both channels, the preview shows (x, y, 0, 1)).
    let (got, want) = render_connection(
        &ctx,
        json!({"id": "src", "type": "Vector2", "inputs": {"X": 0.25, "Y": 0.5}}),
        json!({"id": "dst", "type": "Add", "inputs": {"B": 0.125}}),
        "A",
    );
    assert!(
        colour_close(got, [0.375, 0.625, 0.0, 1.0]),
        "dynamic vector2: GPU {got:?}"
    );
    assert!(colour_close(want, got), "dynamic vector2: CPU {want:?}");
}

// ---- the cel graph --------------------------------------------------------------------------------

const CEL_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/graphs/cel");

/// A copy of the cel graph's files in a fresh temp dir, with `edit` applied to the graph JSON.
fn cel_copy(tag: &str, edit: impl FnOnce(&mut J)) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-cel-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(CEL_DIR).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dir.join(entry.file_name())).unwrap();
    }
    let path = dir.join("cel.graph.json");
    let mut graph: J = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut graph);
    std::fs::write(&path, serde_json::to_string_pretty(&graph).unwrap()).unwrap();
    path
}

fn set_property_default(graph: &mut J, reference: &str, value: J) {
    let props = graph["properties"].as_array_mut().unwrap();
    let p = props
        .iter_mut()
        .find(|p| p["reference"] == reference)
        .unwrap_or_else(|| panic!("no property {reference}"));
    p["default"] = value;
}

fn preview(
    ctx: &GpuContext,
    graph: &Arc<ResolvedGraph>,
    node: &str,
    mesh: PreviewMesh,
    size: u32,
    disable: &[&str],
) -> Vec<f32> {
    let mut compiled = compile_preview_with(
        graph,
        PreviewOptions {
            node,
            port: None,
            keep_alpha: false,
        },
    )
    .unwrap_or_else(|e| panic!("preview of {node}: {e}"));
    compiled
        .default_keywords
        .retain(|k| !disable.contains(&k.as_str()));
    render(ctx, compiled, mesh, size)
}

fn srgb_byte_to_linear(b: u8) -> f32 {
    penumbra_graph::eval::srgb_to_linear(b as f32 / 255.0)
}

fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

#[test]
fn cel_ramp_rows_are_sampled_where_intended() {
    let ctx = gpu();
    let (top, bottom) = ([200u8, 40, 10], [20u8, 120, 230]);
    let path = cel_copy("rows", |g| {
        set_property_default(g, "_LightRamp", json!("test_ramp.png"))
    });
    let mut ramp = image::RgbImage::new(16, 2);
    for x in 0..16 {
        ramp.put_pixel(x, 0, image::Rgb(top));
        ramp.put_pixel(x, 1, image::Rgb(bottom));
    }
    ramp.save(path.with_file_name("test_ramp.png")).unwrap();
    let graph = penumbra_graph::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let linear = |c: [u8; 3]| c.map(srgb_byte_to_linear);
    for (node, row, other) in [
        ("diffuse_ramp", linear(bottom), linear(top)),
        ("specular_ramp", linear(top), linear(bottom)),
    ] {
        let rgba = preview(&ctx, &graph, node, PreviewMesh::Quad, SIZE, &[]);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let p = pixel(&rgba, SIZE, x, y);
                let near = |c: [f32; 3]| (0..3).all(|i| (p[i] - c[i]).abs() < 2e-3);
                assert!(
                    near(row) && !near(other),
                    "{node} at pixel ({x}, {y}) is {p:?}: want its row {row:?}, not {other:?}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn cel_diffuse_on_a_lit_sphere_shows_only_the_ramp_bands() {
    let ctx = gpu();
    let graph = penumbra_graph::load(&Path::new(CEL_DIR).join("cel.graph.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    // The diffuse term samples the ramp's bottom row: its distinct luminance levels.
    let ramp = image::open(Path::new(CEL_DIR).join("lighting_ramp.png"))
        .unwrap()
        .to_rgb8();
    // Its bands: the colours of runs of at least 4 texels (the texels between bands are
    // anti-aliased transitions, which linear filtering reaches only at band edges).
    let row: Vec<f32> = (0..ramp.width())
        .map(|x| {
            luminance(
                ramp.get_pixel(x, ramp.height() - 1)
                    .0
                    .map(srgb_byte_to_linear),
            )
        })
        .collect();
    let mut levels: Vec<f32> = Vec::new();
    let mut start = 0;
    for x in 1..=row.len() {
        if x == row.len() || row[x] != row[start] {
            if x - start >= 4 && !levels.iter().any(|l| (l - row[start]).abs() < 1e-6) {
                levels.push(row[start]);
            }
            start = x;
        }
    }
    levels.sort_by(f32::total_cmp);
    assert!(levels.len() >= 2, "ramp bands {levels:?} of row {row:?}");
    // Every distinct level of the row, transitions included.
    let mut all_levels = row.clone();
    all_levels.sort_by(f32::total_cmp);
    all_levels.dedup_by(|a, b| (*a - *b).abs() < 1e-6);

    let size = 64;
    let rgba = preview(&ctx, &graph, "diffuse_ramp", PreviewMesh::Sphere, size, &[]);
    let mut covered = 0;
    let mut on_level = 0;
    let mut hits = vec![0usize; levels.len()];
    for i in 0..(size * size) as usize {
        if rgba[i * 4 + 3] < 0.5 {
            continue;
        }
        covered += 1;
        let l = luminance([rgba[i * 4], rgba[i * 4 + 1], rgba[i * 4 + 2]]);
        if all_levels.iter().any(|v| (l - v).abs() <= 2.0 / 255.0) {
            on_level += 1;
        }
        if let Some(k) = levels.iter().position(|v| (l - v).abs() <= 2.0 / 255.0) {
            hits[k] += 1;
        }
    }
    let share = on_level as f32 / covered as f32;
    let band_share = hits.iter().sum::<usize>() as f32 / covered as f32;
    println!(
        "diffuse: {covered} covered pixels, {share:.3} on the ramp's {} levels, {band_share:.3} on \
         its bands {levels:?} (hits {hits:?})",
        all_levels.len()
    );
    assert!(
        covered as f32 > 0.7 * (size * size) as f32,
        "the sphere covers {covered} pixels"
    );
    assert!(
        share >= 0.95,
        "only {share} of the sphere's diffuse is on the ramp levels {all_levels:?}"
    );
    // The ramp's anti-aliased transition texels take a few percent; the bands the rest.
    assert!(
        band_share >= 0.85,
        "only {band_share} of the diffuse is on the bands {levels:?}"
    );
    // The lit side and the dark side both show: at least two bands are used.
    assert!(
        hits.iter().filter(|h| **h > covered / 50).count() >= 2,
        "bands used {hits:?}"
    );
}

#[test]
fn cel_rim_is_gone_with_use_fresnel_off() {
    let ctx = gpu();
    // Rim Strength 1: Fresnel power 1, so the rim is 1 - N.V (strong at grazing angles).
    let path = cel_copy("fresnel", |g| {
        set_property_default(g, "_RimStrength", json!(1.0))
    });
    let graph = penumbra_graph::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(graph.keywords.iter().any(|k| k.reference == "FRESNEL_ON"));
    let size = 32u32;
    let radius = size as f32 / 2.0;
    // Pixels by N.V on the sphere (orthographic: N.V = sqrt(1 - r^2)).
    let classify = |x: u32, y: u32| {
        let dx = (x as f32 + 0.5 - radius) / radius;
        let dy = (y as f32 + 0.5 - radius) / radius;
        (dx * dx + dy * dy).sqrt()
    };
    let mut grazing = Vec::new();
    let mut centre = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let r = classify(x, y);
            if (0.85..0.97).contains(&r) {
                grazing.push((x, y));
            } else if r < 0.3 {
                centre.push((x, y));
            }
        }
    }
    let mean = |rgba: &[f32], px: &[(u32, u32)]| {
        px.iter()
            .map(|&(x, y)| pixel(rgba, size, x, y)[0])
            .sum::<f32>()
            / px.len() as f32
    };
    let rim_on = preview(&ctx, &graph, "use_fresnel", PreviewMesh::Sphere, size, &[]);
    let rim_off = preview(
        &ctx,
        &graph,
        "use_fresnel",
        PreviewMesh::Sphere,
        size,
        &["FRESNEL_ON"],
    );
    let (on, off) = (mean(&rim_on, &grazing), mean(&rim_off, &grazing));
    println!("rim at grazing angles: on {on:.3}, off {off:.3}");
    assert!(
        on > 0.4,
        "with Use Fresnel on the rim at grazing angles is {on}"
    );
    let max_off = (0..size * size)
        .map(|i| rim_off[i as usize * 4].abs())
        .fold(0.0f32, f32::max);
    assert!(
        max_off < 1e-6,
        "with Use Fresnel off the rim term reaches {max_off}"
    );

    // The specular sum (highlight + rim): the keyword removes the rim at grazing angles and
    // leaves the highlight where the rim is ~0 (the sphere's centre).
    let spec_on = preview(&ctx, &graph, "specular_sum", PreviewMesh::Sphere, size, &[]);
    let spec_off = preview(
        &ctx,
        &graph,
        "specular_sum",
        PreviewMesh::Sphere,
        size,
        &["FRESNEL_ON"],
    );
    let diff_grazing = mean(&spec_on, &grazing) - mean(&spec_off, &grazing);
    assert!(
        (diff_grazing - on).abs() < 1e-3,
        "specular on - off at grazing angles {diff_grazing}, rim {on}"
    );
    let diff_centre = mean(&spec_on, &centre) - mean(&spec_off, &centre);
    let rim_centre = mean(&rim_on, &centre);
    assert!(
        (diff_centre - rim_centre).abs() < 1e-3 && rim_centre < 0.1,
        "at the centre on - off is {diff_centre}, rim {rim_centre}"
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn every_cel_node_previews() {
    let ctx = gpu();
    let graph = penumbra_graph::load(&Path::new(CEL_DIR).join("cel.graph.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut previewed = 0;
    for node in &graph.nodes {
        let has_outputs = node.spec.as_ref().is_some_and(|s| !s.outputs.is_empty());
        if !has_outputs {
            continue;
        }
        // Handles (texture, sampler) have no preview colour: the compiler must say so.
        let handle = node.output_types.first().is_some_and(|t| t.is_handle());
        let result = penumbra_graph::compile_preview(&graph, &node.id);
        if handle {
            continue;
        }
        let compiled = result.unwrap_or_else(|e| panic!("preview of `{}`: {e}", node.id));
        let rgba = match render_graph_preview(&ctx, compiled, None, SIZE, OutputKind::Exr) {
            Ok(OutputImage::Float { rgba, .. }) => rgba,
            Ok(_) => panic!("EXR output is float"),
            Err(e) => panic!("render of `{}`'s preview: {e}", node.id),
        };
        assert!(
            rgba.chunks(4).any(|p| p[3] > 0.5),
            "`{}`'s preview draws nothing",
            node.id
        );
        previewed += 1;
    }
    println!(
        "cel graph: {previewed} of {} node previews rendered",
        graph.nodes.len()
    );
    assert!(previewed >= 40, "only {previewed} nodes previewed");
}

// ---- geometry, camera, frame and light inputs ------------------------------------------------------

/// The input nodes whose values come from the preview geometry, camera, frame and light, checked
/// against what that scene makes them exactly: the 1 x 1 quad at the origin facing +Z fills an
/// orthographic view from (0, 0, 3) looking down -Z, so pixel (x, y) of an N x N image lies at
/// ((x + 0.5) / N - 0.5, 0.5 - (y + 0.5) / N, 0) with normal +Z, tangent +X (along +u) and
/// bitangent +Y (glTF's convention: towards the image's top); the view direction of an
/// orthographic camera is its backward axis (+Z), as URP's; time is 0; the preview's ambient is
/// flat 0.2 and its light white, travelling along (-0.4, -0.6, -0.7), with shadows off.
#[test]
fn geometry_and_scene_input_nodes_match_the_preview_scene() {
    let ctx = gpu();
    fn position(x: u32, y: u32) -> [f32; 3] {
        let n = SIZE as f32;
        [(x as f32 + 0.5) / n - 0.5, 0.5 - (y as f32 + 0.5) / n, 0.0]
    }
    fn uv(i: u32) -> f32 {
        (i as f32 + 0.5) / SIZE as f32
    }
    let light = glam::Vec3::new(0.4, 0.6, 0.7).normalize();
    type Expect = Box<dyn Fn(u32, u32) -> [f32; 4]>;
    let v3 = |v: [f32; 3]| [v[0], v[1], v[2], 1.0];
    let cases: Vec<(J, Option<&str>, Expect)> = vec![
        (
            json!({"id": "n", "type": "Position", "space": "object"}),
            None,
            Box::new(move |x, y| v3(position(x, y))),
        ),
        (
            json!({"id": "n", "type": "Position", "space": "world"}),
            None,
            Box::new(move |x, y| v3(position(x, y))),
        ),
        (
            json!({"id": "n", "type": "Position", "space": "view"}),
            None,
            Box::new(move |x, y| {
                let p = position(x, y);
                v3([p[0], p[1], -3.0])
            }),
        ),
        (
            json!({"id": "n", "type": "NormalVector", "space": "object"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        (
            json!({"id": "n", "type": "NormalVector", "space": "world"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        (
            json!({"id": "n", "type": "NormalVector", "space": "view"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        (
            json!({"id": "n", "type": "NormalVector", "space": "tangent"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        (
            json!({"id": "n", "type": "TangentVector", "space": "world"}),
            None,
            Box::new(move |_, _| v3([1.0, 0.0, 0.0])),
        ),
        (
            json!({"id": "n", "type": "TangentVector", "space": "object"}),
            None,
            Box::new(move |_, _| v3([1.0, 0.0, 0.0])),
        ),
        (
            json!({"id": "n", "type": "BitangentVector", "space": "world"}),
            None,
            Box::new(move |_, _| v3([0.0, 1.0, 0.0])),
        ),
        (
            json!({"id": "n", "type": "BitangentVector", "space": "object"}),
            None,
            Box::new(move |_, _| v3([0.0, 1.0, 0.0])),
        ),
        (
            json!({"id": "n", "type": "ViewDirection", "space": "world"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        (
            json!({"id": "n", "type": "Time"}),
            Some("Time"),
            Box::new(move |_, _| [0.0, 0.0, 0.0, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Time"}),
            Some("CosineTime"),
            Box::new(move |_, _| [1.0, 1.0, 1.0, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Ambient"}),
            Some("ColorSky"),
            Box::new(move |_, _| v3([0.2; 3])),
        ),
        (
            json!({"id": "n", "type": "Ambient"}),
            Some("Ground"),
            Box::new(move |_, _| v3([0.2; 3])),
        ),
        (
            json!({"id": "n", "type": "MainLight"}),
            Some("Direction"),
            Box::new(move |_, _| v3(light.to_array())),
        ),
        (
            json!({"id": "n", "type": "MainLight"}),
            Some("Color"),
            Box::new(move |_, _| v3([1.0; 3])),
        ),
        (
            json!({"id": "n", "type": "MainLight"}),
            Some("ShadowAttenuation"),
            Box::new(move |_, _| [1.0; 4]),
        ),
        // A built-in mesh has no colours (white) and no UV1-UV3 (they copy UV0).
        (
            json!({"id": "n", "type": "VertexColor"}),
            None,
            Box::new(move |_, _| [1.0; 4]),
        ),
        (
            json!({"id": "n", "type": "UV", "channel": "UV2"}),
            None,
            Box::new(move |x, y| [uv(x), uv(y), 0.0, 0.0]),
        ),
        (
            json!({"id": "n", "type": "TilingAndOffset", "uv_channel": "UV3", "inputs": {"Offset": [1.0, 2.0]}}),
            None,
            Box::new(move |x, y| [uv(x) + 1.0, uv(y) + 2.0, 0.0, 1.0]),
        ),
        // Each of the quad's triangles starts at vertex 0, its provoking vertex.
        (
            json!({"id": "n", "type": "VertexID"}),
            None,
            Box::new(move |_, _| [0.0, 0.0, 0.0, 1.0]),
        ),
        // Drawn alone: index 0 within its draw (not its slot in the object buffer).
        (
            json!({"id": "n", "type": "InstanceID"}),
            None,
            Box::new(move |_, _| [0.0, 0.0, 0.0, 1.0]),
        ),
        // Orthographic: towards the camera is its +Z axis in every space here.
        (
            json!({"id": "n", "type": "ViewVector", "space": "world"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        (
            json!({"id": "n", "type": "ViewVector", "space": "tangent"}),
            None,
            Box::new(move |_, _| v3([0.0, 0.0, 1.0])),
        ),
        // Unity's pixel coordinates: y counts up from the bottom row.
        (
            json!({"id": "n", "type": "ScreenPosition", "mode": "pixel"}),
            None,
            Box::new(move |x, y| [x as f32 + 0.5, SIZE as f32 - (y as f32 + 0.5), 0.0, 0.0]),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("Position"),
            Box::new(move |_, _| v3([0.0, 0.0, 3.0])),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("Direction"),
            Box::new(move |_, _| v3([0.0, 0.0, -1.0])),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("Orthographic"),
            Box::new(move |_, _| [1.0; 4]),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("NearPlane"),
            Box::new(move |_, _| [0.1, 0.1, 0.1, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("FarPlane"),
            Box::new(move |_, _| [10.0, 10.0, 10.0, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("ZBufferSign"),
            Box::new(move |_, _| [-1.0, -1.0, -1.0, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("Width"),
            Box::new(move |_, _| [0.5, 0.5, 0.5, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Camera"}),
            Some("Height"),
            Box::new(move |_, _| [0.5, 0.5, 0.5, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Screen"}),
            Some("Width"),
            Box::new(move |_, _| [SIZE as f32, SIZE as f32, SIZE as f32, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Screen"}),
            Some("Height"),
            Box::new(move |_, _| [SIZE as f32, SIZE as f32, SIZE as f32, 1.0]),
        ),
        (
            json!({"id": "n", "type": "Object"}),
            Some("Position"),
            Box::new(move |_, _| v3([0.0; 3])),
        ),
        (
            json!({"id": "n", "type": "Object"}),
            Some("Scale"),
            Box::new(move |_, _| v3([1.0; 3])),
        ),
        (
            json!({"id": "n", "type": "Object"}),
            Some("WorldBoundsMin"),
            Box::new(move |_, _| v3([-0.5, -0.5, 0.0])),
        ),
        (
            json!({"id": "n", "type": "Object"}),
            Some("WorldBoundsMax"),
            Box::new(move |_, _| v3([0.5, 0.5, 0.0])),
        ),
        (
            json!({"id": "n", "type": "Object"}),
            Some("BoundsSize"),
            Box::new(move |_, _| v3([1.0, 1.0, 0.0])),
        ),
    ];
    let mut checked = 0;
    for (node, port, expect) in &cases {
        let graph = graph_from(
            json!({"format": 1, "kind": "unlit", "name": "inputs", "nodes": [node.clone()], "edges": []}),
        );
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node: "n",
                port: *port,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node} {port:?}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for (x, y) in [(0, 0), (7, 0), (3, 4), (7, 7)] {
            let got = pixel(&rgba, SIZE, x, y);
            let want = expect(x, y);
            assert!(
                colour_close(got, want),
                "{node} {port:?} at pixel ({x}, {y}): got {got:?}, want {want:?}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, cases.len() * 4);
}

/// TransformationMatrix reaches the GPU through Multiply (matrix x vector): the preview camera's
/// view matrix maps a world point p to (p.x, p.y, p.z - 3), and the orthographic projection
/// (half-height 0.5, near 0.1, far 10, reversed Z) scales x and y by 2.
#[test]
fn transformation_matrix_nodes_match_the_preview_camera() {
    let ctx = gpu();
    let (near, far) = (0.1f32, 10.0f32);
    // Reversed-Z orthographic depth is (z_view + far) / (far - near): 1 at the near plane, 0 at
    // the far one; the point (1, 2, 3) is at view z = 0.
    let depth_at_camera = far / (far - near);
    for (matrix, want) in [
        ("model", [1.0, 2.0, 3.0, 1.0]),
        ("inverse_model", [1.0, 2.0, 3.0, 1.0]),
        ("view", [1.0, 2.0, 0.0, 1.0]),
        ("view_projection", [2.0, 4.0, depth_at_camera, 1.0]),
    ] {
        let graph = graph_from(json!({
            "format": 1, "kind": "unlit", "name": "matrix",
            "nodes": [
                {"id": "m", "type": "TransformationMatrix", "matrix": matrix},
                {"id": "n", "type": "Multiply", "inputs": {"B": [1.0, 2.0, 3.0, 1.0]}}
            ],
            "edges": [{"from": "m.Out", "to": "n.A"}]
        }));
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node: "n",
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{matrix}: {e}"));
        let got = pixel(&render(&ctx, compiled, PreviewMesh::Quad, SIZE), SIZE, 2, 5);
        assert!(
            colour_close(got, want),
            "{matrix}: got {got:?}, want {want:?}"
        );
    }
}

// ---- nodes that need more than constant inputs ---------------------------------------------------

/// Is NaN / Is Infinite on values only arithmetic makes (graph constants are JSON numbers), the
/// `bump` default texture unpacked by SampleTexture2D's Normal type (exactly (0, 0, 1): the
/// texture is half-float (0.5, 0.5, 1, 1)), and a shape node anti-aliased over UV0 on the quad.
#[test]
fn chained_texture_and_shape_nodes_on_the_gpu() {
    let ctx = gpu();
    let graph = graph_from(json!({
        "format": 1, "kind": "unlit", "name": "chained",
        "properties": [{"name": "Normal", "reference": "_Normal", "type": "texture2d", "default": "bump"}],
        "nodes": [
            {"id": "nan", "type": "Divide", "inputs": {"A": 0.0, "B": 0.0}},
            {"id": "inf", "type": "Divide", "inputs": {"A": -1.0, "B": 0.0}},
            {"id": "is_nan", "type": "IsNaN"},
            {"id": "is_inf", "type": "IsInfinite"},
            {"id": "nan_inf", "type": "IsInfinite"},
            {"id": "inf_nan", "type": "IsNaN"},
            {"id": "tex", "type": "Property", "property": "_Normal"},
            {"id": "unpack", "type": "SampleTexture2D", "texture_type": "normal"},
            {"id": "unpack_obj", "type": "SampleTexture2D", "texture_type": "normal", "space": "object"},
            {"id": "ellipse", "type": "Ellipse", "inputs": {"Width": 0.75, "Height": 0.75}},
            {"id": "build", "type": "MatrixConstruction", "inputs": {"M0": [1.0, 2.0, 0.5, 0.0], "M1": [0.0, 3.0, -1.0, 0.25]}},
            {"id": "transpose", "type": "MatrixTranspose"},
            {"id": "rows", "type": "MatrixSplit"},
            {"id": "build3", "type": "MatrixConstruction", "axis": "Column", "inputs": {"M2": [4.0, 5.0, 6.0, 7.0]}},
            {"id": "cols3", "type": "MatrixSplit", "axis": "Column"},
            {"id": "m2", "type": "Matrix2x2", "value": [[1, 2], [3, 4]]},
            {"id": "mv", "type": "Multiply", "inputs": {"B": [1.0, -1.0]}},
            {"id": "vm", "type": "Multiply", "inputs": {"A": [1.0, -1.0]}},
            {"id": "rows2", "type": "MatrixSplit"}
        ],
        "edges": [
            {"from": "nan.Out", "to": "is_nan.In"},
            {"from": "inf.Out", "to": "is_inf.In"},
            {"from": "nan.Out", "to": "nan_inf.In"},
            {"from": "inf.Out", "to": "inf_nan.In"},
            {"from": "tex.Out", "to": "unpack.Texture"},
            {"from": "tex.Out", "to": "unpack_obj.Texture"},
            {"from": "build.4x4", "to": "transpose.In"},
            {"from": "transpose.Out", "to": "rows.In"},
            {"from": "build3.3x3", "to": "cols3.In"},
            {"from": "m2.Out", "to": "mv.A"},
            {"from": "m2.Out", "to": "vm.B"},
            {"from": "build.2x2", "to": "rows2.In"}
        ]
    }));
    let cells = [
        ("is_nan", "Out", [1.0; 4]),
        ("is_inf", "Out", [1.0; 4]),
        ("nan_inf", "Out", [0.0, 0.0, 0.0, 1.0]),
        ("inf_nan", "Out", [0.0, 0.0, 0.0, 1.0]),
        ("unpack", "RGBA", [0.0, 0.0, 1.0, 1.0]),
        ("unpack_obj", "RGBA", [0.0, 0.0, 1.0, 1.0]),
        // Rows of the transpose are the columns of the constructed matrix.
        ("rows", "M0", [1.0, 0.0, 0.0, 0.0]),
        ("rows", "M1", [2.0, 3.0, 0.0, 0.0]),
        ("rows", "M2", [0.5, -1.0, 1.0, 0.0]),
        ("rows", "M3", [0.0, 0.25, 0.0, 1.0]),
        // A matrix3 output promoted into Matrix Split: its column 2 is M2.xyz, padded with 0.
        ("cols3", "M2", [4.0, 5.0, 6.0, 0.0]),
        ("cols3", "M3", [0.0, 0.0, 0.0, 1.0]),
        // Matrix 2x2 rows (1, 2), (3, 4): M v = (-1, -1), v M = (-2, -2).
        ("mv", "Out", [-1.0, -1.0, 0.0, 1.0]),
        ("vm", "Out", [-2.0, -2.0, 0.0, 1.0]),
        // Matrix Construction's 2x2 (rows M0.xy, M1.xy) promoted into Matrix Split.
        ("rows2", "M1", [0.0, 3.0, 0.0, 0.0]),
        ("rows2", "M2", [0.0, 0.0, 1.0, 0.0]),
    ];
    let outputs: Vec<(&str, &str)> = cells.iter().map(|(n, p, _)| (*n, *p)).collect();
    let compiled =
        compile_preview_grid(&graph, &outputs, 4, true).unwrap_or_else(|e| panic!("{e}"));
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, 4);
    for (i, (node, port, want)) in cells.iter().enumerate() {
        let got = pixel(&rgba, 4, i as u32 % 4, i as u32 / 4);
        // Exact: the flat normal must not tilt (the 8-bit 128 / 255 texel gave x = y = 0.0039).
        assert!(
            (0..4).all(|c| (got[c] - want[c]).abs() <= 1e-6),
            "{node}.{port}: got {got:?}, want {want:?}"
        );
    }
    // The ellipse (radius 0.75 in the quad's [-1, 1] square) anti-aliased over UV0: 1 at the
    // centre, 0 in the corners, falling monotonically along the middle row towards the edge.
    let compiled = compile_preview_with(
        &graph,
        PreviewOptions {
            node: "ellipse",
            port: None,
            keep_alpha: true,
        },
    )
    .unwrap();
    let n = 16;
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, n);
    let at = |x: u32, y: u32| pixel(&rgba, n, x, y)[0];
    assert_eq!(at(8, 8), 1.0);
    assert_eq!(at(0, 0), 0.0);
    let row: Vec<f32> = (8..n).map(|x| at(x, 8)).collect();
    assert!(row.windows(2).all(|w| w[1] <= w[0]), "{row:?}");
    // The edge (|uv * 2 - 1| = 0.75 at x = 14) is within a pixel or so of the 0.5 crossing.
    let crossing = row.iter().position(|v| *v < 0.5).unwrap() + 8;
    assert!((13..=15).contains(&crossing), "{row:?}");
}

/// Dither on an 8 x 8 target matches Unity pixel for pixel: Unity's pixel (x, y) counts y up from
/// the bottom row, so Penumbra's row `r` (counted down) is Unity's row 7 - r.
#[test]
fn dither_matches_unitys_bayer_matrix_pixel_for_pixel() {
    let ctx = gpu();
    let graph = single_node_graph("Dither", Map::new(), &[("In", v3(0.5, 0.5, 0.5))]).unwrap();
    let compiled = compile_preview_with(
        &graph,
        PreviewOptions {
            node: "node",
            port: None,
            keep_alpha: true,
        },
    )
    .unwrap();
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
    let bayer = [
        1.0, 9.0, 3.0, 11.0, 13.0, 5.0, 15.0, 7.0, 4.0, 12.0, 2.0, 10.0, 16.0, 8.0, 14.0, 6.0,
    ];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let unity_y = SIZE - 1 - y;
            let want = 0.5 - bayer[((x % 4) * 4 + unity_y % 4) as usize] / 17.0;
            let got = pixel(&rgba, SIZE, x, y)[0];
            assert!(
                (got - want).abs() < 1e-6,
                "pixel ({x}, {y}): got {got}, want {want}"
            );
        }
    }
}

/// The procedural example graph: its Voronoi (through Tiling And Offset, time 0) and Simple
/// Noise previews on a 16 x 16 quad match the CPU reference at every pixel's UV, so the noise
/// nodes agree with Unity's formulas over a varying UV, not just constants.
#[test]
fn procedural_example_matches_its_cpu_reference_per_pixel() {
    let ctx = gpu();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/graphs/procedural/dissolve.graph.json");
    let graph = penumbra_graph::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let n = 16u32;
    for (node, port) in [
        ("cells", "Out"),
        ("cells", "Cells"),
        ("noise", "Out"),
        ("edge", "Out"),
    ] {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node,
                port: Some(port),
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, n);
        let mut distinct = BTreeSet::new();
        for y in 0..n {
            for x in 0..n {
                let eval_ctx = EvalContext {
                    uv: glam::Vec2::new((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32),
                    time: glam::Vec4::new(0.0, 0.0, 1.0, 0.0),
                    ..EvalContext::default()
                };
                let want = graph.evaluate(node, port, &eval_ctx).unwrap();
                let want = preview_color(&want, true);
                let got = pixel(&rgba, n, x, y);
                assert!(
                    colour_close(got, want),
                    "{node}.{port} at pixel ({x}, {y}): GPU {got:?}, CPU {want:?}"
                );
                distinct.insert((got[0] * 1000.0) as i32);
            }
        }
        // Noise, not a constant (the edge band is mostly 0 or 1).
        assert!(
            node == "edge" || distinct.len() > 8,
            "{node}.{port}: only {} distinct values",
            distinct.len()
        );
    }
}

/// Normal From Height on the preview quad (1 x 1, facing the camera, u along world +x): a
/// height 2u with Strength 0.1 tilts the normal to normalize(-0.2, 0, 1) in tangent space and
/// in world space (the quad's tangent is +x, its normal +z); a height in v tilts it along the
/// bitangent by the same amount, and a constant height leaves (0, 0, 1).
#[test]
fn normal_from_height_tilts_by_the_height_gradient_on_the_quad() {
    let ctx = gpu();
    let graph = graph_from(json!({
        "format": 1, "kind": "unlit", "name": "height",
        "nodes": [
            {"id": "uv", "type": "UV"},
            {"id": "split", "type": "Split"},
            {"id": "hu", "type": "Multiply", "inputs": {"B": 2.0}},
            {"id": "hv", "type": "Multiply", "inputs": {"B": 2.0}},
            {"id": "ts", "type": "NormalFromHeight", "inputs": {"Strength": 0.1}},
            {"id": "ws", "type": "NormalFromHeight", "space": "world", "inputs": {"Strength": 0.1}},
            {"id": "tv", "type": "NormalFromHeight", "inputs": {"Strength": 0.1}},
            {"id": "flat", "type": "NormalFromHeight", "inputs": {"In": 5.0}}
        ],
        "edges": [
            {"from": "uv.Out", "to": "split.In"},
            {"from": "split.R", "to": "hu.A"},
            {"from": "split.G", "to": "hv.A"},
            {"from": "hu.Out", "to": "ts.In"},
            {"from": "hu.Out", "to": "ws.In"},
            {"from": "hv.Out", "to": "tv.In"}
        ]
    }));
    let len = (1.0f32 + 0.04).sqrt();
    let (x, z) = (-0.2 / len, 1.0 / len);
    let cells = [
        ("ts", [x, 0.0, z]),
        ("ws", [x, 0.0, z]),
        ("flat", [0.0, 0.0, 1.0]),
    ];
    for (node, want) in cells {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node,
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for (px, py) in [(1, 1), (4, 2), (6, 6)] {
            let got = pixel(&rgba, SIZE, px, py);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-4),
                "{node} at ({px}, {py}): got {got:?}, want {want:?}"
            );
        }
    }
    // In v: the same tilt along the bitangent (its sign is the quad's bitangent convention).
    let compiled = compile_preview_with(
        &graph,
        PreviewOptions {
            node: "tv",
            port: None,
            keep_alpha: true,
        },
    )
    .unwrap();
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
    let got = pixel(&rgba, SIZE, 3, 5);
    assert!(
        got[0].abs() <= 1e-4
            && (got[1].abs() - 0.2 / len).abs() <= 1e-4
            && (got[2] - z).abs() <= 1e-4,
        "tv: got {got:?}"
    );
}

/// Normal From Texture on a 4 x 4 height image (linear, point-sampled, clamped) on the 8 x 8
/// preview quad: with Offset³ × 0.1 = 0.25, one texel, each pixel's normal is
/// normalize(−(h_right − h) S, −(h_above − h) S, 1) from the texels themselves (Unity's v step
/// goes up the image: the texel above). The white default texture gives (0, 0, 1).
#[test]
fn normal_from_texture_follows_the_height_texels() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("normal_from_texture");
    std::fs::create_dir_all(&dir).unwrap();
    let texels: [[u8; 4]; 4] = [
        [0, 64, 128, 255],
        [32, 32, 200, 10],
        [255, 0, 90, 180],
        [60, 120, 240, 30],
    ];
    let mut img = image::GrayImage::new(4, 4);
    for (y, row) in texels.iter().enumerate() {
        for (x, v) in row.iter().enumerate() {
            img.put_pixel(x as u32, y as u32, image::Luma([*v]));
        }
    }
    img.save(dir.join("height.png")).unwrap();
    let strength = 0.75;
    let offset = (2.5f32).cbrt();
    let text = json!({
        "format": 1, "kind": "unlit", "name": "normal from texture",
        "properties": [
            {"name": "Height", "reference": "_Height", "type": "texture2d", "default": "height.png", "srgb": false},
            {"name": "Flat", "reference": "_Flat", "type": "texture2d", "default": "white"}
        ],
        "nodes": [
            {"id": "tex", "type": "Property", "property": "_Height"},
            {"id": "flat_tex", "type": "Property", "property": "_Flat"},
            {"id": "point", "type": "SamplerState", "filter": "Point", "wrap": "Clamp"},
            {"id": "normal", "type": "NormalFromTexture", "inputs": {"Offset": offset, "Strength": strength}},
            {"id": "flat", "type": "NormalFromTexture"}
        ],
        "edges": [
            {"from": "tex.Out", "to": "normal.Texture"},
            {"from": "point.Out", "to": "normal.Sampler"},
            {"from": "flat_tex.Out", "to": "flat.Texture"}
        ]
    })
    .to_string();
    let path = dir.join("normal.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let h = |x: i32, y: i32| texels[y.clamp(0, 3) as usize][x.clamp(0, 3) as usize] as f32 / 255.0;
    for (node, size) in [("normal", SIZE), ("flat", 2)] {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node,
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, size);
        for py in 0..size {
            for px in 0..size {
                let got = pixel(&rgba, size, px, py);
                let want = if node == "flat" {
                    glam::Vec3::Z
                } else {
                    // Pixel centre uv (px + 0.5) / 8 is texel (px / 2, py / 2).
                    let (tx, ty) = (px as i32 / 2, py as i32 / 2);
                    let c = h(tx, ty);
                    glam::Vec3::new(
                        -(h(tx + 1, ty) - c) * strength,
                        -(h(tx, ty - 1) - c) * strength,
                        1.0,
                    )
                    .normalize()
                };
                assert!(
                    (0..3).all(|i| (got[i] - want[i]).abs() <= 1e-4),
                    "{node} at ({px}, {py}): got {got:?}, want {want:?}"
                );
            }
        }
    }
}

/// The Expression node inside a graph on the GPU: fed by other nodes' outputs of every width
/// (converted into its `value_type` by the graph's rules), its value matches the CPU reference.
#[test]
fn expression_nodes_in_a_graph_match_the_cpu_reference() {
    let ctx = gpu();
    let graph = graph_from(json!({
        "format": 1, "kind": "unlit", "name": "expressions",
        "nodes": [
            {"id": "v2", "type": "Vector2", "inputs": {"X": 0.25, "Y": -1.5}},
            {"id": "v4", "type": "Vector4", "inputs": {"X": 2.0, "Y": 0.5, "Z": -0.75, "W": 3.0}},
            {"id": "sine", "type": "Sine", "inputs": {"In": 1.25}},
            {"id": "e1", "type": "Expression", "value_type": "Vector3",
             "expression": "lerp(a, b, saturate(t)) * (a > b ? 2 : -1) + frac(a * 3.7)"},
            {"id": "e2", "type": "Expression", "value_type": "Vector4",
             "expression": "float4(cross(x.xyz, y.zyx), dot(x, y)) / (length(y) + 1)"},
            {"id": "e3", "type": "Expression", "value_type": "Vector2",
             "expression": "atan2(p, q) + fmod(p * 7, 1.3) + smoothstep(-1, 1, q) + rsqrt(abs(p) + 0.5)"},
            {"id": "e4", "type": "Expression", "expression": "e.x * 10 + 1 / 2 + 3 % 2"}
        ],
        "edges": [
            {"from": "v2.Out", "to": "e1.a"},
            {"from": "v4.Out", "to": "e1.b"},
            {"from": "sine.Out", "to": "e1.t"},
            {"from": "v4.Out", "to": "e2.x"},
            {"from": "e1.Out", "to": "e2.y"},
            {"from": "v2.Out", "to": "e3.p"},
            {"from": "e2.Out", "to": "e3.q"},
            {"from": "e3.Out", "to": "e4.e"}
        ]
    }));
    let cells = ["e1", "e2", "e3", "e4"];
    let outputs: Vec<(&str, &str)> = cells.iter().map(|n| (*n, "Out")).collect();
    let compiled =
        compile_preview_grid(&graph, &outputs, 2, true).unwrap_or_else(|e| panic!("{e}"));
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, 2);
    for (i, node) in cells.iter().enumerate() {
        let want = preview_color(
            &graph
                .evaluate(node, "Out", &EvalContext::default())
                .unwrap_or_else(|e| panic!("{node}: {e}")),
            true,
        );
        let got = pixel(&rgba, 2, i as u32 % 2, i as u32 / 2);
        assert!(
            (0..4).all(|c| close_within(got[c], want[c], 1e-4)),
            "{node}: GPU {got:?}, CPU {want:?}"
        );
    }
}

/// Smoothstep with equal edges of opposite zero signs (a Flip of 0 gives −0): lavapipe drops
/// the sign of zero, so the width is +0 and 0.5 is above the edge (1) either way round; the CPU
/// reference takes a zero width as +0 too (property-test seed 1's Flip → Smoothstep finding).
#[test]
fn smoothstep_of_equal_zero_edges_ignores_the_sign_of_zero() {
    let ctx = gpu();
    let graph = graph_from(json!({
        "format": 1, "kind": "unlit", "name": "signed zero",
        "nodes": [
            {"id": "flip", "type": "Flip", "inputs": {"In": [0.0, 0.0, 0.0, 0.0]}},
            {"id": "split", "type": "Split"},
            {"id": "s", "type": "Smoothstep", "inputs": {"Edge1": 0.0, "In": 0.5}},
            {"id": "s2", "type": "Smoothstep", "inputs": {"Edge2": 0.0, "In": 0.5}},
            {"id": "below", "type": "Smoothstep", "inputs": {"Edge1": 0.0, "In": -0.5}}
        ],
        "edges": [
            {"from": "flip.Out", "to": "split.In"},
            {"from": "split.R", "to": "s.Edge2"},
            {"from": "split.R", "to": "s2.Edge1"},
            {"from": "split.R", "to": "below.Edge2"}
        ]
    }));
    let cells = [("s", 1.0), ("s2", 1.0), ("below", 0.0)];
    let outputs: Vec<(&str, &str)> = cells.iter().map(|(n, _)| (*n, "Out")).collect();
    let compiled =
        compile_preview_grid(&graph, &outputs, 2, true).unwrap_or_else(|e| panic!("{e}"));
    let rgba = render(&ctx, compiled, PreviewMesh::Quad, 2);
    for (i, (node, want)) in cells.iter().enumerate() {
        let cpu = graph
            .evaluate(node, "Out", &EvalContext::default())
            .unwrap()
            .x();
        let got = pixel(&rgba, 2, i as u32 % 2, i as u32 / 2)[0];
        assert_eq!((got, cpu), (*want, *want), "{node}: GPU {got}, CPU {cpu}");
    }
}

// ---- random constant graphs: the GPU half of the property test ------------------------------------

/// Ordinary constants: the GPU's arithmetic is compared where WGSL defines it, so no huge,
/// subnormal or overflowing values (crates/graph/tests/properties.rs tries those, for naga).
fn ordinary() -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => -4.0f32..4.0,
        1 => Just(0.0f32),
        1 => Just(1.0f32),
        1 => Just(-1.0f32),
        1 => Just(0.5f32),
    ]
}

fn ordinary_constant() -> impl Strategy<Value = Value> {
    (1usize..=4, prop::collection::vec(ordinary(), 4))
        .prop_map(|(width, v)| Value::vector(v.get(..width).unwrap_or(&v)))
}

fn constant_source() -> impl Strategy<Value = Source> {
    prop_oneof![
        1 => Just(Source::Default),
        2 => ordinary_constant().prop_map(Source::Constant),
        3 => (any::<usize>(), any::<usize>()).prop_map(|(n, o)| Source::Edge(n, o)),
    ]
}

/// Up to 6 nodes, each with sources for its first 4 inputs.
fn constant_graph_shape() -> impl Strategy<Value = Vec<(usize, Vec<Source>)>> {
    prop::collection::vec(
        (any::<usize>(), prop::collection::vec(constant_source(), 4)),
        1..6,
    )
}

/// Side of the preview image: every pixel of a constant graph has the same value.
const PROPERTY_SIZE: u32 = 2;

/// Previews the last node of a random constant graph on the GPU and compares its pixel with
/// the CPU reference. `Ok(false)`: not compared (a node's CPU value is not finite).
fn gpu_matches_cpu(ctx: &GpuContext, text: &str) -> Result<bool, String> {
    let graph = penumbra_graph::parse(text, Path::new("prop.graph.json"), &penumbra_graph::FsFiles)
        .map_err(|e| format!("does not resolve: {e}"))?;
    // WGSL leaves infinities and NaN undefined: a graph with one anywhere is not compared.
    for node in &graph.nodes {
        for p in node.spec.iter().flat_map(|s| &s.outputs) {
            let v = graph
                .evaluate(&node.id, &p.name, &EvalContext::default())
                .map_err(|e| format!("CPU reference of {}: {e}", node.id))?;
            if v.channels().iter().any(|c| !c.is_finite()) {
                return Ok(false);
            }
        }
    }
    // Inputs where WGSL leaves a node undefined (atan2(0, 0), pow(0, 0), ...): the per-node
    // tests' skip rule, applied to each node's constant or upstream values.
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    for node in &graph.nodes {
        let settings = doc["nodes"]
            .as_array()
            .and_then(|nodes| nodes.iter().find(|n| n["id"] == node.id.as_str()))
            .and_then(|n| n["settings"].as_object().cloned())
            .unwrap_or_default();
        let mut inputs = Vec::new();
        for (i, source) in node.inputs.iter().enumerate() {
            let value = match source {
                penumbra_graph::resolve::Source::Constant(v) => *v,
                penumbra_graph::resolve::Source::Edge { node: from, port } => {
                    // A sine hash of a computed value is not comparable (see the function).
                    if test_support::sine_hash_inputs(&node.type_name).contains(&node.input_name(i))
                    {
                        return Ok(false);
                    }
                    let from = &graph.nodes[*from];
                    let name = from
                        .spec
                        .as_ref()
                        .and_then(|s| s.outputs.get(*port))
                        .map(|p| p.name.clone())
                        .ok_or("edge from a missing port")?;
                    graph
                        .evaluate(&from.id, &name, &EvalContext::default())
                        .map_err(|e| format!("CPU reference of {}: {e}", from.id))?
                }
                _ => continue,
            };
            // The node sees the value converted to its port's type (an upstream vector4 into
            // a vector2 port is its xy), and the skip rule indexes by the port's width.
            let value = node
                .input_types
                .get(i)
                .and_then(|t| value.convert(*t))
                .unwrap_or(value);
            inputs.push((node.input_name(i).to_string(), value));
        }
        if test_support::skip(&node.type_name, &settings, &inputs) {
            return Ok(false);
        }
    }
    let last = graph.nodes.last().ok_or("no nodes")?;
    let port = last
        .spec
        .as_ref()
        .and_then(|s| s.outputs.first())
        .ok_or("no output")?;
    let want = graph
        .evaluate(&last.id, &port.name, &EvalContext::default())
        .map_err(|e| format!("CPU reference: {e}"))?;
    let expected = preview_color(&want, true);
    let compiled = compile_preview_with(
        &graph,
        PreviewOptions {
            node: &last.id,
            port: None,
            keep_alpha: true,
        },
    )
    .map_err(|e| format!("preview does not compile: {e}"))?;
    let rgba = render(ctx, compiled, PreviewMesh::Quad, PROPERTY_SIZE);
    let got = pixel(&rgba, PROPERTY_SIZE, 0, 0);
    let tol = graph
        .nodes
        .iter()
        .map(|n| test_support::gpu_tolerance(&n.type_name, &Map::new()))
        .fold(0.0, f32::max);
    if (0..4).all(|c| close_within(got[c], expected[c], tol)) {
        Ok(true)
    } else {
        Err(format!(
            "GPU {got:?}, CPU {expected:?} ({want:?}), tolerance {tol}"
        ))
    }
}

proptest! {
    // 200 graphs of up to 6 nodes, each a pipeline built on the warm renderer.
    #![proptest_config(ProptestConfig {
        cases: 200,
        failure_persistence: None,
        max_shrink_iters: 200,
        // A fixed seed keeps the test command deterministic; PROPTEST_RNG_SEED explores others.
        rng_seed: std::env::var("PROPTEST_RNG_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .map_or(RngSeed::Fixed(20_261_221), RngSeed::Fixed),
        ..ProptestConfig::default()
    })]

    /// For constant inputs, a random graph's preview on the GPU equals its CPU reference within
    /// the node tests' tolerance (the loosest of its nodes').
    #[test]
    fn random_constant_graphs_match_the_cpu_reference(shape in constant_graph_shape()) {
        random_constant_graph_matches(&shape)?;
    }
}

/// One case of the property below: the random constant graph of `shape` on the GPU against
/// its CPU reference.
fn random_constant_graph_matches(shape: &[(usize, Vec<Source>)]) -> Result<(), TestCaseError> {
    // A static, never dropped: a device dropped with a thread's locals panics in wgpu.
    static CTX: std::sync::OnceLock<GpuContext> = std::sync::OnceLock::new();
    thread_local! {
        static POOL: Vec<PoolNode> = test_support::constant_nodes();
    }
    let text = POOL.with(|pool| random_graph(pool, shape, true));
    let result = gpu_matches_cpu(CTX.get_or_init(gpu), &text);
    prop_assert!(
        result.is_ok(),
        "{}\n---- graph ----\n{text}",
        result.unwrap_err()
    );
    Ok(())
}

/// Regressions: the seeds that failed (docs/reliability.md), 200 cases each as the fixed seed.
/// With today's node pool, 1 and 5 hit the skip rule indexing past a port fed a wider upstream
/// value (values are now converted to the port's type first) and 4 a Random Range hashing a
/// computed Seed (sine hashes are compared on constants only). Seed 1's earlier Flip →
/// Smoothstep finding (a −0 edge) has its own test above.
#[test]
fn random_constant_graphs_of_the_fixed_seeds_match() {
    for seed in [1, 4, 5] {
        let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
            cases: 200,
            failure_persistence: None,
            max_shrink_iters: 200,
            rng_seed: RngSeed::Fixed(seed),
            ..ProptestConfig::default()
        });
        let result = runner.run(&constant_graph_shape(), |shape| {
            random_constant_graph_matches(&shape)
        });
        assert!(result.is_ok(), "seed {seed}: {}", result.unwrap_err());
    }
}

/// The vertex-colour example (examples/scenes/vertex_color.scene.toml): a glTF's COLOR_0 and
/// TEXCOORD_1 reach the graph through Vertex Color and a UV1-bound Tiling And Offset. Each quad
/// has one colour and one UV1 on all its corners, so its pixels hold them exactly: the left
/// (1, 0, 0) x 1, the right (0.2, 0.6, 1) x 0.5.
#[test]
fn vertex_color_example_shows_the_gltf_colours() {
    let ctx = gpu();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/vertex_color.scene.toml");
    let scene = penumbra_scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let (width, height) = (options.width, options.height);
    assert_eq!((width, height), (64, 32));
    let mut renderer = penumbra_render::Renderer::new(ctx);
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    let rgba = match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    };
    let at = |x: u32, y: u32| {
        let i = ((y * width + x) * 4) as usize;
        [rgba[i], rgba[i + 1], rgba[i + 2]]
    };
    for (x, y, want) in [
        (4, 4, [1.0, 0.0, 0.0]),
        (20, 28, [1.0, 0.0, 0.0]),
        (40, 4, [0.1, 0.3, 0.5]),
        (60, 16, [0.1, 0.3, 0.5]),
    ] {
        let got = at(x, y);
        assert!(
            (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-6),
            "pixel ({x}, {y}): got {got:?}, want {want:?}"
        );
    }
}

/// Instance ID and Object in a real scene: two quads sharing mesh, material and pipeline are
/// one instanced draw, so the first (equal distance: scene order) reads Instance ID 0 and the
/// second 1, while each reads its own world bounds (max x 0 for the left quad, 1 for the right).
#[test]
fn instanced_quads_read_their_instance_id_and_own_bounds() {
    let ctx = gpu();
    let dir = std::env::temp_dir().join(format!("penumbra-instance-id-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let graph = json!({
        "format": 1, "kind": "unlit", "name": "instance id",
        "nodes": [
            {"id": "instance", "type": "InstanceID"},
            {"id": "object", "type": "Object"},
            {"id": "max", "type": "Split"},
            {"id": "out", "type": "Vector3"}
        ],
        "edges": [
            {"from": "instance.Out", "to": "out.X"},
            {"from": "object.WorldBoundsMax", "to": "max.In"},
            {"from": "max.R", "to": "out.Y"}
        ],
        "outputs": {"Color": "out.Out"}
    });
    std::fs::write(dir.join("id.graph.json"), graph.to_string()).unwrap();
    let text = r#"
[camera]
projection = "orthographic"
size = 0.5
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 16
height = 8

[materials.id]
graph = "id.graph.json"

[[objects]]
name = "left"
mesh = "quad"
position = [-0.5, 0.0, 0.0]
material = "id"

[[objects]]
name = "right"
mesh = "quad"
position = [0.5, 0.0, 0.0]
material = "id"
"#;
    let path = dir.join("ids.scene.toml");
    let scene = penumbra_scene::Scene::parse(text, Some(&path)).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let mut renderer = penumbra_render::Renderer::new(ctx);
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    let rgba = match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    };
    for (x, want) in [(3u32, [0.0, 0.0]), (12, [1.0, 1.0])] {
        let got = pixel(&rgba, 16, x, 4);
        assert!(
            (got[0] - want[0]).abs() <= 1e-6 && (got[1] - want[1]).abs() <= 1e-6,
            "pixel ({x}, 4): got {got:?}, want instance {} and bounds max x {}",
            want[0],
            want[1]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Fragment Normal Space: a lit graph whose world-space normal block is the constant +Y shades a
/// sphere lit from straight above as one flat colour, the sky ambient plus the full light
/// (URP: ambient(N) x albedo + N.L x light x albedo); the object-space block (0, 1, 0) on a
/// sphere turned 90 degrees about Z faces -X, so N.L = 0 and only the equator ambient remains.
/// A normal block of the other space is refused, naming the setting.
#[test]
fn fragment_normal_space_takes_the_object_or_world_normal_block() {
    let ctx = gpu();
    let dir = std::env::temp_dir().join(format!("penumbra-normal-space-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, space: &str, block: &str| {
        let graph = json!({
            "format": 1, "kind": "lit", "name": name,
            "settings": {"fragment_normal_space": space},
            "outputs": {"BaseColor": [1, 1, 1], block: [0, 1, 0]}
        });
        std::fs::write(dir.join(format!("{name}.graph.json")), graph.to_string()).unwrap();
    };
    write("world", "world", "NormalWS");
    write("object", "object", "NormalOS");
    write("mismatch", "tangent", "NormalWS");
    let message = match penumbra_graph::compile_file(&dir.join("mismatch.graph.json")) {
        Ok(_) => panic!("a world normal block in tangent space must be refused"),
        Err(e) => e.to_string(),
    };
    assert!(
        message.contains("`NormalWS` is set")
            && message.contains("\"fragment_normal_space\": \"world\""),
        "{message}"
    );
    let render = |material: &str, rotation: &str| {
        let text = format!(
            r#"
[camera]
projection = "orthographic"
size = 1.0
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]

[light]
direction = [0.0, -1.0, 0.0]
color = [1.0, 1.0, 1.0]
intensity = 1.0
shadows = false

[ambient]
sky = [0.3, 0.36, 0.46]
equator = [0.22, 0.22, 0.24]
ground = [0.12, 0.1, 0.09]

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 16
height = 16

[materials.m]
graph = "{material}.graph.json"

[[objects]]
name = "sphere"
mesh = "sphere"
rotation = {rotation}
scale = 1.6
material = "m"
"#
        );
        let path = dir.join("normals.scene.toml");
        let scene =
            penumbra_scene::Scene::parse(&text, Some(&path)).unwrap_or_else(|e| panic!("{e}"));
        let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
        let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
        let mut renderer = penumbra_render::Renderer::new(ctx.clone());
        let mut res = renderer
            .prepare(prepared, options)
            .unwrap_or_else(|e| panic!("{e}"));
        renderer.render(&mut res);
        match renderer.read_output(&res).unwrap() {
            OutputImage::Float { rgba, .. } => rgba,
            OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
        }
    };
    for (material, rotation, want) in [
        ("world", "[0.0, 0.0, 0.0]", [1.3, 1.36, 1.46]),
        ("object", "[0.0, 0.0, 90.0]", [0.22, 0.22, 0.24]),
    ] {
        let rgba = render(material, rotation);
        for (x, y) in [(8, 8), (4, 6), (11, 10), (8, 3)] {
            let got = pixel(&rgba, 16, x, y);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-4),
                "{material} at ({x}, {y}): got {got:?}, want {want:?}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- keywords and sub-graph choices ---------------------------------------------------------------

/// The special nodes' fixtures (an enum Keyword per entry, Dropdown and Branch On Input
/// Connection chosen per SubGraph node) at every width: the whole graph's colour on the GPU is
/// its CPU reference.
#[test]
fn enum_keyword_dropdown_and_input_connection_match_their_cpu_reference() {
    let ctx = gpu();
    let mut checked = 0;
    for name in ["Keyword", "Dropdown", "BranchOnInputConnection"] {
        for width in 1..=4 {
            let graph = test_support::special_node_graph(name, width)
                .unwrap_or_else(|e| panic!("{name} {width}: {e}"));
            let entries: &[Option<&str>] = if name == "Keyword" {
                &[
                    None,
                    Some("_MODE_FIRST"),
                    Some("_MODE_SECOND"),
                    Some("_MODE_THIRD"),
                ]
            } else {
                &[None]
            };
            for entry in entries {
                let mut compiled = penumbra_graph::compile_main_preview(&graph)
                    .unwrap_or_else(|e| panic!("{name} {width}: {e}"));
                let ctx_cpu = EvalContext {
                    keywords: entry.map(|e| vec![e.to_string()]),
                    ..Default::default()
                };
                if let Some(e) = entry {
                    compiled.default_keywords = vec![e.to_string()];
                }
                let want = graph.evaluate("sum", "Out", &ctx_cpu).unwrap();
                let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
                let got = pixel(&rgba, SIZE, 4, 4);
                // The Unlit master's Color is a vector3: a float or vector2 fills it as Unity
                // promotes (x, x, x) and (x, y, 0).
                let c = want.channels();
                let expected = match c.len() {
                    1 => [c[0], c[0], c[0]],
                    2 => [c[0], c[1], 0.0],
                    _ => [c[0], c[1], c[2]],
                };
                assert!(
                    (0..3).all(|i| (got[i] - expected[i]).abs() <= 1e-5),
                    "{name} width {width} entry {entry:?}: GPU {got:?}, CPU {expected:?}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 4 * 4 + 2 * 4);
}

/// A scene chooses an enum keyword's entry per material (over its default) and the Material
/// Quality level per scene: each combination gives its colour at a pixel.
#[test]
fn scene_materials_choose_enum_entries_and_scenes_the_material_quality() {
    let ctx = gpu();
    let dir = std::env::temp_dir().join(format!("penumbra-enum-keyword-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let graph = json!({
        "format": 1, "kind": "unlit", "name": "enum colour",
        "settings": {"cast_shadows": false},
        "keywords": [{"name": "Colour", "reference": "_COLOR", "type": "enum",
            "definition": "shader_feature", "default": "Green",
            "entries": [{"name": "Red", "reference": "RED"}, {"name": "Green", "reference": "GREEN"},
                        {"name": "Blue", "reference": "BLUE"}]}],
        "nodes": [
            {"id": "colour", "type": "Keyword", "keyword": "_COLOR",
             "inputs": {"Red": [1, 0, 0], "Green": [0, 1, 0], "Blue": [0, 0, 1]}},
            {"id": "quality", "type": "MaterialQuality",
             "inputs": {"High": 1.0, "Medium": 0.5, "Low": 0.25}},
            {"id": "mul", "type": "Multiply"}
        ],
        "edges": [{"from": "colour.Out", "to": "mul.A"}, {"from": "quality.Out", "to": "mul.B"}],
        "outputs": {"Color": "mul.Out"}
    });
    std::fs::write(dir.join("colour.graph.json"), graph.to_string()).unwrap();
    let mut renderer = penumbra_render::Renderer::new(ctx);
    let cases = [
        (None, None, [0.0, 1.0, 0.0]),
        (Some("_COLOR_RED"), Some("low"), [0.25, 0.0, 0.0]),
        (Some("_COLOR_BLUE"), Some("medium"), [0.0, 0.0, 0.5]),
        (Some("_COLOR_GREEN"), Some("high"), [0.0, 1.0, 0.0]),
        (None, Some("low"), [0.0, 0.25, 0.0]),
    ];
    for (entry, quality, want) in cases {
        let text = format!(
            "[camera]\nposition = [0.0, 0.0, 2.0]\n\n[settings]\nwidth = 8\nheight = 8\n{}\n\
             [materials.m]\ngraph = \"colour.graph.json\"\n{}\n\
             [[objects]]\nname = \"quad\"\nmesh = \"quad\"\nscale = 10\nmaterial = \"m\"\n",
            quality.map_or(String::new(), |q| format!("material_quality = \"{q}\"")),
            entry.map_or(String::new(), |e| format!("keywords = [\"{e}\"]")),
        );
        let path = dir.join("enum.scene.toml");
        let scene =
            penumbra_scene::Scene::parse(&text, Some(&path)).unwrap_or_else(|e| panic!("{e}"));
        let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
        let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
        let mut res = renderer
            .prepare(prepared, options)
            .unwrap_or_else(|e| panic!("{e}"));
        renderer.render(&mut res);
        let rgba = match renderer.read_output(&res).unwrap() {
            OutputImage::Float { rgba, .. } => rgba,
            OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
        };
        let got = pixel(&rgba, 8, 4, 4);
        assert!(
            (0..3).all(|i| (got[i] - want[i]).abs() <= 1e-6),
            "entry {entry:?}, quality {quality:?}: got {got:?}, want {want:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- Triplanar and the parallax nodes -------------------------------------------------------------

/// Writes a 4 x 4 linear RGBA image and returns its texels (as floats, row by row).
fn write_texels(path: &Path, texels: &[[u8; 4]; 16]) -> Vec<glam::Vec4> {
    let mut img = image::RgbaImage::new(4, 4);
    for (i, t) in texels.iter().enumerate() {
        img.put_pixel(i as u32 % 4, i as u32 / 4, image::Rgba(*t));
    }
    img.save(path).unwrap();
    texels
        .iter()
        .map(|t| glam::Vec4::new(t[0] as f32, t[1] as f32, t[2] as f32, t[3] as f32) / 255.0)
        .collect()
}

/// A Point + Repeat lookup of a 4 x 4 image at `uv`; `None` within 2% of a texel edge (where
/// the GPU's rounding could pick the neighbour).
fn point_repeat(texels: &[glam::Vec4], uv: glam::Vec2) -> Option<glam::Vec4> {
    let t = (uv - uv.floor()) * 4.0;
    let f = t - t.floor();
    if !(f.x > 0.02 && f.x < 0.98 && f.y > 0.02 && f.y < 0.98) {
        return None;
    }
    let (x, y) = ((t.x as usize).min(3), (t.y as usize).min(3));
    Some(texels[y * 4 + x])
}

/// Triplanar on the 8 x 8 preview quad (world = object space, T = +X, B = +Y, N = +Z), point
/// sampled with Repeat wrap: Position = the quad's position + (0.13, 0.29, 0.37) and a constant
/// tilted Normal, so all three projections and weights matter; each pixel is compared with
/// `triplanar_uvs` / `triplanar_weights` / `triplanar_blend` / `triplanar_normal` over the
/// texels. The Normal type with the flat `bump` default gives the normal itself.
#[test]
fn triplanar_blends_three_point_sampled_projections() {
    use penumbra_graph::nodes::{
        triplanar_blend, triplanar_normal, triplanar_uvs, triplanar_weights,
    };
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("triplanar");
    std::fs::create_dir_all(&dir).unwrap();
    let mut raw = [[0u8; 4]; 16];
    for (i, t) in raw.iter_mut().enumerate() {
        let i = i as u32;
        *t = [i * 16 + 5, 250 - i * 13, (i * 37) % 251, 255 - i * 7].map(|c| c as u8);
    }
    let texels = write_texels(&dir.join("colors.png"), &raw);
    let normal = glam::Vec3::new(0.48, -0.36, 0.8);
    let offset = glam::Vec3::new(0.13, 0.29, 0.37);
    let (tile, blend) = (1.0f32, 2.0f32);
    let node = |id: &str, ty: &str| {
        json!({"id": id, "type": "Triplanar", "texture_type": ty,
               "inputs": {"Normal": [normal.x, normal.y, normal.z], "Tile": tile, "Blend": blend}})
    };
    let mut world = node("normal_world", "normal");
    world["normal_output_space"] = json!("world");
    let mut object_in = node("normal_object", "normal");
    object_in["input_space"] = json!("object");
    let text = json!({
        "format": 1, "kind": "unlit", "name": "triplanar",
        "properties": [
            {"name": "Colors", "reference": "_Colors", "type": "texture2d", "default": "colors.png", "srgb": false},
            {"name": "Normals", "reference": "_Normals", "type": "texture2d", "default": "colors.png", "srgb": false},
            {"name": "Bump", "reference": "_Bump", "type": "texture2d", "default": "bump"}
        ],
        "nodes": [
            {"id": "tex", "type": "Property", "property": "_Colors"},
            {"id": "ntex", "type": "Property", "property": "_Normals"},
            {"id": "bump", "type": "Property", "property": "_Bump"},
            {"id": "point", "type": "SamplerState", "filter": "Point", "wrap": "Repeat"},
            {"id": "pos", "type": "Position", "space": "world"},
            {"id": "shift", "type": "Add", "inputs": {"B": [offset.x, offset.y, offset.z]}},
            node("default", "default"),
            node("normal_tangent", "normal"),
            world,
            object_in,
            node("flat", "normal")
        ],
        "edges": [
            {"from": "pos.Out", "to": "shift.A"},
            {"from": "tex.Out", "to": "default.Texture"},
            {"from": "point.Out", "to": "default.Sampler"},
            {"from": "shift.Out", "to": "default.Position"},
            {"from": "ntex.Out", "to": "normal_tangent.Texture"},
            {"from": "point.Out", "to": "normal_tangent.Sampler"},
            {"from": "shift.Out", "to": "normal_tangent.Position"},
            {"from": "ntex.Out", "to": "normal_world.Texture"},
            {"from": "point.Out", "to": "normal_world.Sampler"},
            {"from": "shift.Out", "to": "normal_world.Position"},
            {"from": "ntex.Out", "to": "normal_object.Texture"},
            {"from": "point.Out", "to": "normal_object.Sampler"},
            {"from": "shift.Out", "to": "normal_object.Position"},
            {"from": "bump.Out", "to": "flat.Texture"}
        ]
    })
    .to_string();
    let path = dir.join("triplanar.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let w = triplanar_weights(normal, blend);
    assert!((w.dot(glam::Vec3::ONE) - 1.0).abs() < 1e-6 && w.min_element() > 0.1);
    for node in [
        "default",
        "normal_tangent",
        "normal_world",
        "normal_object",
        "flat",
    ] {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node,
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for py in 0..SIZE {
            for px in 0..SIZE {
                let got = pixel(&rgba, SIZE, px, py);
                let n = SIZE as f32;
                let p = glam::Vec3::new(
                    (px as f32 + 0.5) / n - 0.5,
                    0.5 - (py as f32 + 0.5) / n,
                    0.0,
                ) + offset;
                let want = if node == "flat" {
                    normal.extend(1.0)
                } else {
                    let uvs = triplanar_uvs(p, tile);
                    let samples = uvs.map(|uv| {
                        point_repeat(&texels, uv)
                            .unwrap_or_else(|| panic!("test design: uv {uv} is on a texel edge"))
                    });
                    if node == "default" {
                        triplanar_blend(samples, w)
                    } else {
                        let unpacked =
                            samples.map(|s| penumbra_graph::nodes::unpack_normal_rg(s.x, s.y));
                        // The quad's frames are the identity: every output space is the same.
                        triplanar_normal(unpacked, normal, w).extend(1.0)
                    }
                };
                assert!(
                    (0..4).all(|i| (got[i] - want[i]).abs() <= 1e-4),
                    "{node} at ({px}, {py}): got {got:?}, want {want}"
                );
            }
        }
    }
}

/// Renders a scene file's text (written to `dir`) to float RGBA.
fn render_scene_text(ctx: &GpuContext, dir: &Path, text: &str) -> Vec<f32> {
    let path = dir.join("test.scene.toml");
    let scene = penumbra_scene::Scene::parse(text, Some(&path)).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let mut renderer = penumbra_render::Renderer::new(ctx.clone());
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    }
}

/// One tilted quad (scale 2, `rotation` in degrees) filling an 8 x 8 orthographic view from +Z:
/// the view direction is +Z everywhere, so its tangent-space value is the same at every pixel.
/// Returns (scene text, rotation, per-pixel UV0 of the quad).
fn tilted_quad_scene(graph: &str, rotation: [f32; 3]) -> (String, glam::Quat, Vec<glam::Vec2>) {
    let text = format!(
        r#"
[camera]
projection = "orthographic"
size = 0.5
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 8
height = 8

[materials.m]
graph = "{graph}"

[[objects]]
name = "quad"
mesh = "quad"
scale = 2.0
rotation = [{}, {}, {}]
material = "m"
"#,
        rotation[0], rotation[1], rotation[2]
    );
    let q = penumbra_scene::rotation_from_euler_degrees(glam::Vec3::from(rotation));
    let n = q * glam::Vec3::Z;
    let mut uvs = Vec::new();
    for py in 0..8 {
        for px in 0..8 {
            let x = -0.5 + (px as f32 + 0.5) / 8.0;
            let y = 0.5 - (py as f32 + 0.5) / 8.0;
            // The ray (x, y, 3) - t Z meets the plane through the origin with normal n.
            let z = -(n.x * x + n.y * y) / n.z;
            let local = q.inverse() * glam::Vec3::new(x, y, z) / 2.0;
            uvs.push(glam::Vec2::new(local.x + 0.5, 0.5 - local.y));
        }
    }
    (text, q, uvs)
}

/// Parallax Mapping and Parallax Occlusion Mapping on tilted quads: the tangent-space view is
/// (Z·T, Z·B, Z·N) at every pixel, so each pixel's ParallaxUVs (and POM's PixelDepthOffset)
/// follow from its UV0 by `parallax_offset` / `parallax_occlusion_mapping`. Parallax Mapping
/// reads a 4 x 4 heightmap's green channel at the pixel's UV (point sampled); POM a constant
/// height h, where the secant search lands exactly on h: offset (1 − h) view.xy / −view.z.
#[test]
fn parallax_nodes_offset_uvs_by_the_tangent_space_view() {
    use penumbra_graph::nodes::{parallax_occlusion_mapping, parallax_offset, PomInputs};
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("parallax");
    std::fs::create_dir_all(&dir).unwrap();
    let mut raw = [[0u8; 4]; 16];
    for (i, t) in raw.iter_mut().enumerate() {
        *t = [9, (i as u8) * 15 + 20, 200, 255];
    }
    let texels = write_texels(&dir.join("height.png"), &raw);
    let h = 115.0 / 255.0;
    write_texels(&dir.join("flat.png"), &[[115, 0, 0, 255]; 16]);
    let (amplitude, pom_amplitude, steps) = (8.0f32, 10.0f32, 6.0f32);
    let graph = |name: &str, tex: &str, node: J, depth: bool| {
        let mut edges = vec![
            json!({"from": "tex.Out", "to": "p.Heightmap"}),
            json!({"from": "point.Out", "to": "p.HeightmapSampler"}),
            json!({"from": "p.ParallaxUVs", "to": "uv.In"}),
        ];
        if depth {
            edges.push(json!({"from": "p.PixelDepthOffset", "to": "out.Z"}));
        }
        edges.push(json!({"from": "uv.R", "to": "out.X"}));
        edges.push(json!({"from": "uv.G", "to": "out.Y"}));
        let text = json!({
            "format": 1, "kind": "unlit", "name": name,
            "properties": [{"name": "Height", "reference": "_Height", "type": "texture2d", "default": tex, "srgb": false}],
            "nodes": [
                {"id": "tex", "type": "Property", "property": "_Height"},
                {"id": "point", "type": "SamplerState", "filter": "Point", "wrap": "Repeat"},
                node,
                {"id": "uv", "type": "Split"},
                {"id": "out", "type": "Vector3"}
            ],
            "edges": edges,
            "outputs": {"Color": "out.Out"}
        });
        std::fs::write(dir.join(format!("{name}.graph.json")), text.to_string()).unwrap();
        format!("{name}.graph.json")
    };
    let parallax = graph(
        "parallax",
        "height.png",
        json!({"id": "p", "type": "ParallaxMapping", "inputs": {"Amplitude": amplitude}}),
        false,
    );
    let pom = graph(
        "pom",
        "flat.png",
        json!({"id": "p", "type": "ParallaxOcclusionMapping",
               "inputs": {"Amplitude": pom_amplitude, "Steps": steps}}),
        true,
    );
    for rotation in [[0.0, 35.0, 0.0], [-25.0, 20.0, 0.0]] {
        for (graph, is_pom) in [(&parallax, false), (&pom, true)] {
            let (text, q, uvs) = tilted_quad_scene(graph, rotation);
            let rgba = render_scene_text(&ctx, &dir, &text);
            let (t, b, n) = (q * glam::Vec3::X, q * glam::Vec3::Y, q * glam::Vec3::Z);
            let view_ts = glam::Vec3::new(t.z, b.z, n.z).normalize();
            let mut compared = 0;
            for (i, uv) in uvs.iter().enumerate() {
                let (px, py) = (i as u32 % 8, i as u32 / 8);
                let got = pixel(&rgba, 8, px, py);
                let want = if is_pom {
                    // Scale 2: world_to_object's rows have length 1/2.
                    let view = view_ts * glam::Vec3::new(0.5, 0.5, 1.0);
                    let max_height = pom_amplitude * 0.01;
                    let view_uv =
                        glam::Vec3::new(view.x * max_height, -view.y * max_height, view.z)
                            .normalize();
                    let (offset, height) = parallax_occlusion_mapping(
                        &|_| h,
                        PomInputs {
                            uv: *uv,
                            view_uv,
                            steps: steps as i32,
                            lod: 0.0,
                            lod_threshold: 0.0,
                        },
                    );
                    let closed = (1.0 - h) * glam::Vec2::new(view_uv.x, view_uv.y) / -view_uv.z;
                    assert!((offset - closed).length() < 1e-5, "{offset} vs {closed}");
                    assert!((height - h).abs() < 1e-6);
                    let depth = (max_height - height * max_height) / view.z.max(0.0001);
                    [uv.x + offset.x, uv.y + offset.y, depth]
                } else {
                    let Some(texel) = point_repeat(&texels, *uv) else {
                        continue;
                    };
                    let o = parallax_offset(texel.y, amplitude * 0.01, view_ts);
                    [uv.x + o.x, uv.y + o.y, 0.0]
                };
                compared += 1;
                assert!(
                    (0..3).all(|c| (got[c] - want[c]).abs() <= 2e-4),
                    "{graph} rotated {rotation:?} at ({px}, {py}): got {got:?}, want {want:?}"
                );
            }
            assert!(
                compared >= 32,
                "{graph}: only {compared} pixels away from texel edges"
            );
        }
    }
}

/// Parallax Occlusion Mapping over a 4 x 4 heightmap whose red texels lie between the ray
/// heights (odd sixteenths, Steps 8), with an Amplitude that carries the search across texels:
/// each pixel against `parallax_occlusion_mapping` over the point-sampled texels (pixels whose
/// search samples near a texel edge are skipped: the GPU may round to the neighbour there).
#[test]
fn parallax_occlusion_mapping_searches_a_point_sampled_heightmap() {
    use penumbra_graph::nodes::{parallax_occlusion_mapping, PomInputs};
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pom_search");
    std::fs::create_dir_all(&dir).unwrap();
    let levels = [
        8u8, 24, 40, 56, 72, 88, 104, 120, 136, 152, 168, 184, 200, 215, 231, 247,
    ];
    let order = [3usize, 14, 7, 0, 11, 5, 15, 9, 1, 12, 6, 2, 10, 4, 13, 8];
    let mut raw = [[0u8; 4]; 16];
    for (t, o) in raw.iter_mut().zip(order) {
        *t = [levels[o], 0, 0, 255];
    }
    let texels = write_texels(&dir.join("height.png"), &raw);
    let (amplitude, steps) = (100.0f32, 8.0f32);
    let text = json!({
        "format": 1, "kind": "unlit", "name": "pom search",
        "properties": [{"name": "Height", "reference": "_Height", "type": "texture2d", "default": "height.png", "srgb": false}],
        "nodes": [
            {"id": "tex", "type": "Property", "property": "_Height"},
            {"id": "point", "type": "SamplerState", "filter": "Point", "wrap": "Repeat"},
            {"id": "p", "type": "ParallaxOcclusionMapping", "inputs": {"Amplitude": amplitude, "Steps": steps}},
            {"id": "uv", "type": "Split"},
            {"id": "out", "type": "Vector3"}
        ],
        "edges": [
            {"from": "tex.Out", "to": "p.Heightmap"},
            {"from": "point.Out", "to": "p.HeightmapSampler"},
            {"from": "p.ParallaxUVs", "to": "uv.In"},
            {"from": "uv.R", "to": "out.X"},
            {"from": "uv.G", "to": "out.Y"},
            {"from": "p.PixelDepthOffset", "to": "out.Z"}
        ],
        "outputs": {"Color": "out.Out"}
    });
    std::fs::write(dir.join("pom.graph.json"), text.to_string()).unwrap();
    let mut compared = 0;
    let mut moved = 0;
    for rotation in [[0.0, 35.0, 0.0], [-30.0, -20.0, 0.0]] {
        let (scene, q, uvs) = tilted_quad_scene("pom.graph.json", rotation);
        let rgba = render_scene_text(&ctx, &dir, &scene);
        let (t, b, n) = (q * glam::Vec3::X, q * glam::Vec3::Y, q * glam::Vec3::Z);
        let view = glam::Vec3::new(t.z, b.z, n.z).normalize() * glam::Vec3::new(0.5, 0.5, 1.0);
        let max_height = amplitude * 0.01;
        let view_uv =
            glam::Vec3::new(view.x * max_height, -view.y * max_height, view.z).normalize();
        for (i, uv) in uvs.iter().enumerate() {
            let edge = std::cell::Cell::new(false);
            let height = |at: glam::Vec2| match point_repeat(&texels, at) {
                Some(t) => t.x,
                None => {
                    edge.set(true);
                    0.0
                }
            };
            let (offset, h) = parallax_occlusion_mapping(
                &height,
                PomInputs {
                    uv: *uv,
                    view_uv,
                    steps: steps as i32,
                    lod: 0.0,
                    lod_threshold: 0.0,
                },
            );
            if edge.get() {
                continue;
            }
            let want = [
                uv.x + offset.x,
                uv.y + offset.y,
                (max_height - h * max_height) / view.z.max(0.0001),
            ];
            let got = pixel(&rgba, 8, i as u32 % 8, i as u32 / 8);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() <= 2e-4),
                "rotated {rotation:?} at pixel {i}: got {got:?}, want {want:?}"
            );
            compared += 1;
            if offset.length() > 0.25 {
                moved += 1;
            }
        }
    }
    assert!(
        compared >= 48 && moved >= 8,
        "only {compared} pixels compared, {moved} moved by a texel or more"
    );
}

/// The triplanar example (examples/scenes/triplanar.scene.toml): the cube, tilted 25 degrees
/// about X and turned 45 about Y, shows its +Z, -X and +Y faces under the orthographic camera;
/// each face pixel is the three projections of the point-sampled tiles at the point where the
/// pixel's ray meets the face, weighted by the face normal with Blend 4 (`triplanar_uvs`,
/// `triplanar_weights`, `triplanar_blend`). Pixels whose projections land near a texel edge
/// are skipped.
#[test]
fn triplanar_example_blends_the_projections_on_the_cube_faces() {
    use penumbra_graph::nodes::{triplanar_blend, triplanar_uvs, triplanar_weights};
    let ctx = gpu();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let img = image::open(root.join("graphs/triplanar/tiles.png"))
        .unwrap()
        .to_rgba8();
    let texels: Vec<glam::Vec4> = img
        .pixels()
        .map(|p| glam::Vec4::from_array(p.0.map(|c| c as f32 / 255.0)))
        .collect();
    assert_eq!(texels.len(), 16);
    let path = root.join("scenes/triplanar.scene.toml");
    let scene = penumbra_scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let (width, height) = (options.width, options.height);
    assert_eq!((width, height), (128, 64));
    let mut renderer = penumbra_render::Renderer::new(ctx);
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    let rgba = match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    };
    let q = penumbra_scene::rotation_from_euler_degrees(glam::Vec3::new(25.0, 45.0, 0.0));
    let centre = glam::Vec3::new(-1.0, 0.0, 0.0);
    let half = 0.6;
    let mut compared = [0; 3];
    for py in 0..height {
        for px in 0..width / 2 {
            let x = -2.0 + (px as f32 + 0.5) / 32.0;
            let y = 1.0 - (py as f32 + 0.5) / 32.0;
            let faces = [glam::Vec3::Z, glam::Vec3::NEG_X, glam::Vec3::Y];
            for (face, local_n) in faces.iter().enumerate() {
                let n = q * *local_n;
                assert!(n.z > 0.2, "test design: face {face} faces the camera");
                let rel = glam::Vec2::new(x - centre.x, y);
                let z = (half - n.x * rel.x - n.y * rel.y) / n.z;
                let p = glam::Vec3::new(x, y, z);
                let local = q.inverse() * (p - centre) / (2.0 * half);
                let inside = [local.x, local.y, local.z]
                    .iter()
                    .zip([local_n.x, local_n.y, local_n.z])
                    .all(|(c, axis)| axis != 0.0 || c.abs() < 0.45);
                if !inside {
                    continue;
                }
                let samples = triplanar_uvs(p, 1.0).map(|uv| point_repeat(&texels, uv));
                let [Some(sx), Some(sy), Some(sz)] = samples else {
                    continue;
                };
                let w = triplanar_weights(n, 4.0);
                assert!((w.dot(glam::Vec3::ONE) - 1.0).abs() < 1e-6);
                let want = triplanar_blend([sx, sy, sz], w);
                let got = pixel(&rgba, width, px, py);
                assert!(
                    (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-4),
                    "face {face} pixel ({px}, {py}): got {got:?}, want {want}"
                );
                compared[face] += 1;
            }
        }
    }
    assert!(
        compared.iter().all(|&c| c >= 100),
        "pixels compared per face: {compared:?}"
    );
}

/// Texture Size and Calculate Level Of Detail Texture 2D on the 8 x 8 preview quad with a
/// 4 x 2 image (3 mip levels: 4 x 2, 2 x 1, 1 x 1): Width 4, Height 2, texel 1/4 and 1/2; the
/// white default is 1 x 1. UV0 steps 1/8 per pixel, so UV × k spans 4k/8 texels per pixel
/// across and 2k/8 down: LOD = log2(k / 2), clamped to [0, 2].
#[test]
fn texture_size_and_level_of_detail_follow_the_image_size() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("texture_size");
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbaImage::from_pixel(4, 2, image::Rgba([10, 20, 30, 255]))
        .save(dir.join("wide.png"))
        .unwrap();
    let mut nodes = vec![
        json!({"id": "tex", "type": "Property", "property": "_Wide"}),
        json!({"id": "white", "type": "Property", "property": "_White"}),
        json!({"id": "size", "type": "TextureSize"}),
        json!({"id": "white_size", "type": "TextureSize"}),
    ];
    let mut edges = vec![
        json!({"from": "tex.Out", "to": "size.Texture"}),
        json!({"from": "white.Out", "to": "white_size.Texture"}),
    ];
    let scales = [1.0f32, 2.0, 8.0, 16.0, 64.0];
    for (i, k) in scales.iter().enumerate() {
        for clamp in [true, false] {
            let id = format!("lod{i}_{clamp}");
            nodes.push(json!({"id": format!("uv{i}_{clamp}"), "type": "TilingAndOffset", "inputs": {"Tiling": [k, k]}}));
            nodes
                .push(json!({"id": id, "type": "CalculateLevelOfDetailTexture2D", "clamp": clamp}));
            edges.push(json!({"from": "tex.Out", "to": format!("{id}.Texture")}));
            edges.push(json!({"from": format!("uv{i}_{clamp}.Out"), "to": format!("{id}.UV")}));
        }
    }
    let text = json!({
        "format": 1, "kind": "unlit", "name": "texture size",
        "properties": [
            {"name": "Wide", "reference": "_Wide", "type": "texture2d", "default": "wide.png"},
            {"name": "White", "reference": "_White", "type": "texture2d", "default": "white"}
        ],
        "nodes": nodes,
        "edges": edges
    })
    .to_string();
    let path = dir.join("size.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut cases: Vec<(String, &str, f32)> = vec![
        ("size".into(), "Width", 4.0),
        ("size".into(), "Height", 2.0),
        ("size".into(), "TexelWidth", 0.25),
        ("size".into(), "TexelHeight", 0.5),
        ("white_size".into(), "Width", 1.0),
        ("white_size".into(), "TexelHeight", 1.0),
    ];
    for (i, k) in scales.iter().enumerate() {
        let lod = (k / 2.0).log2();
        cases.push((format!("lod{i}_true"), "LOD", lod.clamp(0.0, 2.0)));
        cases.push((format!("lod{i}_false"), "LOD", lod));
    }
    for (node, port, want) in cases {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node: &node,
                port: Some(port),
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for (px, py) in [(0, 0), (3, 4), (7, 7)] {
            let got = pixel(&rgba, SIZE, px, py)[0];
            assert!(
                (got - want).abs() <= 1e-4,
                "{node}.{port} at ({px}, {py}): got {got}, want {want}"
            );
        }
    }
}

/// Sample Texture 2D's Mip Sampling Modes on the 8 x 8 preview quad with a 2 x 2 linear image
/// and a Point sampler (nearest mip): level 1 is the texels' average (60, 100, 140, 255) / 255
/// (integers: the box filter is exact). Standard picks level 0 (λ = log2(2 / 8) = −2); LOD 1
/// and Bias 3.2 (λ = 1.2) give level 1, LOD 0.2 and Bias 0 level 0; Gradient with DDX = DDY =
/// 0.5 along the axes gives λ = 0 (level 0) and with 1.2, λ = log2(2.4) (level 1).
#[test]
fn sample_texture_2d_mip_sampling_modes_pick_the_expected_level() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mip_modes");
    std::fs::create_dir_all(&dir).unwrap();
    let texels = [
        [0u8, 40, 80, 255],
        [40, 80, 120, 255],
        [80, 120, 160, 255],
        [120, 160, 200, 255],
    ];
    let mut img = image::RgbaImage::new(2, 2);
    for (i, t) in texels.iter().enumerate() {
        img.put_pixel(i as u32 % 2, i as u32 / 2, image::Rgba(*t));
    }
    img.save(dir.join("mips.png")).unwrap();
    let level1 = [60.0 / 255.0, 100.0 / 255.0, 140.0 / 255.0, 1.0];
    let cases: Vec<(J, bool)> = vec![
        (json!({"mip_sampling_mode": "Standard"}), false),
        (
            json!({"mip_sampling_mode": "LOD", "inputs": {"LOD": 1.0}}),
            true,
        ),
        (
            json!({"mip_sampling_mode": "LOD", "inputs": {"LOD": 0.2}}),
            false,
        ),
        (
            json!({"mip_sampling_mode": "Bias", "inputs": {"Bias": 3.2}}),
            true,
        ),
        (
            json!({"mip_sampling_mode": "Bias", "inputs": {"Bias": 0.0}}),
            false,
        ),
        (
            json!({"mip_sampling_mode": "Gradient", "inputs": {"DDX": [0.5, 0.0], "DDY": [0.0, 0.5]}}),
            false,
        ),
        (
            json!({"mip_sampling_mode": "Gradient", "inputs": {"DDX": [1.2, 0.0], "DDY": [0.0, 1.2]}}),
            true,
        ),
    ];
    let mut nodes = vec![
        json!({"id": "tex", "type": "Property", "property": "_Mips"}),
        json!({"id": "point", "type": "SamplerState", "filter": "Point", "wrap": "Clamp"}),
    ];
    let mut edges = Vec::new();
    for (i, (settings, _)) in cases.iter().enumerate() {
        let mut n = settings.clone();
        n["id"] = json!(format!("s{i}"));
        n["type"] = json!("SampleTexture2D");
        nodes.push(n);
        edges.push(json!({"from": "tex.Out", "to": format!("s{i}.Texture")}));
        edges.push(json!({"from": "point.Out", "to": format!("s{i}.Sampler")}));
    }
    let text = json!({
        "format": 1, "kind": "unlit", "name": "mip modes",
        "properties": [{"name": "Mips", "reference": "_Mips", "type": "texture2d", "default": "mips.png", "srgb": false}],
        "nodes": nodes,
        "edges": edges
    })
    .to_string();
    let path = dir.join("mips.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    for (i, (settings, is_level1)) in cases.iter().enumerate() {
        let node = format!("s{i}");
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node: &node,
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{settings}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for py in 0..SIZE {
            for px in 0..SIZE {
                let want = if *is_level1 {
                    level1
                } else {
                    let t = texels[(py / 4 * 2 + px / 4) as usize];
                    t.map(|c| c as f32 / 255.0)
                };
                let got = pixel(&rgba, SIZE, px, py);
                assert!(
                    (0..4).all(|c| (got[c] - want[c]).abs() <= 1e-4),
                    "{settings} at ({px}, {py}): got {got:?}, want {want:?}"
                );
            }
        }
    }
}

/// Gather Texture 2D on the 8 x 8 preview quad with a 4 x 4 image, Clamp wrap: at each pixel
/// the red channel of the 2 x 2 texels around UV (i0 = floor(u × 4 − 0.5), j0 likewise, the
/// next texel i1 = i0 + 1, clamped to the image), in Unity's order (i0, j1), (i1, j1), (i1, j0),
/// (i0, j0): counter-clockwise from the lower left; Offset (1, −1) moves the block one texel
/// right and up.
#[test]
fn gather_texture_2d_returns_the_four_reds_counter_clockwise() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gather");
    std::fs::create_dir_all(&dir).unwrap();
    let mut raw = [[0u8; 4]; 16];
    for (i, t) in raw.iter_mut().enumerate() {
        *t = [(i as u8) * 16 + 3, 0, 0, 255];
    }
    let texels = write_texels(&dir.join("reds.png"), &raw);
    let text = json!({
        "format": 1, "kind": "unlit", "name": "gather",
        "properties": [{"name": "Reds", "reference": "_Reds", "type": "texture2d", "default": "reds.png", "srgb": false}],
        "nodes": [
            {"id": "tex", "type": "Property", "property": "_Reds"},
            {"id": "clamp", "type": "SamplerState", "filter": "Point", "wrap": "Clamp"},
            {"id": "g", "type": "GatherTexture2D"},
            {"id": "g_offset", "type": "GatherTexture2D", "inputs": {"Offset": [1.0, -1.0]}}
        ],
        "edges": [
            {"from": "tex.Out", "to": "g.Texture"},
            {"from": "clamp.Out", "to": "g.Sampler"},
            {"from": "tex.Out", "to": "g_offset.Texture"},
            {"from": "clamp.Out", "to": "g_offset.Sampler"}
        ]
    })
    .to_string();
    let path = dir.join("gather.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let red = |i: i32, j: i32| texels[(j.clamp(0, 3) * 4 + i.clamp(0, 3)) as usize].x;
    for (node, (ox, oy)) in [("g", (0, 0)), ("g_offset", (1, -1))] {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node,
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for py in 0..SIZE {
            for px in 0..SIZE {
                let u = (px as f32 + 0.5) / SIZE as f32;
                let v = (py as f32 + 0.5) / SIZE as f32;
                let i0 = (u * 4.0 - 0.5).floor() as i32 + ox;
                let j0 = (v * 4.0 - 0.5).floor() as i32 + oy;
                let want = [
                    red(i0, j0 + 1),
                    red(i0 + 1, j0 + 1),
                    red(i0 + 1, j0),
                    red(i0, j0),
                ];
                let got = pixel(&rgba, SIZE, px, py);
                assert!(
                    (0..4).all(|c| (got[c] - want[c]).abs() <= 1e-6),
                    "{node} at ({px}, {py}): got {got:?}, want {want:?}"
                );
            }
        }
    }
}

/// Sampler State's Anisotropic Filtering on a quad tilted 80 degrees about X under an
/// orthographic camera (32 x 32): a 4 x 64 image of alternating black and white columns is
/// magnified across (u: 1/8 texel per pixel) and minified ~11x along v. Trilinear filtering
/// takes its LOD from the longer axis (λ ≈ 3.5, mips 1 texel wide: flat 0.5 grey); x16
/// anisotropic filtering takes it from the shorter one (λ < 0: mip 0), so the columns stay:
/// the row through the quad's middle keeps its contrast only with anisotropy.
#[test]
fn anisotropic_sampler_keeps_stripes_that_trilinear_blurs() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("anisotropy");
    std::fs::create_dir_all(&dir).unwrap();
    let img = image::RgbaImage::from_fn(4, 64, |x, _| {
        let c = if x % 2 == 0 { 0 } else { 255 };
        image::Rgba([c, c, c, 255])
    });
    img.save(dir.join("stripes.png")).unwrap();
    let mut contrast = Vec::new();
    for aniso in ["None", "x16"] {
        let graph = json!({
            "format": 1, "kind": "unlit", "name": "anisotropy",
            "properties": [{"name": "Stripes", "reference": "_Stripes", "type": "texture2d", "default": "stripes.png", "srgb": false}],
            "nodes": [
                {"id": "tex", "type": "Property", "property": "_Stripes"},
                {"id": "sampler", "type": "SamplerState", "filter": "Trilinear", "wrap": "Repeat", "anisotropic_filtering": aniso},
                {"id": "s", "type": "SampleTexture2D"}
            ],
            "edges": [
                {"from": "tex.Out", "to": "s.Texture"},
                {"from": "sampler.Out", "to": "s.Sampler"}
            ],
            "outputs": {"Color": "s.RGBA"}
        });
        let name = format!("aniso_{aniso}.graph.json");
        std::fs::write(dir.join(&name), graph.to_string()).unwrap();
        let text = format!(
            r#"
[camera]
projection = "orthographic"
size = 0.5
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]

[settings]
clear_color = [0.0, 0.0, 1.0, 1.0]
tonemapping = "none"
msaa = 1
width = 32
height = 32

[materials.m]
graph = "{name}"

[[objects]]
name = "quad"
mesh = "quad"
rotation = [80.0, 0.0, 0.0]
material = "m"
"#
        );
        let rgba = render_scene_text(&ctx, &dir, &text);
        let row: Vec<f32> = (2..30).map(|x| pixel(&rgba, 32, x, 16)[0]).collect();
        // The row lies on the quad (blue clear colour elsewhere).
        assert!(
            (2..30).all(|x| pixel(&rgba, 32, x, 16)[2] == pixel(&rgba, 32, x, 16)[0]),
            "row 16 is not on the quad: {row:?}"
        );
        let (lo, hi) = row
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
        contrast.push(hi - lo);
    }
    assert!(
        contrast[0] < 0.1 && contrast[1] > 0.6,
        "row contrast trilinear {}, anisotropic x16 {}",
        contrast[0],
        contrast[1]
    );
}

/// Texture 2D Asset and Split Texture Transform. Preview: a Texture 2D Asset of a 2 x 2 linear
/// image, point sampled, gives each texel in its quarter of the 8 x 8 quad, and Texture Size
/// reads its `_TexelSize` (the renderer fills it from the bound image); Split Texture Transform
/// of a texture property with tiling (2, 3) and offset (0.25, −0.5) gives those, of its
/// TextureOnly (and of a Texture 2D Asset) the identity (1, 1), (0, 0), and TextureOnly samples
/// the same texels (Sample Texture 2D never applies `_ST`, as Unity's). Scene: a material's
/// `_Tex_ST = [4, 5, 0.5, 0.75]` reaches Tiling and Offset, and `_Tex_TexelSize` the bound
/// image's width; `_Tex_ST` with 2 numbers is refused naming the material.
#[test]
fn texture_2d_asset_and_split_texture_transform() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("texture_asset");
    std::fs::create_dir_all(&dir).unwrap();
    let raw = [
        [10u8, 20, 30, 255],
        [200, 40, 60, 255],
        [70, 180, 90, 255],
        [110, 120, 250, 255],
    ];
    let mut img = image::RgbaImage::new(2, 2);
    for (i, t) in raw.iter().enumerate() {
        img.put_pixel(i as u32 % 2, i as u32 / 2, image::Rgba(*t));
    }
    img.save(dir.join("known.png")).unwrap();
    let text = json!({
        "format": 1, "kind": "unlit", "name": "texture asset",
        "properties": [{"name": "Tex", "reference": "_Tex", "type": "texture2d",
            "default": "known.png", "srgb": false, "tiling": [2.0, 3.0], "offset": [0.25, -0.5]}],
        "nodes": [
            {"id": "asset", "type": "Texture2DAsset", "texture": "known.png", "srgb": false},
            {"id": "point", "type": "SamplerState", "filter": "Point", "wrap": "Clamp"},
            {"id": "sample", "type": "SampleTexture2D"},
            {"id": "size", "type": "TextureSize"},
            {"id": "tex", "type": "Property", "property": "_Tex"},
            {"id": "split", "type": "SplitTextureTransform"},
            {"id": "split_only", "type": "SplitTextureTransform"},
            {"id": "split_asset", "type": "SplitTextureTransform"},
            {"id": "sample_only", "type": "SampleTexture2D"}
        ],
        "edges": [
            {"from": "asset.Out", "to": "sample.Texture"},
            {"from": "point.Out", "to": "sample.Sampler"},
            {"from": "asset.Out", "to": "size.Texture"},
            {"from": "tex.Out", "to": "split.In"},
            {"from": "split.TextureOnly", "to": "split_only.In"},
            {"from": "asset.Out", "to": "split_asset.In"},
            {"from": "split.TextureOnly", "to": "sample_only.Texture"},
            {"from": "point.Out", "to": "sample_only.Sampler"}
        ]
    })
    .to_string();
    let path = dir.join("asset.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let preview = |node: &str, port: &str| {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node,
                port: Some(port),
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        render(&ctx, compiled, PreviewMesh::Quad, SIZE)
    };
    for node in ["sample", "sample_only"] {
        let rgba = preview(node, "RGBA");
        for py in 0..SIZE {
            for px in 0..SIZE {
                let t = raw[((py / 4) * 2 + px / 4) as usize];
                let want = t.map(|b| b as f32 / 255.0);
                let got = pixel(&rgba, SIZE, px, py);
                assert!(
                    (0..4).all(|c| (got[c] - want[c]).abs() <= 1e-6),
                    "{node} at ({px}, {py}): got {got:?}, want {want:?}"
                );
            }
        }
    }
    let cases: [(&str, &str, [f32; 2]); 8] = [
        ("size", "Width", [2.0, 2.0]),
        ("size", "TexelHeight", [0.5, 0.5]),
        ("split", "Tiling", [2.0, 3.0]),
        ("split", "Offset", [0.25, -0.5]),
        ("split_only", "Tiling", [1.0, 1.0]),
        ("split_only", "Offset", [0.0, 0.0]),
        ("split_asset", "Tiling", [1.0, 1.0]),
        ("split_asset", "Offset", [0.0, 0.0]),
    ];
    for (node, port, want) in cases {
        let rgba = preview(node, port);
        let got = pixel(&rgba, SIZE, 3, 5);
        let got = if port.starts_with("Texel") || port == "Width" {
            [got[0], got[0]]
        } else {
            [got[0], got[1]]
        };
        assert_eq!(got, want, "{node}.{port}");
    }

    // A scene material's tiling and offset, and the bound image's _TexelSize.
    let scene_graph = json!({
        "format": 1, "kind": "unlit", "name": "st",
        "properties": [{"name": "Tex", "reference": "_Tex", "type": "texture2d", "default": "white"}],
        "nodes": [
            {"id": "tex", "type": "Property", "property": "_Tex"},
            {"id": "split", "type": "SplitTextureTransform"},
            {"id": "size", "type": "TextureSize"},
            {"id": "ten", "type": "Multiply", "inputs": {"B": 10.0}},
            {"id": "sum", "type": "Add"},
            {"id": "out", "type": "Vector3"},
            {"id": "xy", "type": "Split"}
        ],
        "edges": [
            {"from": "tex.Out", "to": "split.In"},
            {"from": "tex.Out", "to": "size.Texture"},
            {"from": "split.Offset", "to": "ten.A"},
            {"from": "split.Tiling", "to": "sum.A"},
            {"from": "ten.Out", "to": "sum.B"},
            {"from": "sum.Out", "to": "xy.In"},
            {"from": "xy.R", "to": "out.X"},
            {"from": "xy.G", "to": "out.Y"},
            {"from": "size.Width", "to": "out.Z"}
        ],
        "outputs": {"Color": "out.Out"}
    });
    std::fs::write(dir.join("st.graph.json"), scene_graph.to_string()).unwrap();
    let scene = |st: &str| {
        format!(
            r#"
[camera]
projection = "orthographic"
size = 0.5
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 8
height = 8

[materials.m]
graph = "st.graph.json"
properties = {{ _Tex = "known.png", _Tex_ST = {st} }}

[[objects]]
name = "quad"
mesh = "quad"
material = "m"
"#
        )
    };
    let rgba = render_scene_text(&ctx, &dir, &scene("[4.0, 5.0, 0.5, 0.75]"));
    let got = pixel(&rgba, SIZE, 4, 4);
    assert_eq!([got[0], got[1], got[2]], [9.0, 12.5, 2.0]);
    let text = scene("[4.0, 5.0]");
    let parsed = penumbra_scene::Scene::parse(&text, Some(&dir.join("bad.scene.toml"))).unwrap();
    let Err(e) = penumbra_assets::prepare(parsed) else {
        panic!("a 2-number _ST was accepted")
    };
    let e = e.to_string();
    assert!(
        e.contains("material `m`") && e.contains("_Tex_ST") && e.contains("4 numbers"),
        "{e}"
    );
}

/// The tiling example (examples/scenes/tiling.scene.toml): each pixel of the left quad is the
/// point-sampled tile at UV × the graph's default tiling (2, 2); of the right quad at
/// UV × (4, 1) + (0.125, 0), its material's `_BaseMap_ST` (no UV lands on a texel edge).
#[test]
fn tiling_example_applies_each_materials_st() {
    let ctx = gpu();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let img = image::open(root.join("graphs/triplanar/tiles.png"))
        .unwrap()
        .to_rgba8();
    let texels: Vec<glam::Vec4> = img
        .pixels()
        .map(|p| glam::Vec4::from_array(p.0.map(|c| c as f32 / 255.0)))
        .collect();
    assert_eq!(texels.len(), 16);
    let scene = penumbra_scene::Scene::load(&root.join("scenes/tiling.scene.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    assert_eq!((options.width, options.height), (128, 64));
    let mut renderer = penumbra_render::Renderer::new(ctx);
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    let rgba = match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    };
    for py in 0..64u32 {
        for px in 0..128u32 {
            let st = if px < 64 {
                [2.0, 2.0, 0.0, 0.0]
            } else {
                [4.0, 1.0, 0.125, 0.0]
            };
            let u = ((px % 64) as f32 + 0.5) / 64.0 * st[0] + st[2];
            let v = (py as f32 + 0.5) / 64.0 * st[1] + st[3];
            let i = (u.fract() * 4.0).floor() as usize + 4 * (v.fract() * 4.0).floor() as usize;
            let want = texels[i];
            let got = pixel(&rgba, 128, px, py);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-4),
                "pixel ({px}, {py}): got {got:?}, want {want}"
            );
        }
    }
}

/// Cubemaps: a Cubemap property of six 2 x 2 single-colour faces (+X red, −X green, +Y blue,
/// −Y yellow, +Z magenta, −Z cyan: 0 or 1 per channel, exact after sRGB decoding and the
/// half-float upload) sampled by Sample Cubemap along each axis gives that face's colour, and
/// Sample Reflected Cubemap gives the face reflect(−ViewDir, Normal) hits (ViewDir +Z, Normal
/// +X: −Z; Normal (1, 0, 1) / √2: +X); a Cubemap Asset of a constant equirectangular EXR
/// gives its colour at LOD 0 and 1 (any direction). A scene material's six faces reach the
/// same node; faces of two sizes are refused naming the file.
#[test]
fn cubemaps_sample_their_faces() {
    let ctx = gpu();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cubemaps");
    std::fs::create_dir_all(&dir).unwrap();
    let colours: [[u8; 3]; 6] = [
        [255, 0, 0],
        [0, 255, 0],
        [0, 0, 255],
        [255, 255, 0],
        [255, 0, 255],
        [0, 255, 255],
    ];
    let names = ["px", "nx", "py", "ny", "pz", "nz"];
    for (name, c) in names.iter().zip(colours) {
        image::RgbaImage::from_pixel(2, 2, image::Rgba([c[0], c[1], c[2], 255]))
            .save(dir.join(format!("{name}.png")))
            .unwrap();
    }
    image::RgbaImage::from_pixel(4, 4, image::Rgba([9, 9, 9, 255]))
        .save(dir.join("big.png"))
        .unwrap();
    image::Rgb32FImage::from_pixel(8, 4, image::Rgb([0.25, 0.5, 2.0]))
        .save_with_format(dir.join("sky.exr"), image::ImageFormat::OpenExr)
        .unwrap();
    let faces: Vec<String> = names.iter().map(|n| format!("{n}.png")).collect();
    let axes: [[f32; 3]; 6] = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let mut nodes = vec![
        json!({"id": "cube", "type": "Property", "property": "_Cube"}),
        json!({"id": "sky", "type": "CubemapAsset", "cubemap": "sky.exr"}),
        json!({"id": "sky0", "type": "SampleCubemap", "inputs": {"Dir": [0.3, 0.8, -0.2]}}),
        json!({"id": "sky1", "type": "SampleCubemap", "inputs": {"Dir": [-0.5, -0.1, 0.4], "LOD": 1.0}}),
        json!({"id": "refl_nz", "type": "SampleReflectedCubemap",
            "inputs": {"ViewDir": [0.0, 0.0, 1.0], "Normal": [1.0, 0.0, 0.0]}}),
        json!({"id": "refl_px", "type": "SampleReflectedCubemap",
            "inputs": {"ViewDir": [0.0, 0.0, 1.0], "Normal": [h, 0.0, h]}}),
    ];
    let mut edges = vec![
        json!({"from": "sky.Out", "to": "sky0.Cube"}),
        json!({"from": "sky.Out", "to": "sky1.Cube"}),
        json!({"from": "cube.Out", "to": "refl_nz.Cube"}),
        json!({"from": "cube.Out", "to": "refl_px.Cube"}),
    ];
    for (i, axis) in axes.iter().enumerate() {
        nodes.push(
            json!({"id": format!("axis{i}"), "type": "SampleCubemap", "inputs": {"Dir": axis}}),
        );
        edges.push(json!({"from": "cube.Out", "to": format!("axis{i}.Cube")}));
    }
    let text = json!({
        "format": 1, "kind": "unlit", "name": "cubemaps",
        "properties": [{"name": "Cube", "reference": "_Cube", "type": "cubemap", "default": faces}],
        "nodes": nodes,
        "edges": edges
    })
    .to_string();
    let path = dir.join("cube.graph.json");
    std::fs::write(&path, &text).unwrap();
    let graph = penumbra_graph::parse(&text, &path, &penumbra_graph::FsFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let unit = |c: [u8; 3]| {
        [
            c[0] as f32 / 255.0,
            c[1] as f32 / 255.0,
            c[2] as f32 / 255.0,
        ]
    };
    let mut cases: Vec<(String, [f32; 3])> = (0..6)
        .map(|i| (format!("axis{i}"), unit(colours[i])))
        .collect();
    cases.push(("refl_nz".into(), unit(colours[5])));
    cases.push(("refl_px".into(), unit(colours[0])));
    cases.push(("sky0".into(), [0.25, 0.5, 2.0]));
    cases.push(("sky1".into(), [0.25, 0.5, 2.0]));
    for (node, want) in cases {
        let compiled = compile_preview_with(
            &graph,
            PreviewOptions {
                node: &node,
                port: None,
                keep_alpha: true,
            },
        )
        .unwrap_or_else(|e| panic!("{node}: {e}"));
        let rgba = render(&ctx, compiled, PreviewMesh::Quad, SIZE);
        for (px, py) in [(0, 0), (3, 4), (7, 7)] {
            let got = pixel(&rgba, SIZE, px, py);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-6),
                "{node} at ({px}, {py}): got {got:?}, want {want:?}"
            );
        }
    }

    // A scene material's faces, and faces of two sizes refused naming the file.
    let scene_graph = json!({
        "format": 1, "kind": "unlit", "name": "cube scene",
        "properties": [{"name": "Cube", "reference": "_Cube", "type": "cubemap"}],
        "nodes": [
            {"id": "cube", "type": "Property", "property": "_Cube"},
            {"id": "s", "type": "SampleCubemap", "inputs": {"Dir": [0.0, -1.0, 0.0]}}
        ],
        "edges": [{"from": "cube.Out", "to": "s.Cube"}],
        "outputs": {"Color": "s.Out"}
    });
    std::fs::write(dir.join("scene_cube.graph.json"), scene_graph.to_string()).unwrap();
    let scene = |faces: &[&str]| {
        let list = faces
            .iter()
            .map(|f| format!("\"{f}\""))
            .collect::<Vec<_>>()
            .join(", ");
        format!(
            r#"
[camera]
projection = "orthographic"
size = 0.5
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 8
height = 8

[materials.m]
graph = "scene_cube.graph.json"
properties = {{ _Cube = [{list}] }}

[[objects]]
name = "quad"
mesh = "quad"
material = "m"
"#
        )
    };
    let files = ["px.png", "nx.png", "py.png", "ny.png", "pz.png", "nz.png"];
    let rgba = render_scene_text(&ctx, &dir, &scene(&files));
    let got = pixel(&rgba, SIZE, 4, 4);
    assert_eq!([got[0], got[1], got[2]], [1.0, 1.0, 0.0], "-Y is yellow");
    let mut bad = files;
    bad[3] = "big.png";
    let text = scene(&bad);
    let parsed = penumbra_scene::Scene::parse(&text, Some(&dir.join("bad.scene.toml"))).unwrap();
    let Err(e) = penumbra_assets::prepare(parsed) else {
        panic!("faces of two sizes were accepted")
    };
    let e = e.to_string();
    assert!(
        e.contains("material `m`") && e.contains("big.png") && e.contains("same size"),
        "{e}"
    );
}
