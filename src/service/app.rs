//! The decision service: the state every use case works on.

use crate::audit::checkpoint::CheckpointSigner;
use crate::ops::config::DecisionConfig;
use crate::radar::tracks::config::RadarTrackConfig;
use crate::service::block_cache::ChainBlocks;
use crate::service::dynamic::admission::DynamicRunner;
use crate::service::network::NetworkCache;
use crate::service::risk_runs::settings::{RiskRunSettings, RiskRunner};
use crate::service::status_cache::StatusCache;
use crate::service::vortex_watch::VortexWatch;
use crate::store::Store;
use std::sync::Arc;

/// The decision service over one store; cheap to clone.
#[derive(Clone)]
pub struct Service {
    pub store: Arc<dyn Store>,
    /// The decision layer's configuration, recorded with every decision.
    pub config: Arc<DecisionConfig>,
    /// The parsed, indexed master data, reused while it is current.
    pub(super) networks: Arc<NetworkCache>,
    /// Bounds the background dynamic checks of this instance.
    pub(super) dynamic: Arc<DynamicRunner>,
    /// Signs checkpoints of the audit chain; None when no key is configured.
    pub(super) checkpoints: Option<Arc<CheckpointSigner>>,
    /// The stale-track alarm and lost-vortex watch of this instance.
    pub watch: Arc<VortexWatch>,
    /// The roots of the audit chain's complete blocks this instance has read.
    pub(super) chain_blocks: Arc<ChainBlocks>,
    /// The parameters of the mapping of radar products to tracks.
    pub radar_mapping: Arc<RadarTrackConfig>,
    /// Line status facts, kept while the chain's head is unchanged.
    pub(super) status_cache: Arc<StatusCache>,
    /// This instance's risk runs: settings, the SPC record, the worker's wake-up.
    pub(super) risk: Arc<RiskRunner>,
}

impl Service {
    pub fn new(store: Arc<dyn Store>, config: DecisionConfig) -> Self {
        Service {
            store,
            dynamic: Arc::new(DynamicRunner::new(
                config.dynamic_concurrency,
                config.dynamic_queue,
            )),
            config: Arc::new(config),
            networks: Arc::default(),
            checkpoints: None,
            watch: Arc::default(),
            chain_blocks: Arc::default(),
            radar_mapping: Arc::default(),
            status_cache: Arc::default(),
            risk: Arc::new(RiskRunner::new(RiskRunSettings::default())),
        }
    }

    /// The service running risk runs with `settings`.
    pub fn with_risk_settings(mut self, settings: RiskRunSettings) -> Self {
        self.risk = Arc::new(RiskRunner::new(settings));
        self
    }

    /// The service signing audit checkpoints with `signer`.
    pub fn with_checkpoint_signer(mut self, signer: CheckpointSigner) -> Self {
        self.checkpoints = Some(Arc::new(signer));
        self
    }
}
