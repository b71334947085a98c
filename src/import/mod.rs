//! Adapters that turn outside data into the service's documents (beside
//! `api/` and `cli/` in `docs/architecture.md`: they use `ops` and
//! `physics`, nothing uses them but the command line).
//!
//! - [`osm`]: a railway line from OpenStreetMap data (issue 15).

pub mod osm;
