//! Request checks run before every handler: `Host` and `Origin` must be this server's loopback
//! address (refusing DNS rebinding and cross-site requests), the per-launch token must be
//! present (query `token=`, header `x-penumbra-token` or the cookie the first page load sets),
//! and a declared body must fit the size limit.

use std::sync::Arc;

use axum::extract::{Request, State as AxumState};
use axum::http::{header, HeaderMap, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::{ApiError, State, BODY_LIMIT};

/// The cookie holding the token.
pub const COOKIE: &str = "penumbra_token";

/// The hosts a request may name: this server's port on the loopback address.
fn allowed_hosts(port: u16) -> [String; 3] {
    [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
    ]
}

/// The token a request carries, if any.
pub fn request_token(headers: &HeaderMap, query: Option<&str>) -> Option<String> {
    if let Some(q) = query {
        for pair in q.split('&') {
            if let Some(t) = pair.strip_prefix("token=") {
                return Some(t.to_string());
            }
        }
    }
    if let Some(t) = headers
        .get("x-penumbra-token")
        .and_then(|v| v.to_str().ok())
    {
        return Some(t.to_string());
    }
    for cookies in headers.get_all(header::COOKIE) {
        let Ok(cookies) = cookies.to_str() else {
            continue;
        };
        for c in cookies.split(';') {
            if let Some(t) = c.trim().strip_prefix(&format!("{COOKIE}=")) {
                return Some(t.to_string());
            }
        }
    }
    None
}

/// Compares without stopping at the first difference (no timing hint about the token).
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

/// The middleware.
pub async fn guard(
    AxumState(state): AxumState<Arc<State>>,
    request: Request,
    next: Next,
) -> Response {
    let headers = request.headers();
    let hosts = allowed_hosts(state.port);
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if !hosts.iter().any(|h| h == host) {
        return ApiError::forbidden(format!(
            "Host `{host}` is refused: the editor answers only to http://127.0.0.1:{} (this protects against DNS rebinding); open the address `penumbra edit` printed",
            state.port
        ))
        .into_response();
    }
    if let Some(origin) = headers.get(header::ORIGIN) {
        let origin = origin.to_str().unwrap_or("");
        if !hosts.iter().any(|h| origin == format!("http://{h}")) {
            return ApiError::forbidden(format!(
                "Origin `{origin}` is refused: only the editor's own page (http://127.0.0.1:{}) may call its API",
                state.port
            ))
            .into_response();
        }
    }
    let query = request.uri().query().map(str::to_string);
    let token = request_token(headers, query.as_deref());
    match token {
        Some(t) if same(&t, &state.token) => {}
        Some(_) => {
            return ApiError::new(
                StatusCode::UNAUTHORIZED,
                "the token is wrong: open the address (with its token) that this launch of `penumbra edit` printed",
            )
            .into_response()
        }
        None => {
            return ApiError::new(
                StatusCode::UNAUTHORIZED,
                "no token: open the address (with its token) that `penumbra edit` printed",
            )
            .into_response()
        }
    }
    if let Some(len) = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<usize>().ok())
    {
        if len > BODY_LIMIT {
            return ApiError::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                format!("the request body is {len} bytes; the limit is {BODY_LIMIT} bytes"),
            )
            .into_response();
        }
    }
    let set_cookie = query.as_deref().is_some_and(|q| q.contains("token="));
    let mut response = next.run(request).await;
    if set_cookie {
        // The page's later requests (and its WebSocket) carry the token as a cookie that no
        // other site's page can send or read.
        if let Ok(v) = format!(
            "{COOKIE}={}; Path=/; HttpOnly; SameSite=Strict",
            state.token
        )
        .parse()
        {
            response.headers_mut().insert(header::SET_COOKIE, v);
        }
    }
    response
}
