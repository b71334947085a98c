//! Direct access to the physics: the same computations as the CLI, over
//! HTTP, for any role. CPU-bound work runs on the blocking pool; each
//! computation is bounded in size by the physics module's own limits.

use crate::api::auth::Caller;
use crate::api::extract::ApiJson;
use crate::api::extract::parse_json;
use crate::api::problem::{self, ApiError, FieldProblem};
use crate::api::state::AppState;
use crate::physics::coefficients::{CoefficientSet, FieldError, Structure};
use crate::physics::encounter::Encounter;
use crate::physics::input::{Input, InputError};
use crate::physics::load_series::{DEFAULT_DT, LoadSeries, load_series};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::report::{CurveReport, CurveRequest, RtriReport, RtriRequest};
use crate::physics::simulation::{
    EncounterError, EncounterResult, EncounterSettings, simulate_encounter_with_progress,
};
use crate::service::blocking;
use crate::store::{MasterKind, Store};
use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use serde::Deserialize;
use serde_json::Value;
use std::sync::LazyLock;
use utoipa::ToSchema;

/// The shipped default coefficient set: commuter lead car on flat ground.
static DEFAULT_COEFFICIENTS: LazyLock<CoefficientSet> = LazyLock::new(|| {
    serde_json::from_str(include_str!(
        "../../data/coefficients/commuter-lead-car-flat.json"
    ))
    .expect("the shipped coefficient set parses")
});

/// A load time series request: the encounter file of `tornado-guard loads`,
/// with the optional coefficient set and step of its flags.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadsRequest {
    pub encounter: Encounter,
    /// Default: the shipped `commuter-lead-car-flat` set.
    #[serde(default)]
    pub coefficients: Option<CoefficientSet>,
    /// Sampling step, s (default 0.01).
    #[serde(default)]
    #[schema(exclusive_minimum = 0.0)]
    pub dt_s: Option<f64>,
}

/// Field errors of the physics, rooted in the request body ([`LoadsRequest`],
/// [`EncounterRequest`]: [`Input::request_root`]).
fn physics_problems(errors: Vec<InputError>) -> ApiError {
    ApiError::validation(crate::api::problem::field_problems(
        errors
            .into_iter()
            .map(|e| e.under(Input::request_root))
            .collect(),
    ))
}

/// The aerodynamic load time series of a car running through a moving
/// vortex (`physics.md` §3–4); the same result as `tornado-guard loads`.
#[utoipa::path(post, path = "/v1/physics/loads", tag = "physics",
    security(("bearer" = [])),
    request_body = LoadsRequest,
    responses(
        (status = 200, description = "The load series", body = LoadSeries),
        problem::JsonBodyErrors,
        problem::InvalidFields,
    ))]
pub async fn loads(
    _caller: Caller,
    ApiJson(request): ApiJson<LoadsRequest>,
) -> Result<Json<LoadSeries>, ApiError> {
    let dt = request.dt_s.unwrap_or(DEFAULT_DT);
    let series = blocking(move || {
        let coefficients = request
            .coefficients
            .as_ref()
            .unwrap_or(&DEFAULT_COEFFICIENTS);
        load_series(&request.encounter, coefficients, dt)
    })
    .await?
    .map_err(physics_problems)?;
    Ok(Json(series))
}

/// Resolve `vehicle_id` (a stored rolling stock type) into an inline
/// `vehicle`, so that RTRI requests can name stored data or carry their own.
async fn with_vehicle(store: &dyn Store, mut body: Value) -> Result<Value, ApiError> {
    let Some(object) = body.as_object_mut() else {
        return Ok(body);
    };
    let Some(id) = object.remove("vehicle_id") else {
        return Ok(body);
    };
    let problem = |detail: String| {
        ApiError::validation(vec![FieldProblem {
            pointer: "/vehicle_id".into(),
            detail,
        }])
    };
    let id = id
        .as_str()
        .ok_or_else(|| problem("must be a string".into()))?
        .to_string();
    if object.contains_key("vehicle") {
        return Err(problem(
            "give either `vehicle` or `vehicle_id`, not both".into(),
        ));
    }
    let record = store
        .current_master(MasterKind::RollingStock, &id)
        .await?
        .ok_or_else(|| problem(format!("no rolling stock `{id}` is stored")))?;
    let vehicle: RollingStock =
        serde_json::from_str(&record.body).map_err(|e| ApiError::internal(&e))?;
    object.insert(
        "vehicle".into(),
        serde_json::to_value(vehicle).map_err(|e| ApiError::internal(&e))?,
    );
    Ok(body)
}

/// Parse a JSON request body that names a vehicle inline or by
/// `vehicle_id` (415 unless it is JSON; 400/422 as [`parse_json`]).
async fn vehicle_body<T: serde::de::DeserializeOwned>(
    store: &dyn Store,
    headers: &axum::http::HeaderMap,
    bytes: &[u8],
) -> Result<T, ApiError> {
    crate::api::extract::require_json(headers)?;
    let value: Value = parse_json(bytes)?;
    let value = with_vehicle(store, value).await?;
    parse_json(&serde_json::to_vec(&value).map_err(|e| ApiError::internal(&e))?)
}

/// Run a report on the blocking pool; its field errors are a 422.
async fn run_report<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, Vec<FieldError>> + Send + 'static,
) -> Result<Json<T>, ApiError> {
    let report = blocking(work)
        .await?
        .map_err(|e| ApiError::validation(crate::api::problem::field_problems(e)))?;
    Ok(Json(report))
}

/// An endpoint whose body names a vehicle inline or by `vehicle_id`
/// ([`vehicle_body`]), with its OpenAPI path: `$name` answers `$request`
/// with `$response` (its 200 `$description`), the errors of a JSON body and
/// `$problem`s, by `$run` of the parsed request.
macro_rules! vehicle_endpoint {
    (
        $(#[$doc:meta])*
        $name:ident: $path:tt, $request:ident => $response:ident, $description:tt,
        [$($problem:ident),*], |$parsed:ident| $run:expr
    ) => {
        $(#[$doc])*
        #[utoipa::path(post, path = $path, tag = "physics",
            security(("bearer" = [])),
            request_body(content = $request, description = "`vehicle` may be replaced by `vehicle_id`"),
            responses(
                (status = 200, description = $description, body = $response),
                problem::JsonBodyErrors,
                $(problem::$problem,)*
            ))]
        pub async fn $name(
            _caller: Caller,
            State(state): State<AppState>,
            headers: axum::http::HeaderMap,
            body: Bytes,
        ) -> Result<Json<$response>, ApiError> {
            let $parsed: $request = vehicle_body(state.store.as_ref(), &headers, &body).await?;
            $run.await
        }
    };
}

vehicle_endpoint! {
    /// The RTRI detailed equation (reconstructed, `physics.md` §7): D with every
    /// term, U_cr and the worst direction; the same result as `tornado-guard
    /// rtri --format json`. The vehicle is given inline (`vehicle`) or by the id
    /// of a stored rolling stock type (`vehicle_id`).
    rtri: "/v1/physics/rtri", RtriRequest => RtriReport,
    "D with its terms, U_cr and the worst direction",
    [InvalidFields, DbUnavailableForVehicle], |request| run_report(move || request.run())
}

vehicle_endpoint! {
    /// The characteristic wind curve: U_cr against running speed, from 0 to the
    /// vehicle's maximum; the same result as `tornado-guard rtri curve --format json`.
    rtri_curve: "/v1/physics/rtri/curve", CurveRequest => CurveReport,
    "U_cr against running speed",
    [InvalidFields, DbUnavailableForVehicle], |request| run_report(move || request.run())
}

/// An encounter simulation request: the inputs of `tornado-guard simulate`
/// as one body. `vehicle` may be replaced by `vehicle_id`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EncounterRequest {
    pub vehicle: RollingStock,
    pub encounter: Encounter,
    /// Which of the vehicle's coefficient sets (default `flat`).
    #[serde(default)]
    pub structure: Option<Structure>,
    /// A coefficient set to use instead of the vehicle's.
    #[serde(default)]
    pub coefficients: Option<CoefficientSet>,
    /// RK4 step, s (default: 1 ms, smaller below 72 km/h down to 0.1 ms
    /// standing: 0.1 ms × max(V, V_r)/V_r, V_r the creep regularisation speed,
    /// and at most two thirds of the car's RK4 stability limit). A step
    /// beyond that limit at the train's speed (`step_limit_s` of the result)
    /// is refused with 422 at `/dt_s`.
    #[serde(default)]
    #[schema(exclusive_minimum = 0.0, maximum = 0.01)]
    pub dt_s: Option<f64>,
    /// Return the decimated time series of the pass (at most 2000 points).
    #[serde(default)]
    pub include_series: bool,
}

/// Wall-clock budget of one encounter simulation on the blocking pool; the
/// step and duration limits of the library keep honest requests well below it.
pub const ENCOUNTER_TIME_BUDGET: std::time::Duration = std::time::Duration::from_secs(60);

vehicle_endpoint! {
    /// The encounter simulation of the 42-DOF model (`physics.md` §3, §6):
    /// settle, ramp, pass; D_max (filtered and unfiltered), D_S, DAF, lift-off,
    /// bump stops, body motion; the same result as `tornado-guard simulate
    /// --format json`. A numerical failure of the model is a 422 naming it,
    /// never a D.
    encounters: "/v1/physics/encounters", EncounterRequest => EncounterResult,
    "D_max, D_S, DAF, lift-off and the simulated duration",
    [InvalidEncounter, EncountersUnavailable], |request| simulate(request)
}

/// Simulate a parsed encounter request on the blocking pool, within
/// [`ENCOUNTER_TIME_BUDGET`].
async fn simulate(request: EncounterRequest) -> Result<Json<EncounterResult>, ApiError> {
    let result = blocking(move || {
        let settings = EncounterSettings {
            step_s: request.dt_s,
            include_series: request.include_series,
            ..EncounterSettings::default()
        };
        let start = std::time::Instant::now();
        simulate_encounter_with_progress(
            &request.vehicle,
            &request.encounter,
            request.structure.unwrap_or(Structure::Flat),
            request.coefficients.as_ref(),
            &settings,
            &mut |_| start.elapsed() < ENCOUNTER_TIME_BUDGET,
        )
    })
    .await?;
    match result {
        Ok(r) => Ok(Json(r)),
        Err(EncounterError::Invalid(errors)) => Err(physics_problems(errors)),
        Err(e @ EncounterError::Numerical(_)) => Err(ApiError::validation(vec![FieldProblem {
            pointer: String::new(),
            detail: format!("{e}; no D is given (try a smaller dt_s)"),
        }])),
        Err(e @ EncounterError::Cancelled(_)) => Err(ApiError::unavailable(format!(
            "{e}: the simulation exceeded its time budget of {} s",
            ENCOUNTER_TIME_BUDGET.as_secs()
        ))),
    }
}
