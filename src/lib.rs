//! tornado-guard: keeps trains from being blown over by tornadoes.
//!
//! The pipeline, visible in the layout: radar track → encounter geometry →
//! wind field → aerodynamic loads → vehicle response → criterion → decision →
//! storage and API.
pub mod cli;
pub mod physics;
