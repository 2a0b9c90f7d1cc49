//! `penumbra edit [PATH]`: the shader-graph editor in the browser (crates/editor serves it).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

/// Arguments of `penumbra edit`.
#[derive(Args)]
pub struct EditArgs {
    /// A project folder (its graphs, sub graphs, textures, scenes) or one graph file (its
    /// folder becomes the project and the graph opens). Default: the current folder.
    path: Option<PathBuf>,
    /// The port on 127.0.0.1 (default: a free one).
    #[arg(long, default_value_t = 0)]
    port: u16,
    /// Open the address in the machine's browser.
    #[arg(long)]
    open: bool,
}

/// Runs the editor until Ctrl+C.
pub fn run(args: EditArgs) -> Result<()> {
    let config = penumbra_editor::Config {
        path: args.path.unwrap_or_else(|| PathBuf::from(".")),
        port: args.port,
        page: penumbra_editor::default_page_dir(),
        token: None,
    };
    let runtime = tokio::runtime::Runtime::new().context("starting the server's runtime")?;
    runtime.block_on(async {
        let server = penumbra_editor::Server::bind(&config).await?;
        let url = server.url();
        println!("penumbra edit: open {url}");
        println!("project: {}", server.state.project.root.display());
        println!("press Ctrl+C to stop");
        if args.open {
            open_browser(&url);
        }
        let stop = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        tokio::select! {
            result = server.run(std::future::pending()) => result.context("serving")?,
            _ = stop => println!("stopped"),
        }
        Ok(())
    })
}

/// Starts the desktop's browser, if the machine has one; otherwise says so.
fn open_browser(url: &str) {
    let openers: &[&str] = if cfg!(target_os = "macos") {
        &["open"]
    } else if cfg!(windows) {
        &["explorer"]
    } else {
        &["xdg-open", "sensible-browser", "chromium", "firefox"]
    };
    for opener in openers {
        if std::process::Command::new(opener)
            .arg(url)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .is_ok()
        {
            return;
        }
    }
    eprintln!("no browser found to open; open the address above yourself");
}
