//! Field errors of a physics computation with several inputs: which input,
//! and the JSON pointer of the field relative to that input (a vehicle field
//! is `/body_mass_kg`, not the `/vehicle/body_mass_kg` of some request that
//! carries the vehicle). A caller that knows where the inputs sit in its own
//! document (an HTTP body, a CLI's files and flags) roots the pointers
//! there with [`InputError::under`].

use crate::physics::coefficients::FieldError;

/// An input of an encounter computation
/// ([`crate::physics::simulation::simulate_encounter`],
/// [`crate::physics::load_series::load_series`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Input {
    /// The rolling stock.
    Vehicle,
    /// The encounter.
    Encounter,
    /// The structure that selects the vehicle's coefficient set.
    Structure,
    /// The coefficient set given instead of the vehicle's.
    Coefficients,
    /// The time step (RK4 step, or sampling step of a load series).
    Step,
    /// The RK4 sub-steps of a step near a lift-off.
    EventSubsteps,
}

impl Input {
    /// The input's name in messages: the parameter or settings field it is.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Vehicle => "vehicle",
            Self::Encounter => "encounter",
            Self::Structure => "structure",
            Self::Coefficients => "coefficients",
            Self::Step => "step_s",
            Self::EventSubsteps => "event_substeps",
        }
    }

    /// Where the input sits in a document that carries all of them: the
    /// bodies of `POST /v1/physics/loads` and `/v1/physics/encounters`,
    /// and so the messages of `tornado-guard simulate` and `loads` (the
    /// step, a flag there, as `/dt_s`). The one prefix table of the API
    /// and the CLI for [`InputError::under`].
    pub fn request_root(self) -> &'static str {
        match self {
            Self::Vehicle => "/vehicle",
            Self::Encounter => "/encounter",
            Self::Structure => "/structure",
            Self::Coefficients => "/coefficients",
            Self::Step => "/dt_s",
            Self::EventSubsteps => "/event_substeps",
        }
    }
}

/// A field error in one input: `error.pointer` is relative to `input`
/// (empty: the input itself).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {}", .input.as_str(), .error.pointer, .error.message)]
pub struct InputError {
    pub input: Input,
    pub error: FieldError,
}

impl InputError {
    pub fn new(input: Input, pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            input,
            error: FieldError::new(pointer, message),
        }
    }

    /// The field errors of one input (e.g. its `validate`), tagged with it.
    pub fn all(input: Input, errors: Vec<FieldError>) -> impl Iterator<Item = Self> {
        errors.into_iter().map(move |error| Self { input, error })
    }

    /// The field error rooted in the caller's document: `root(input)` is
    /// where the input sits there (e.g. `/vehicle`, or `/dt_s` for the step).
    pub fn under(self, root: impl Fn(Input) -> &'static str) -> FieldError {
        self.error.under(root(self.input))
    }
}

/// Deserialise an integer field from any JSON number with an integral value
/// (`4` or `4.0`): JSON Schema's `integer` is a mathematical integer, so the
/// OpenAPI document's `"type": "integer"` admits `4.0`, and the server must
/// read what its contract admits. A fraction or a value outside `T` is
/// refused, naming the field.
pub fn integral<'de, D, T>(deserializer: D) -> Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: TryFrom<i64>,
{
    use serde::Deserialize;
    use serde::de::Error;
    let number = serde_json::Number::deserialize(deserializer)?;
    let whole = match (number.as_i64(), number.as_f64()) {
        (Some(i), _) => Some(i),
        // Every integer up to 2^53 − 1 is exact in a double.
        (None, Some(f)) if f.fract() == 0.0 && f.abs() <= 9_007_199_254_740_991.0 => Some(f as i64),
        _ => None,
    };
    whole.and_then(|i| T::try_from(i).ok()).ok_or_else(|| {
        D::Error::custom(format!(
            "invalid value: {number}, expected an integer in range"
        ))
    })
}

/// [`integral`] for an optional field (`null` or absent is `None`).
pub fn integral_option<'de, D, T>(deserializer: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: TryFrom<i64>,
{
    use serde::Deserialize;
    #[derive(Deserialize)]
    struct Whole<T: TryFrom<i64>>(#[serde(deserialize_with = "integral")] T);
    Ok(Option::<Whole<T>>::deserialize(deserializer)?.map(|Whole(v)| v))
}

#[cfg(test)]
mod integral_tests {
    #[derive(serde::Deserialize)]
    struct N {
        #[serde(deserialize_with = "super::integral")]
        n: u32,
    }

    #[derive(serde::Deserialize)]
    struct O {
        #[serde(default, deserialize_with = "super::integral_option")]
        n: Option<u32>,
    }

    /// The optional form: absent and `null` are None, `1435.0` is 1435,
    /// a fraction is refused.
    #[test]
    fn optional_integral_numbers() {
        let read = |json: &str| serde_json::from_str::<O>(json).ok().map(|v| v.n);
        assert_eq!(read("{}"), Some(None));
        assert_eq!(read(r#"{"n": null}"#), Some(None));
        assert_eq!(read(r#"{"n": 1435.0}"#), Some(Some(1435)));
        assert_eq!(read(r#"{"n": 1435.5}"#), None);
    }

    fn read(json: &str) -> Option<u32> {
        serde_json::from_str::<N>(json).ok().map(|v| v.n)
    }

    /// `4` and `4.0` are the same JSON Schema integer; `4.5`, `-1` and
    /// 2³² are not a u32.
    #[test]
    fn integral_numbers_read_as_integers() {
        assert_eq!(read(r#"{"n": 4}"#), Some(4));
        assert_eq!(read(r#"{"n": 4.0}"#), Some(4));
        assert_eq!(read(r#"{"n": 4.5}"#), None);
        assert_eq!(read(r#"{"n": -1}"#), None);
        assert_eq!(read(r#"{"n": 4294967296}"#), None);
        assert_eq!(read(r#"{"n": "4"}"#), None);
    }
}
