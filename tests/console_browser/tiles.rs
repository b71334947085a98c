//! The optional map tiles (`--console-tile-url`): drawn under the lines
//! when configured, the CSP admitting that origin and no other.

use crate::browser::Browser;
use crate::common::{TestApp, TestDb, load_sample_data};
use serde_json::{Value, json};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tornado_guard::access::Role;
use tornado_guard::config::ServiceConfig;

/// A 1×1 PNG (one opaque grey pixel).
const PNG: [u8; 67] = [
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x00, 0x00, 0x00, 0x00, 0x3a, 0x7e, 0x9b,
    0x55, 0x00, 0x00, 0x00, 0x0a, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xd8, 0x00, 0x00, 0x00,
    0xb2, 0x00, 0xb1, 0x55, 0x0a, 0xe8, 0x2a, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae,
    0x42, 0x60, 0x82,
];

/// A tile server on a free port answering every path with [`PNG`]; the
/// paths it was asked for.
async fn tile_server() -> (std::net::SocketAddr, Arc<Mutex<Vec<String>>>) {
    let asked = Arc::new(Mutex::new(Vec::new()));
    let log = asked.clone();
    let router = axum::Router::new().fallback(move |uri: axum::http::Uri| {
        log.lock().unwrap().push(uri.path().to_string());
        async { ([("content-type", "image/png")], &PNG[..]) }
    });
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, router).await.unwrap() });
    (addr, asked)
}

/// With a tile URL: the CSP's `img-src` adds its origin, the map's first
/// layer (under the vortices and lines) holds the tiles of the view, the
/// browser fetched them from the tile server, and an image from another
/// origin is refused by the CSP.
pub async fn tiles_under_the_lines(b: &Browser) {
    let (tile_addr, asked) = tile_server().await;
    let origin = format!("http://{tile_addr}");
    let config = ServiceConfig {
        console_tile_url: Some(format!("{origin}/{{z}}/{{x}}/{{y}}.png")),
        ..crate::live::config()
    };
    let db = TestDb::sqlite();
    let app = TestApp::spawn_with(&db, config, |r| r).await;
    load_sample_data(&app).await;
    let operator = app.token(Role::Operator).await;
    let r = app.get("/console").send().await.unwrap();
    let csp = r.headers()["content-security-policy"].to_str().unwrap();
    assert!(
        csp.contains(&format!("img-src 'self' data: {origin};")),
        "{csp}"
    );
    b.client.goto(&app.url("/console")).await.unwrap();
    crate::sign_in(b, &operator, "operator").await;
    let drawn = b
        .wait_for(
            "the tiles under the lines",
            "const svg = document.getElementById('map'); \
             return [svg.firstElementChild.getAttribute('class'), \
               [...svg.querySelectorAll('g.tiles image')].map((i) => new URL(i.getAttribute('href')).pathname)];",
            |v| v[0] == "tiles" && v[1].as_array().is_some_and(|a| !a.is_empty()),
        )
        .await;
    let hrefs: Vec<String> = serde_json::from_value(drawn[1].clone()).unwrap();
    let start = Instant::now();
    while !asked.lock().unwrap().iter().any(|p| hrefs.contains(p)) {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no tile fetched: {hrefs:?}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    b.js(
        "window.refused = null; \
         document.addEventListener('securitypolicyviolation', (e) => { window.refused = [e.effectiveDirective, e.blockedURI]; }); \
         const img = document.createElementNS('http://www.w3.org/2000/svg', 'image'); \
         img.setAttribute('href', 'http://127.0.0.2:9/x.png'); \
         document.querySelector('#map g.tiles').appendChild(img);",
        vec![],
    )
    .await;
    b.wait_for(
        "an image from another origin refused",
        "return window.refused;",
        |v| v == &json!(["img-src", "http://127.0.0.2:9/x.png"]),
    )
    .await;
}

/// Without a tile URL the map has no tile layer.
pub async fn no_tiles(b: &Browser) {
    let v: Value = b
        .js(
            "return document.querySelector('#map g.tiles') === null;",
            vec![],
        )
        .await;
    assert_eq!(v, true, "a tile layer without a tile URL");
}
