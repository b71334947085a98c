//! The request schemas of the committed OpenAPI document say what the
//! server enforces, neither more nor less (issue 13, "Contract"; the same
//! classes schemathesis `--checks all` finds, `.ci/schemathesis`):
//!
//! - every `pattern` of the document is one of the grammars of
//!   `tornado_guard::ids`, and each agrees with the function the server
//!   checks (`valid_id`, `valid_label`, not blank) on the same strings;
//! - every declared bound is the server's: a value just outside any
//!   `minimum`, `maximum` or `exclusiveMinimum` of a request body field is
//!   refused with 422 at that field's pointer (walking a valid body of each
//!   endpoint, so a new field or bound is covered without a new line here);
//! - a numeric field without a declared bound takes a huge value (1e300)
//!   with no error at its pointer other than a rule relating it to another
//!   field (the server enforces no bound the schema omits);
//! - an integer field takes the integral JSON number `4.0` (JSON Schema's
//!   `integer` admits it).

mod common;

use common::{TestApp, TestDb, committed_openapi};
use regex::Regex;
use serde_json::{Value, json};
use tornado_guard::access::Role;
use tornado_guard::ids::{ID_PATTERN, LABEL_PATTERN, NON_BLANK_PATTERN, valid_id, valid_label};

fn collect_patterns(value: &Value, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                match (k.as_str(), v) {
                    ("pattern", Value::String(p)) => out.push(p.clone()),
                    _ => collect_patterns(v, out),
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|v| collect_patterns(v, out)),
        _ => {}
    }
}

/// Strings at and around each grammar's edges.
fn samples() -> Vec<String> {
    let mut s: Vec<String> = [
        "",
        " ",
        "a",
        "A-1",
        "coastal",
        "CL-05",
        "a.b_c-d",
        ".",
        "..",
        ".x",
        "-x",
        "_x",
        "a b",
        "a/b",
        "é",
        "R\u{0}",
        "R\n1",
        "\u{1b}[31m",
        "R\u{7f}",
        "R\u{85}",
        "\u{a0}",
        "\u{3000}x",
        "\u{feff}",
        "\u{2028}",
        "\t",
        "x\t",
        " x ",
        "Ümlaut-Radar",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for n in [63, 64, 65, 127, 128, 129] {
        s.push("x".repeat(n));
        s.push("é".repeat(n));
    }
    s
}

/// Each pattern of the document is a stated grammar and matches exactly
/// what the server's check admits (with the `maxLength` 128 of labels).
#[test]
fn patterns_are_the_servers_grammars() {
    let mut patterns = Vec::new();
    collect_patterns(&committed_openapi(), &mut patterns);
    assert!(patterns.len() >= 8, "{patterns:?}");
    // Hex SHA-256 hashes and Ed25519 signatures are output-only grammars.
    let grammars = [
        ID_PATTERN,
        LABEL_PATTERN,
        NON_BLANK_PATTERN,
        "^[0-9a-f]{64}$",
        "^[0-9a-f]{128}$",
    ];
    for p in &patterns {
        assert!(grammars.contains(&p.as_str()), "an unstated pattern {p}");
    }
    let id = Regex::new(ID_PATTERN).unwrap();
    let label = Regex::new(LABEL_PATTERN).unwrap();
    let non_blank = Regex::new(NON_BLANK_PATTERN).unwrap();
    for s in samples() {
        assert_eq!(id.is_match(&s), valid_id(&s), "id {s:?}");
        let label_ok = label.is_match(&s) && s.chars().count() <= 128;
        assert_eq!(label_ok, valid_label(&s), "label {s:?}");
        assert_eq!(
            non_blank.is_match(&s),
            !s.trim().is_empty(),
            "not blank {s:?}"
        );
    }
}

/// Each endpoint with a body: method, path, a valid body.
fn endpoints() -> Vec<(&'static str, &'static str, Value)> {
    let parse = |text: &str| -> Value { serde_json::from_str(text).unwrap() };
    let vehicle = parse(include_str!("../data/rolling-stock/commuter-lead-car.json"));
    let encounter = parse(include_str!("../data/encounters/table2.json"));
    let coefficients = parse(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ));
    let mut track = parse(include_str!("../data/tracks/crossing-bridge.json"));
    track["observed_at"] = json!(
        time::OffsetDateTime::now_utc()
            .replace_nanosecond(0)
            .unwrap()
            .format(&time::format_description::well_known::Rfc3339)
            .unwrap()
    );
    track.as_object_mut().unwrap().remove("path");
    vec![
        (
            "PUT",
            "/v1/rolling-stock/commuter-lead-car",
            vehicle.clone(),
        ),
        (
            "PUT",
            "/v1/lines/coastal",
            parse(include_str!("../data/lines/coastal-line.json")),
        ),
        ("POST", "/v1/vortex-tracks", track),
        (
            "POST",
            "/v1/physics/loads",
            json!({"encounter": encounter, "coefficients": coefficients, "dt_s": 0.05}),
        ),
        (
            "POST",
            "/v1/physics/rtri",
            json!({"vehicle": vehicle, "wind_speed_ms": 30.0, "train_speed_kmh": 120.0}),
        ),
        (
            "POST",
            "/v1/physics/rtri/curve",
            json!({"vehicle": vehicle}),
        ),
        // After the line above is stored (the run names it).
        (
            "POST",
            "/v1/risk/runs",
            json!({"line_id": "coastal", "region": {"state": "OK", "area_km2": 181037.0},
                   "from_year": 1950, "to_year": 2018, "tornadoes": 1000, "seed": 1,
                   "traffic": {"trains_per_hour": 4.0, "train_length_m": 200.0},
                   "translation_speed_ms": 15.0,
                   "radar": {"detection_probability": 0.83, "position_error_m": 500.0,
                             "lead_time_s": 600.0, "reaction_s": 120.0}}),
        ),
    ]
}

fn request_schema<'a>(api: &'a Value, method: &str, path: &str) -> &'a Value {
    let (_, ops) = api["paths"]
        .as_object()
        .unwrap()
        .iter()
        .find(|(t, ops)| {
            let (t, p): (Vec<_>, Vec<_>) = (t.split('/').collect(), path.split('/').collect());
            ops.get(method.to_ascii_lowercase()).is_some()
                && t.len() == p.len()
                && t.iter().zip(&p).all(|(a, b)| a == b || a.starts_with('{'))
        })
        .unwrap_or_else(|| panic!("{method} {path} is not in the OpenAPI document"));
    &ops[method.to_ascii_lowercase()]["requestBody"]["content"]["application/json"]["schema"]
}

/// Follow `$ref`s and take the non-null branch of an `Option`'s `oneOf`.
fn resolve<'a>(api: &'a Value, schema: &'a Value) -> &'a Value {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.trim_start_matches("#/components/schemas/");
        return resolve(api, &api["components"]["schemas"][name]);
    }
    if let Some(branches) = schema.get("oneOf").and_then(Value::as_array)
        && branches.iter().any(|b| b["type"] == "null")
        && let Some(b) = branches.iter().find(|b| b["type"] != "null")
    {
        return resolve(api, b);
    }
    schema
}

/// Each numeric leaf of `value` with its pointer and schema (the first
/// element of each array).
fn numeric_leaves<'a>(
    api: &'a Value,
    schema: &'a Value,
    value: &Value,
    at: &str,
    out: &mut Vec<(String, &'a Value, Value)>,
) {
    let schema = resolve(api, schema);
    match value {
        Value::Object(map) => {
            for (key, v) in map {
                let field = schema["properties"]
                    .get(key)
                    .or_else(|| schema.get("additionalProperties").filter(|s| s.is_object()));
                if let Some(s) = field {
                    numeric_leaves(api, s, v, &format!("{at}/{key}"), out);
                }
            }
        }
        Value::Array(items) => {
            if let Some(first) = items.first() {
                let item = schema["prefixItems"]
                    .get(0)
                    .or_else(|| schema.get("items").filter(|s| s.is_object()));
                if let Some(s) = item {
                    numeric_leaves(api, s, first, &format!("{at}/0"), out);
                }
            }
        }
        Value::Number(n) => out.push((at.to_string(), schema, Value::Number(n.clone()))),
        _ => {}
    }
}

/// Values just outside the declared bounds of a numeric schema.
fn outside(schema: &Value) -> Vec<f64> {
    let num = |k: &str| schema.get(k).and_then(Value::as_f64);
    let margin = |b: f64| b.abs().max(1.0) * 1e-3;
    let mut out = Vec::new();
    if let Some(min) = num("minimum") {
        out.push(min - margin(min));
    }
    if let Some(min) = num("exclusiveMinimum") {
        out.push(min);
    }
    if let Some(max) = num("maximum") {
        out.push(max + margin(max));
    }
    out
}

fn declares_bounds(schema: &Value) -> bool {
    ["minimum", "maximum", "exclusiveMinimum", "oneOf", "enum"]
        .iter()
        .any(|k| schema.get(*k).is_some())
}

/// Rules that relate a field to another (the value set alone cannot
/// satisfy them): a huge value may break these and only these.
const CROSS_FIELD: [&str; 9] = [
    "must be 0 at ",
    "the table must ",
    "angles must be strictly increasing",
    "two wheelsets must weigh less than",
    "must be shorter than",
    "must be greater than km_start",
    "the km range",
    "exceeds v_max_ms",
    "must be >= 0 and below 2b",
];

async fn errors_of(
    app: &TestApp,
    token: &str,
    method: &str,
    path: &str,
    body: &Value,
) -> Vec<(String, String)> {
    let mut request = match method {
        "PUT" => app.client.put(app.url(path)),
        _ => app.client.post(app.url(path)),
    };
    if method == "PUT" {
        // A change of a stored document names its version (else 428).
        let current = app
            .client
            .get(app.url(path))
            .bearer_auth(token)
            .send()
            .await
            .unwrap();
        if let Some(etag) = current.headers().get("etag") {
            request = request.header("if-match", etag.clone());
        }
    }
    let r = request.bearer_auth(token).json(body).send().await.unwrap();
    if r.status().is_success() {
        return Vec::new();
    }
    let status = r.status();
    let problem: Value = r.json().await.unwrap();
    assert_eq!(status, 422, "{method} {path}: {problem}");
    problem["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["pointer"].as_str().unwrap().into(),
                e["detail"].as_str().unwrap().into(),
            )
        })
        .collect()
}

on_both_backends!(bounds_of_the_schema_are_the_servers);

async fn bounds_of_the_schema_are_the_servers(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let api = committed_openapi();
    // The rolling stock the sample line names.
    let shinkansen: Value =
        serde_json::from_str(include_str!("../data/rolling-stock/shinkansen-car.json")).unwrap();
    let r = app
        .client
        .put(app.url("/v1/rolling-stock/shinkansen-car"))
        .bearer_auth(&admin)
        .json(&shinkansen)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let (mut bounded, mut unbounded) = (0, 0);
    for (method, path, body) in endpoints() {
        let token = if path == "/v1/vortex-tracks" {
            &dispatcher
        } else {
            &admin
        };
        let mut leaves = Vec::new();
        numeric_leaves(
            &api,
            request_schema(&api, method, path),
            &body,
            "",
            &mut leaves,
        );
        for (pointer, schema, _) in leaves {
            let edit = |v: Value| {
                let mut b = body.clone();
                *b.pointer_mut(&pointer).unwrap() = v;
                b
            };
            if declares_bounds(schema) {
                for v in outside(schema) {
                    let errors = errors_of(&app, token, method, path, &edit(json!(v))).await;
                    assert!(
                        errors.iter().any(|(p, _)| *p == pointer),
                        "{method} {path}: {pointer} = {v} is outside the schema, and accepted: {errors:?}"
                    );
                    bounded += 1;
                }
            } else if schema["type"] == "integer" || schema["format"] == "int32" {
                let errors = errors_of(&app, token, method, path, &edit(json!(4.0))).await;
                assert!(
                    errors.iter().all(|(p, _)| *p != pointer),
                    "{method} {path}: {pointer} = 4.0: {errors:?}"
                );
            } else {
                let errors = errors_of(&app, token, method, path, &edit(json!(1e300))).await;
                let refused: Vec<_> = errors
                    .iter()
                    .filter(|(p, d)| *p == pointer && !CROSS_FIELD.iter().any(|c| d.starts_with(c)))
                    .collect();
                assert!(
                    refused.is_empty(),
                    "{method} {path}: {pointer} declares no bound, yet 1e300 is refused: {refused:?}"
                );
                unbounded += 1;
            }
        }
    }
    // The rolling stock alone has 27 bounded fields, most with two bounds.
    assert!(
        bounded > 100 && unbounded > 10,
        "{bounded} bounded, {unbounded} unbounded cases"
    );
}
