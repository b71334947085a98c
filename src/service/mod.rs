//! The application layer: the use cases of the decision service, callable
//! from the HTTP API, the CLI and tests alike.
//!
//! Each use case takes plain typed inputs and an [`Actor`] (who, with which
//! role, in which request) and returns a typed result or a
//! [`ServiceError`]; none knows HTTP. The rules that say what the service
//! decides live in [`crate::ops`] (pure); persistence is [`crate::store`].
//!
//! - [`submit`]: a vortex track in, one stored decision per affected section out.
//! - [`status`]: a section's and a line's status at a time, as known at a time.
//! - [`release`]: a dispatcher ends a decision early.
//! - [`lost`]: the stale-track alarm and the lost-vortex watch (one pass);
//!   [`vortex_watch`]: its per-instance state.
//! - [`decisions`]: read and list stored decisions; verify the chain.
//! - [`checkpoint`]: signed checkpoints of the chain, inclusion and
//!   consistency proofs, a stored chain against a kept checkpoint.
//! - [`dynamic_events`]: the events of dynamic checks and stale vortices.
//! - [`events`]: read the event log (pages, waiting for the next);
//!   [`status_events`]: the scheduler of section status changes.
//! - [`replay`]: re-evaluate a stored decision from its stored inputs.
//! - [`dynamic`]: the dynamic check in the background (runner, escalation, progress).
//! - [`risk_runs`]: tornado risk runs of a line (queued, claimed by one instance, computed in the background).
//! - [`master`]: lines, sections and rolling stock, every version kept.
//! - [`events`], [`subscriptions`]: the event log as pages and streams;
//!   webhook subscriptions (their delivery is `crate::webhook`'s).
//! - [`network`]: the master data as tracks are assessed against it, cached.
//! - [`app`], [`actor`], [`error`], [`pool`]: the service's state, who asks,
//!   what can go wrong, and the blocking pool.
//!
//! A use case module adds its methods to [`Service`] (`impl Service` in its
//! own file) and names the modules it uses by their own paths, never
//! through this module's re-exports, so that no module here imports one
//! that imports it back.

pub mod actor;
pub mod app;
pub mod block_cache;
pub mod chain_tree;
pub mod checkpoint;
pub mod current_status;
pub mod decisions;
pub mod dynamic;
pub mod dynamic_events;
pub mod error;
pub mod events;
pub mod lost;
pub mod master;
pub mod network;
pub mod pool;
pub mod radar;
pub mod release;
pub mod replay;
pub mod risk_runs;
pub mod section_check;
pub mod status;
pub mod status_cache;
pub mod status_events;
pub mod submit;
pub mod subscriptions;
pub mod vortex_watch;

pub use actor::Actor;
pub use app::Service;
pub use error::ServiceError;
pub use pool::blocking;
