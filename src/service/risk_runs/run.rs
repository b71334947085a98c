//! A run's computation from its recorded inputs: the same calls as
//! `tornado-guard risk run` (`cli::risk`), so that the CLI given the
//! recorded `config` and `decisions` reproduces it bit for bit.

use crate::ops::assess::IndexedNetwork;
use crate::ops::line::Line;
use crate::physics::coefficients::FieldError;
use crate::physics::rolling_stock::RollingStock;
use crate::risk::climatology::Climatology;
use crate::risk::estimate::Run;
use crate::risk::line_model::{LineModel, network_of};
use crate::risk::record::TornadoRecord;
use crate::risk::tally::RiskResult;
use crate::service::risk_runs::inputs::RiskRunInputs;

/// Prepare the run of `inputs` over `line` and `stock` and hand it to
/// `work`; what cannot be prepared is named by the request's field.
pub fn with_run<T>(
    inputs: &RiskRunInputs,
    records: &[TornadoRecord],
    line: Line,
    stock: Vec<RollingStock>,
    work: impl FnOnce(&Run) -> T,
) -> Result<T, FieldError> {
    let r = &inputs.request;
    let climatology = Climatology::of(records, r.region.region()?, (r.from_year, r.to_year))
        .map_err(|e| FieldError::new("/region", e))?;
    let network = IndexedNetwork::new(network_of(line, stock));
    let model = LineModel::new(&network).map_err(|e| FieldError::new("/line_id", e))?;
    let run = Run::new(
        &inputs.config,
        &model,
        &climatology,
        &network,
        &inputs.decisions,
    )
    .map_err(|e| FieldError::new("", e))?;
    Ok(work(&run))
}

/// The whole run, `progress(tornadoes)` after each chunk.
pub fn compute(
    inputs: &RiskRunInputs,
    records: &[TornadoRecord],
    line: Line,
    stock: Vec<RollingStock>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RiskResult, FieldError> {
    with_run(inputs, records, line, stock, |run| {
        run.result(&run.sums(progress))
    })
}
