//! The shape of every request body, over HTTP on both backends, with cases
//! generated from a valid body of each endpoint and the committed OpenAPI
//! document (so a new field or a new object is covered without a new line
//! here):
//!
//! - each required field (the schema's `required`) removed: 422 with exactly
//!   that field's pointer;
//! - each object (the body itself, nested structs, maps) sent as an array of
//!   its values — what serde's derive would read into the fields by
//!   declaration order: 422 with exactly that object's pointer;
//! - no pointer contains `?`.

mod common;

use common::{TestApp, TestDb, committed_openapi};
use serde_json::{Value, json};
use tornado_guard::access::Role;

/// Each endpoint with a body: method, path, a valid body.
fn endpoints() -> Vec<(&'static str, &'static str, Value)> {
    let parse = |text: &str| -> Value { serde_json::from_str(text).unwrap() };
    let vehicle = parse(include_str!("../data/rolling-stock/commuter-lead-car.json"));
    let encounter = parse(include_str!("../data/encounters/table2.json"));
    let coefficients = parse(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ));
    vec![
        (
            "PUT",
            "/v1/lines/coastal",
            parse(include_str!("../data/lines/coastal-line.json")),
        ),
        (
            "PUT",
            "/v1/rolling-stock/commuter-lead-car",
            vehicle.clone(),
        ),
        (
            "POST",
            "/v1/vortex-tracks",
            parse(include_str!("../data/tracks/crossing-bridge.json")),
        ),
        (
            "POST",
            "/v1/decisions/6f1c2f4e-8a53-4c1e-9d55-2f3b0c7a9e10/release",
            json!({"reason": "inspected"}),
        ),
        (
            "POST",
            "/v1/tokens",
            json!({"name": "ops desk", "role": "auditor"}),
        ),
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
        (
            "POST",
            "/v1/physics/encounters",
            json!({"vehicle": vehicle, "encounter": encounter, "coefficients": coefficients}),
        ),
    ]
}

/// The schema of a request body in the OpenAPI document.
fn request_schema<'a>(api: &'a Value, method: &str, path: &str) -> &'a Value {
    let template = api["paths"]
        .as_object()
        .unwrap()
        .iter()
        .find(|(t, ops)| {
            ops.get(method.to_ascii_lowercase()).is_some() && matches_template(t, path)
        })
        .map(|(_, ops)| &ops[method.to_ascii_lowercase()])
        .unwrap_or_else(|| panic!("{method} {path} is not in the OpenAPI document"));
    &template["requestBody"]["content"]["application/json"]["schema"]
}

fn matches_template(template: &str, path: &str) -> bool {
    let (t, p): (Vec<_>, Vec<_>) = (template.split('/').collect(), path.split('/').collect());
    t.len() == p.len()
        && t.iter()
            .zip(&p)
            .all(|(a, b)| a == b || (a.starts_with('{') && a.ends_with('}')))
}

/// Follow `$ref`s and take the non-null branch of an `Option`'s `oneOf`.
fn resolve<'a>(api: &'a Value, schema: &'a Value) -> &'a Value {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.trim_start_matches("#/components/schemas/");
        return resolve(api, &api["components"]["schemas"][name]);
    }
    if let Some(branches) = schema.get("oneOf").and_then(Value::as_array)
        && let Some(b) = branches.iter().find(|b| b["type"] != "null")
    {
        return resolve(api, b);
    }
    schema
}

fn escape(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

/// The pointers of the required fields present in `value` and of its
/// objects, walking the schema (the first element of each array).
fn walk(
    api: &Value,
    schema: &Value,
    value: &Value,
    at: &str,
    required: &mut Vec<String>,
    objects: &mut Vec<String>,
) {
    let schema = resolve(api, schema);
    match value {
        Value::Object(map) => {
            objects.push(at.to_string());
            let needed: Vec<&str> = schema["required"]
                .as_array()
                .map(|r| r.iter().filter_map(Value::as_str).collect())
                .unwrap_or_default();
            for (key, v) in map {
                let p = format!("{at}/{}", escape(key));
                if needed.contains(&key.as_str()) {
                    required.push(p.clone());
                }
                let field = schema["properties"]
                    .get(key)
                    .or_else(|| schema.get("additionalProperties").filter(|s| s.is_object()));
                if let Some(s) = field {
                    walk(api, s, v, &p, required, objects);
                }
            }
        }
        Value::Array(items) => {
            if let (Some(first), Some(s)) = (items.first(), schema.get("items")) {
                walk(api, s, first, &format!("{at}/0"), required, objects);
            }
        }
        _ => {}
    }
}

/// `body` with the value at `pointer` removed (`None`) or replaced.
fn edited(body: &Value, pointer: &str, replacement: Option<Value>) -> Value {
    let mut out = body.clone();
    match replacement {
        Some(v) => *out.pointer_mut(pointer).unwrap() = v,
        None => {
            let (parent, key) = pointer.rsplit_once('/').unwrap();
            let key = key.replace("~1", "/").replace("~0", "~");
            out.pointer_mut(parent)
                .unwrap()
                .as_object_mut()
                .unwrap()
                .remove(&key)
                .unwrap();
        }
    }
    out
}

/// The pointers of a 422 answer.
async fn problem_pointers(
    app: &TestApp,
    token: &str,
    method: &str,
    path: &str,
    body: &Value,
) -> Vec<String> {
    let request = match method {
        "PUT" => app.client.put(app.url(path)),
        _ => app.client.post(app.url(path)),
    };
    let r = request.bearer_auth(token).json(body).send().await.unwrap();
    let status = r.status();
    let problem: Value = r.json().await.unwrap();
    assert_eq!(status, 422, "{method} {path}: {problem}");
    problem["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap().to_string())
        .collect()
}

on_both_backends!(every_required_field_and_every_object_is_named);

async fn every_required_field_and_every_object_is_named(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let api = committed_openapi();
    let mut cases = 0;
    for (method, path, body) in endpoints() {
        let (mut required, mut objects) = (Vec::new(), Vec::new());
        walk(
            &api,
            request_schema(&api, method, path),
            &body,
            "",
            &mut required,
            &mut objects,
        );
        assert!(!required.is_empty() && !objects.is_empty(), "{path}");
        for pointer in &required {
            let pointers =
                problem_pointers(&app, &admin, method, path, &edited(&body, pointer, None)).await;
            assert_eq!(
                pointers,
                std::slice::from_ref(pointer),
                "{method} {path} without {pointer}"
            );
            cases += 1;
        }
        for pointer in &objects {
            let values: Vec<Value> = body
                .pointer(pointer)
                .unwrap()
                .as_object()
                .unwrap()
                .values()
                .cloned()
                .collect();
            let sent = edited(&body, pointer, Some(Value::Array(values)));
            let pointers = problem_pointers(&app, &admin, method, path, &sent).await;
            assert_eq!(
                pointers,
                std::slice::from_ref(pointer),
                "{method} {path}: {pointer} as an array"
            );
            assert!(pointers.iter().all(|p| !p.contains('?')));
            cases += 1;
        }
    }
    // Every body has several required fields and nested objects: the
    // generator saw them (the rolling stock alone has 20 required fields).
    assert!(cases > 100, "{cases} cases");
}
