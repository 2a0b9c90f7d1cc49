//! The offline page of a frame capture: one self-contained HTML file (no network, no external
//! scripts) with the events embedded, browsed as a tree like Unity's Frame Debugger window.

/// The page for a capture whose `events.json` text is `events_json`.
pub fn page(events_json: &str) -> String {
    // `</` inside the embedded JSON would end the script element early.
    let embedded = events_json.replace("</", "<\\/");
    PAGE.replace("__EVENTS__", &embedded)
}

/// The page template; `__EVENTS__` is replaced by the capture's JSON.
const PAGE: &str = include_str!("capture_page.html");
