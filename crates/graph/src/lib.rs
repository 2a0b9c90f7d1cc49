//! scratch
#[cfg(test)]
mod scratch {
    use penumbra_shader::*;
    fn try_compile(src: &str, key: VariantKey) {
        let mut a = ShaderAsset::builtin("lit").unwrap();
        a.passes.truncate(1);
        a.passes[0].source = src.to_string();
        a.passes[0].source_path = None;
        let mut c = ShaderCompiler::new().unwrap();
        match c.compile(&a, &a.passes[0], &key, &[]) {
            Ok(v) => println!(
                "OK {}",
                v.module
                    .functions
                    .iter()
                    .map(|(_, f)| f.name.clone().unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            Err(e) => println!("ERR {e}"),
        }
    }
    #[test]
    fn experiments() {
        let src = "#import penumbra::globals\n#import penumbra::lighting\n#import penumbra::transforms\n#import penumbra::shadows\n@vertex fn vertex(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> { return transforms::object_to_clip(p) * globals::frame.time.x; }\nfn f() -> f32 {\n#ifdef FOO\n    let a = 1.0;\n#else\n    let a = 2.0;\n#endif\n    return a;\n}\n@fragment fn fragment() -> @location(0) vec4<f32> { var d: lighting::InputData; d.position_ws = globals::object.params.xyz; var s = lighting::default_surface_data(); let l = lighting::get_main_light_at(shadows::transform_world_to_shadow_coord(d.position_ws), d.position_ws); return lighting::fragment_blinn_phong(d, s) * f() + vec4(l.color, 1.0); }\n";
        try_compile(src, VariantKey::default());
        try_compile(src, VariantKey::new(["_MAIN_LIGHT_SHADOWS"]));
        // fragment with no outputs + discard
        try_compile("#import penumbra::transforms\n@vertex fn vertex(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> { return transforms::object_to_clip(p); }\n@fragment fn fragment(@builtin(position) p: vec4<f32>) { if p.x < 0.5 { discard; } }\n", VariantKey::default());
    }
}
