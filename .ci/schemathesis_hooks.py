"""schemathesis hooks of `.ci/schemathesis` (docs/contract.md).

JSON Schema states each field on its own; a few rules of this API relate
fields to each other or to stored state, and no schema keyword can say them
(a yaw table strictly increasing from 0 to 90 or 180 degrees with one
coefficient per angle, a section's km range agreeing with its geometry, a
track's scan time near the server clock, a vehicle's wheelsets lighter than
its bogie, ...). The OpenAPI document names them in the field descriptions;
a request that is schema-valid but breaks one is rightly answered 422.

`.ci/schemathesis.toml` therefore lets `positive_data_acceptance` take a 422
(and 428 for a write to an existing document without `If-Match`) on the
operations with such rules, and the check below takes the place of what
that gives up: a schema-valid request answered 422 passes only when EVERY
error of its problem+json is one of the rules listed here, by the error's
pointer and the start of its detail. Any other error is a constraint the
schema does not state: a failure, as schemathesis' own check would report.
"""

import re

import schemathesis

# (pointer pattern, detail prefix): each a rule that relates fields or
# depends on stored state, with where it comes from.
CROSS_FIELD_RULES = [
    # Rolling stock (physics/rolling_stock.rs), under `` or `/vehicle`.
    (r"(/vehicle)?/wheelset_mass_kg", "two wheelsets must weigh less than `bogie_mass_kg`"),
    (r"(/vehicle)?/bogie_centre_distance_m", "must be shorter than the body"),
    (r"(/vehicle)?/wheelbase_m", "must be shorter than `bogie_centre_distance_m`"),
    (r"(/vehicle)?/gauge_mm", "contradicts contact_half_distance_m"),  # 2b within [gauge, gauge + 0.15 m]
    (r"(/vehicle)?/dynamics/(body|frame|wheelset)_inertia/(xx|yy|zz)_kg_m2", "...exceeds the sum of the other two principal moments"),  # triangle inequality; the detail starts with the value
    (r"(/vehicle)?/aerodynamics/[a-z]+/structure", "is `"),  # filed under another structure
    (r"/id", "must equal the id in the path"),  # PUT /v1/rolling-stock/{id}
    # Coefficient tables (physics/coefficients.rs), in a vehicle or alone.
    (r"((/vehicle)?/aerodynamics/[a-z]+|/coefficients)/yaw_deg/\d+", "angles must be strictly increasing"),
    (r"((/vehicle)?/aerodynamics/[a-z]+|/coefficients)/yaw_deg/\d+", "the table must start at 0 degrees"),
    (r"((/vehicle)?/aerodynamics/[a-z]+|/coefficients)/yaw_deg/\d+", "the table must end at 90"),
    (r"((/vehicle)?/aerodynamics/[a-z]+|/coefficients)/c_[slm]", "must have "),  # one per yaw angle
    (r"((/vehicle)?/aerodynamics/[a-z]+|/coefficients)/c_[sm]/\d+", "must be 0 at "),  # C(-psi) = -C(psi)
    # Physics requests (physics/encounter.rs, rtri/, simulation/, load_series.rs).
    (r"/structure", "the vehicle has no aerodynamic coefficients for"),
    (r"/encounter(/c_t|/v_m_ms)?", "give exactly one of c_t and v_m_ms"),
    (r"/encounter/v_m_ms", "must not exceed v_max_ms"),
    (r"/encounter/core_radius_m", "too small for this car"),
    (r"/cant_m", "a cant needs `curve_radius_m`"),
    (r"/cant_m", "must be >= 0 and below 2b"),
    (r"/curve_radius_m", "must be a finite, non-zero radius"),
    (r"/worst_direction", "give either `direction_deg` or `worst_direction`"),
    (r"/dt_s", "too fine for the window"),
    (r"/dt_s", ""),  # beyond the car's RK4 stability limit at its speed (computed)
    (r"", ""),  # the 42-DOF model failed numerically for this input (computed)
    # Lines (ops/line.rs, ops/line_geometry.rs, the store).
    (r"/features/\d+/geometry/coordinates", "a LineString needs at least two distinct positions"),
    (r"/features/\d+/geometry/coordinates(/\d+)?", "the LineString is not simple"),
    (r"/features/\d+/properties/km_end", "must be greater than km_start"),
    (r"/features/\d+/properties/km_end", "the km range"),  # contradicts the geometry's length
    (r"/features/\d+/properties/km_start", "sections must be in km order"),
    (r"/features/\d+/properties/curves/\d+/km_(start|end)", "must lie within the section's km range"),
    (r"/features/\d+/properties/curves/\d+/km_end", "must be greater than km_start"),
    (r"/features/\d+/properties/curves/\d+", "overlaps another curve piece"),
    (r"/features/\d+/properties/structure/height_m", "required for an embankment or a bridge"),
    (r"/features/\d+/id", "duplicate section id in this line"),
    (r"/features/\d+/properties/rolling_stock/\d+", "no rolling stock `"),  # stored state
    # Audit proofs (service/checkpoint.rs): tree sizes against each other and the chain.
    (r"/query/(to|tree_size)", "the chain has "),
    (r"/query/to", "must be at least `from`"),
    (r"/query/tree_size", "decision "),  # the decision is a later entry than the tree's size
    # Vortex tracks (ops/track.rs, service/submit.rs).
    (r"/observed_at", ""),  # within max_clock_skew_s of the server clock; millisecond precision
    (r"/motion/speed_ms", "exceeds v_max_ms"),
    (r"/v_max_upper_ms", "must not be below v_max_ms"),
    # Radar products (service/radar.rs): an octet-stream body whose schema
    # is "bytes"; whether they are a Level-III product is the decoder's rule.
    (r"", "not a readable product: "),
    (r"", "cannot be mapped: "),
    (r"/tracks/\d+/observed_at", ""),  # a track of the product far from the clock
    # Webhook subscriptions (service/subscriptions.rs): the URL grammar
    # (http or https, a host, no credentials or white space, then WHATWG
    # URL as the `url` crate parses it) is not stated as a schema pattern.
    (r"/url", "not a URL"),
    (r"/url", "must name a host"),
    (r"/url", "must be an http or https URL"),
    (r"/url", "must not carry credentials"),
    (r"/url", "must not contain white space"),
    # Risk runs (service/risk_runs): the instance's bound on N, year and box
    # order, and what the record holds for the region (stored data).
    (r"/tornadoes", "exceeds this instance's bound"),
    (r"/to_year", "must not be before from_year"),
    (r"/region/bbox/lat_max", "must be greater than lat_min"),
    (r"/region/bbox/lon_max", "must be greater than lon_min"),
    (r"/region", "give exactly one of state and bbox"),
    (r"/region/area_km2", "give area_km2 only with state"),
    (r"/region", "the region holds no tornado of the record"),
    (r"/region", "no area is known for state"),
]

# The computed and state-dependent rules whose detail is not a fixed text
# are matched by pointer alone, and only on the operations that have them.
POINTER_ONLY = {
    "/dt_s": {"POST /v1/physics/encounters"},
    "": {"POST /v1/physics/encounters"},
    "/observed_at": {"POST /v1/vortex-tracks"},
    "/tracks/\\d+/observed_at": {"POST /v1/radar/nexrad-level3"},
}

_COMPILED = [(re.compile(p + r"\Z"), prefix) for p, prefix in CROSS_FIELD_RULES]


def _is_cross_field(label, pointer, detail):
    for pattern, prefix in _COMPILED:
        if not pattern.match(pointer):
            continue
        if prefix.startswith("..."):
            # A detail that starts with the offending value: matched by its rest.
            if prefix[3:] in detail:
                return True
        elif prefix:
            if detail.startswith(prefix):
                return True
        elif label in POINTER_ONLY.get(pattern.pattern[:-2], ()):
            return True
    return False


@schemathesis.check
def positive_data_rejected_only_by_cross_field_rules(ctx, response, case):
    """A schema-valid request answered 422 names only cross-field rules."""
    meta = case.meta
    if meta is None or not meta.generation.mode.is_positive or response.status_code != 422:
        return None
    try:
        errors = response.json().get("errors") or []
    except ValueError:
        raise AssertionError("a 422 without a problem+json body")
    label = case.operation.label
    if not errors:
        raise AssertionError("a schema-valid request was refused with 422 naming no field")
    unlisted = [e for e in errors if not _is_cross_field(label, e.get("pointer", ""), e.get("detail", ""))]
    if unlisted:
        listed = "; ".join(f"{e.get('pointer')!r}: {e.get('detail')}" for e in unlisted)
        raise AssertionError(f"schema-valid data refused by a constraint the schema does not state: {listed}")
    return None
