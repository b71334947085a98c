//! The operator console (issue 18): a page and its scripts and style sheet,
//! embedded in the binary with `include_str!` and served without a token —
//! they hold no data. Every data request the page makes goes to the API with
//! the signed-in `Authorization: Bearer …` token, so the console adds no
//! access of its own ([`docs/console.md`](../../docs/console.md)).
//!
//! Each asset carries a strong ETag (the first 16 bytes of the SHA-256 of
//! its content, hex), `Cache-Control: no-cache` (the browser revalidates and
//! gets a 304 while the content is unchanged) and a strict
//! Content-Security-Policy: scripts and styles only from this origin, no
//! inline script, data requests only to this origin (`connect-src 'self'`),
//! images from this origin and, when `--console-tile-url` is set, from the
//! tile server's origin alone; the page then names the template in a
//! `<meta name="tg-tile-url">` element.

use crate::api::state::AppState;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};
use std::borrow::Cow;
use std::sync::LazyLock;

/// The console's Content-Security-Policy (sent with every asset), with
/// images also from `tile_origin` when a tile server is configured.
pub fn content_security_policy(tile_origin: Option<&str>) -> String {
    let tiles = tile_origin.map(|o| format!(" {o}")).unwrap_or_default();
    format!(
        "default-src 'none'; script-src 'self'; style-src 'self'; \
         img-src 'self' data:{tiles}; connect-src 'self'; base-uri 'none'; \
         form-action 'none'; frame-ancestors 'none'"
    )
}

/// One embedded file and its media type.
struct Asset {
    body: &'static str,
    content_type: &'static str,
}

/// The strong ETag of `body`.
fn etag_of(body: &str) -> String {
    let digest = Sha256::digest(body.as_bytes());
    format!("\"{}\"", hex::encode(&digest[..16]))
}

/// The configured tile server: its URL template and its origin.
struct Tiles {
    template: String,
    origin: String,
}

impl Tiles {
    /// From the configuration (validated at start-up: an invalid template
    /// is no tile server).
    fn of(state: &AppState) -> Option<Tiles> {
        let template = state.config.console_tile_url.clone()?;
        let origin = state.config.console_tile_origin().ok().flatten()?;
        Some(Tiles { template, origin })
    }

    /// The page with the template in a `<meta>` element (HTML-escaped).
    fn page(&self, page: &str) -> String {
        let escaped = self
            .template
            .replace('&', "&amp;")
            .replace('"', "&quot;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        let meta = format!("<meta name=\"tg-tile-url\" content=\"{escaped}\">\n");
        page.replacen("<title>", &format!("{meta}<title>"), 1)
    }
}

const HTML: &str = "text/html; charset=utf-8";
const JS: &str = "text/javascript; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";

/// The embedded files, by the name under `console/`.
static ASSETS: LazyLock<Vec<(&'static str, Asset)>> = LazyLock::new(|| {
    let files = [
        ("index.html", include_str!("../../console/index.html"), HTML),
        (
            "console.css",
            include_str!("../../console/console.css"),
            CSS,
        ),
        ("api.js", include_str!("../../console/api.js"), JS),
        ("live.js", include_str!("../../console/live.js"), JS),
        ("map.js", include_str!("../../console/map.js"), JS),
        ("table.js", include_str!("../../console/table.js"), JS),
        ("panel.js", include_str!("../../console/panel.js"), JS),
        ("app.js", include_str!("../../console/app.js"), JS),
    ];
    files
        .into_iter()
        .map(|(name, body, content_type)| (name, Asset { body, content_type }))
        .collect()
});

/// The response for the asset `name` (the page with `tiles` named in it):
/// 304 when `If-None-Match` names its ETag, else 200 with the content.
fn serve(name: &str, headers: &HeaderMap, tiles: Option<&Tiles>) -> Response {
    let (_, asset) = ASSETS
        .iter()
        .find(|(n, _)| *n == name)
        .expect("every console route names an embedded asset");
    let body: Cow<'static, str> = match tiles {
        Some(t) if name == "index.html" => Cow::Owned(t.page(asset.body)),
        _ => Cow::Borrowed(asset.body),
    };
    let etag = &etag_of(&body);
    let unchanged = headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|tag| {
            let tag = tag.trim();
            tag == "*" || tag == etag || tag.strip_prefix("W/") == Some(etag)
        });
    let mut response = if unchanged {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        body.into_response()
    };
    let h = response.headers_mut();
    if !unchanged {
        h.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static(asset.content_type),
        );
    }
    h.insert(
        header::ETAG,
        HeaderValue::from_str(etag).expect("a hex ETag is a header value"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    let csp = content_security_policy(tiles.map(|t| t.origin.as_str()));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_str(&csp).expect("an origin is a header value"),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    response
}

/// The console page (no token needed: it holds no data; sign in on the page).
#[utoipa::path(get, path = "/console", tag = "console", operation_id = "console_page",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "The page", body = String, content_type = "text/html"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn page(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("index.html", &headers, Tiles::of(&state).as_ref())
}

/// The console's style sheet.
#[utoipa::path(get, path = "/console/console.css", tag = "console", operation_id = "console_css",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "The style sheet", body = String, content_type = "text/css"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn style(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("console.css", &headers, Tiles::of(&state).as_ref())
}

/// The console's API client: every request with the session's bearer token.
#[utoipa::path(get, path = "/console/api.js", tag = "console", operation_id = "console_api_js",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "An ES module", body = String, content_type = "text/javascript"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn api_js(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("api.js", &headers, Tiles::of(&state).as_ref())
}

/// The console's live updates: the event stream when the service has one,
/// else polling.
#[utoipa::path(get, path = "/console/live.js", tag = "console", operation_id = "console_live_js",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "An ES module", body = String, content_type = "text/javascript"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn live_js(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("live.js", &headers, Tiles::of(&state).as_ref())
}

/// The console's map: line GeoJSON, vortices and corridors drawn as SVG.
#[utoipa::path(get, path = "/console/map.js", tag = "console", operation_id = "console_map_js",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "An ES module", body = String, content_type = "text/javascript"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn map_js(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("map.js", &headers, Tiles::of(&state).as_ref())
}

/// The console's section table.
#[utoipa::path(get, path = "/console/table.js", tag = "console", operation_id = "console_table_js",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "An ES module", body = String, content_type = "text/javascript"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn table_js(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("table.js", &headers, Tiles::of(&state).as_ref())
}

/// The console's section panel: decision, reasons, history, release, replay.
#[utoipa::path(get, path = "/console/panel.js", tag = "console", operation_id = "console_panel_js",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "An ES module", body = String, content_type = "text/javascript"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn panel_js(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("panel.js", &headers, Tiles::of(&state).as_ref())
}

/// The console's entry module: sign-in, refresh, wiring.
#[utoipa::path(get, path = "/console/app.js", tag = "console", operation_id = "console_app_js",
    params(("If-None-Match" = Option<String>, Header, nullable = false, description = "An ETag of an earlier answer")),
    responses(
        (status = 200, description = "An ES module", body = String, content_type = "text/javascript"),
        (status = 304, description = "Unchanged since the ETag given"),
    ))]
pub async fn app_js(State(state): State<AppState>, headers: HeaderMap) -> Response {
    serve("app.js", &headers, Tiles::of(&state).as_ref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asset_answers_and_revalidates() {
        for (name, asset) in ASSETS.iter() {
            let first = serve(name, &HeaderMap::new(), None);
            assert_eq!(first.status(), StatusCode::OK, "{name}");
            assert_eq!(first.headers()[header::CONTENT_TYPE], asset.content_type);
            let etag = etag_of(asset.body);
            assert_eq!(first.headers()[header::ETAG], etag.as_str());
            let mut again = HeaderMap::new();
            again.insert(header::IF_NONE_MATCH, HeaderValue::from_str(&etag).unwrap());
            assert_eq!(serve(name, &again, None).status(), StatusCode::NOT_MODIFIED);
            let mut other = HeaderMap::new();
            other.insert(header::IF_NONE_MATCH, HeaderValue::from_static("\"x\""));
            assert_eq!(serve(name, &other, None).status(), StatusCode::OK);
        }
    }

    #[test]
    fn a_tile_server_is_named_in_the_page_and_admitted_by_the_csp_alone() {
        let tiles = Tiles {
            template: "https://t.example/{z}/{x}/{y}.png?a=1&b=\"2\"".into(),
            origin: "https://t.example".into(),
        };
        let page = tiles.page(include_str!("../../console/index.html"));
        assert!(page.contains(
            "<meta name=\"tg-tile-url\" content=\"https://t.example/{z}/{x}/{y}.png?a=1&amp;b=&quot;2&quot;\">"
        ));
        let with = content_security_policy(Some("https://t.example"));
        assert!(
            with.contains("img-src 'self' data: https://t.example;"),
            "{with}"
        );
        let without = content_security_policy(None);
        assert!(without.contains("img-src 'self' data:;"), "{without}");
        assert_eq!(with.replace(" https://t.example", ""), without);
    }

    #[test]
    fn the_page_loads_no_inline_script() {
        // The CSP forbids inline script; the page must not need any.
        let page = include_str!("../../console/index.html");
        for tag in page.split("<script").skip(1) {
            assert!(tag.contains("src=\"/console/"), "inline script: {tag}");
        }
        for (at, _) in page.match_indices(" on") {
            let attribute: String = page[at + 3..]
                .chars()
                .take_while(|c| c.is_ascii_alphabetic())
                .collect();
            let rest = &page[at + 3 + attribute.len()..];
            assert!(
                attribute.is_empty() || !rest.starts_with('='),
                "inline event handler attribute on{attribute}"
            );
        }
    }
}
