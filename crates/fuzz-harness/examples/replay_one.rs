//! Replays one fuzz input through its target's function on the stable toolchain, in the dev
//! profile (overflow checks on, so a wrap-around that a release fuzz build turns into a
//! segfault panics here with its line):
//! `cargo run -p penumbra-fuzz-harness --example replay_one -- TARGET FILE`.

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [target, file] = args.as_slice() else {
        eprintln!(
            "usage: replay_one TARGET FILE (targets: {})",
            target_names()
        );
        return std::process::ExitCode::FAILURE;
    };
    let Some((_, run)) = penumbra_fuzz_harness::TARGETS
        .iter()
        .find(|(name, _)| name == target)
    else {
        eprintln!(
            "no fuzz target `{target}`; the targets are {}",
            target_names()
        );
        return std::process::ExitCode::FAILURE;
    };
    match std::fs::read(file) {
        Ok(data) => {
            run(&data);
            println!("{file}: no finding");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{file}: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn target_names() -> String {
    penumbra_fuzz_harness::TARGETS
        .iter()
        .map(|(name, _)| *name)
        .collect::<Vec<_>>()
        .join(", ")
}
