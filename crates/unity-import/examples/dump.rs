fn main() {
    let args: Vec<String> = std::env::args().collect();
    let options = penumbra_unity_import::ImportOptions {
        out: Some(args[2].clone().into()),
        ..Default::default()
    };
    match penumbra_unity_import::import(args[1].as_ref(), &options) {
        Ok(i) => {
            penumbra_unity_import::write_files(&i.files, true).unwrap();
            println!("{}", i.report.text());
        }
        Err(e) => println!("ERR {e}"),
    }
}
