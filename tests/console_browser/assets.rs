//! The console's routes over HTTP (no browser): declared in the OpenAPI
//! document with their media types, served without a token, with the CSP,
//! an ETag that revalidates to 304; and every API path the scripts call is
//! one the OpenAPI document describes.

use crate::common::{TestApp, TestDb, assert_declared, committed_openapi};

/// The console's routes and their media types (`src/api/console.rs`).
const ROUTES: [(&str, &str); 8] = [
    ("/console", "text/html"),
    ("/console/console.css", "text/css"),
    ("/console/api.js", "text/javascript"),
    ("/console/live.js", "text/javascript"),
    ("/console/map.js", "text/javascript"),
    ("/console/table.js", "text/javascript"),
    ("/console/panel.js", "text/javascript"),
    ("/console/app.js", "text/javascript"),
];

const SCRIPTS: [(&str, &str); 6] = [
    ("api.js", include_str!("../../console/api.js")),
    ("live.js", include_str!("../../console/live.js")),
    ("map.js", include_str!("../../console/map.js")),
    ("table.js", include_str!("../../console/table.js")),
    ("panel.js", include_str!("../../console/panel.js")),
    ("app.js", include_str!("../../console/app.js")),
];

pub async fn served_as_declared() {
    let db = TestDb::sqlite();
    let app = TestApp::spawn(&db).await;
    for (path, media) in ROUTES {
        let r = app.get(path).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
        let h = r.headers().clone();
        let ct = h["content-type"].to_str().unwrap();
        assert!(ct.starts_with(media), "{path}: {ct}");
        assert_declared("GET", path, 200, Some(ct));
        let csp = h["content-security-policy"].to_str().unwrap();
        assert!(csp.contains("script-src 'self'") && csp.contains("connect-src 'self'"));
        assert!(!csp.contains("unsafe-inline"));
        // No tile server configured: images from the service alone.
        assert!(csp.contains("img-src 'self' data:;"), "{csp}");
        let etag = h["etag"].to_str().unwrap().to_string();
        let again = app
            .get(path)
            .header("if-none-match", &etag)
            .send()
            .await
            .unwrap();
        assert_eq!(again.status(), 304, "{path}");
        assert_declared("GET", path, 304, None);
        assert_eq!(again.headers()["etag"].to_str().unwrap(), etag);
    }
    // The page loads only the assets above.
    let page = app
        .get("/console")
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    for piece in page.split("=\"/console/").skip(1) {
        let asset = format!("/console/{}", piece.split('"').next().unwrap());
        assert!(
            ROUTES.iter().any(|(p, _)| *p == asset),
            "{asset} is no route"
        );
    }
}

/// The API paths the scripts name: each string or template literal that
/// starts with `/v1/`, up to its query or end, with every `${…}` as `{}`.
fn called_paths() -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    for (file, text) in SCRIPTS {
        for (at, _) in text.match_indices("/v1/") {
            let quote = text[..at].chars().next_back();
            if !matches!(quote, Some('\'' | '`')) {
                continue;
            }
            out.push((file, literal_path(&text[at..], quote.unwrap())));
        }
    }
    out
}

/// The path at the start of `text` up to `quote` or `?`, `${…}` as `{}`.
fn literal_path(text: &str, quote: char) -> String {
    let mut path = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == quote || c == '?' {
            break;
        }
        if c == '$' && chars.peek() == Some(&'{') {
            let mut depth = 0;
            for d in chars.by_ref() {
                depth += match d {
                    '{' => 1,
                    '}' => -1,
                    _ => 0,
                };
                if depth == 0 {
                    break;
                }
            }
            path.push_str("{}");
        } else {
            path.push(c);
        }
    }
    path
}

/// Whether `called` (with `{}` placeholders) matches the OpenAPI template.
fn matches(template: &str, called: &str) -> bool {
    let (t, c): (Vec<&str>, Vec<&str>) =
        (template.split('/').collect(), called.split('/').collect());
    t.len() == c.len()
        && t.iter()
            .zip(&c)
            .all(|(t, c)| t == c || (t.starts_with('{') && *c == "{}"))
}

pub fn calls_only_declared_endpoints() {
    let doc = committed_openapi();
    let paths: Vec<&String> = doc["paths"].as_object().unwrap().keys().collect();
    let called = called_paths();
    // The whoami, status and release calls at least (a parser that finds
    // nothing must not pass).
    for needed in [
        "/v1/whoami",
        "/v1/status",
        "/v1/decisions/{}/release",
        "/v1/events",
    ] {
        assert!(
            called.iter().any(|(_, p)| p == needed),
            "{needed} not found in the scripts"
        );
    }
    for (file, path) in &called {
        assert!(
            paths.iter().any(|t| matches(t, path)),
            "{file} calls {path}, which the OpenAPI document does not describe"
        );
    }
}
