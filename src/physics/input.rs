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
