//! File-changed events: the project folder is watched (notify), and a change to a graph, sub
//! graph, custom-function file, texture or glTF model is pushed to the page, which reloads the
//! graph (or, for textures and models, its previews).

use std::path::Path;
use std::sync::Arc;

use notify::{RecursiveMode, Watcher};

use crate::{Event, State};

fn interesting(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.starts_with('.') {
        // The editor's own temporary files while saving.
        return false;
    }
    [".json", ".wgsl"].iter().any(|e| name.ends_with(e)) || is_asset(path)
}

/// A texture, or a glTF model and its buffers: images drawn from it are stale when it changes.
fn is_asset(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    [".png", ".exr", ".jpg", ".gltf", ".glb", ".bin"]
        .iter()
        .any(|e| name.ends_with(e))
}

/// Starts watching the project; events go to `state.events`. A watcher that cannot start is
/// logged, and the editor works without file-changed events.
pub fn start(state: Arc<State>) {
    let handler_state = state.clone();
    let watcher = notify::recommended_watcher(move |res: notify::Result<notify::Event>| {
        let Ok(event) = res else {
            return;
        };
        if event.kind.is_access() {
            return;
        }
        for path in event.paths {
            if !interesting(&path) || !handler_state.project.contains(&path) {
                continue;
            }
            if is_asset(&path) {
                handler_state.previews.textures_changed();
            }
            let version = std::fs::read(&path)
                .ok()
                .map(|b| crate::project::version_of(&b));
            let _ = handler_state.events.send(Event::FileChanged {
                path: handler_state.project.relative(&path),
                version,
            });
        }
    });
    match watcher {
        Ok(mut w) => match w.watch(&state.project.root, RecursiveMode::Recursive) {
            // The watcher lives as long as the process.
            Ok(()) => std::mem::forget(w),
            Err(e) => tracing::warn!("not watching {}: {e}", state.project.root.display()),
        },
        Err(e) => tracing::warn!("no file watcher: {e}"),
    }
}
