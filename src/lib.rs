//! tornado-guard: keeps trains from being blown over by tornadoes.
//!
//! The pipeline, visible in the layout: radar track → encounter geometry →
//! wind field → aerodynamic loads → vehicle response → criterion → decision →
//! storage and API.
//!
//! - [`physics`]: pure, synchronous, no I/O.
//! - [`ops`]: the decision rules, pure.
//! - [`audit`]: the decision record and the hash chain.
//! - [`store`]: the `Store` trait with SQLite and PostgreSQL implementations.
//! - [`service`]: the use cases (submit a track, status, release, replay, …).
//! - [`study`]: the paper's parameter study, user grids and the worst-case search.
//! - [`api`]: the HTTP API (axum), problem+json errors, auth, OpenAPI.
//! - [`server`], [`config`], [`telemetry`]: start-up, configuration, logs.
//! - [`import`]: outside data into the service's documents (a line from OpenStreetMap).
//! - [`risk`]: the tornado risk of a line by Monte Carlo over the SPC climatology (planning).
//! - [`webhook`]: the delivery of events to subscribed receivers (signed POSTs).
//! - [`cli`]: the `tornado-guard` command.
pub mod access;
pub mod api;
pub mod audit;
pub mod canonical;
pub mod cli;
pub mod config;
pub mod demo;
pub mod ids;
pub mod import;
pub mod ops;
pub mod physics;
pub mod radar;
pub mod risk;
pub mod server;
pub mod service;
pub mod store;
pub mod study;
pub mod telemetry;
pub mod webhook;
