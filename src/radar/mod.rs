//! Weather-radar products in: the NEXRAD Level-III decoder (`level3`, pure,
//! knows nothing of tracks) and the mapping of its detections to vortex
//! tracks (`tracks`, which depends on the decoder and on `ops::track`).
//! The arrows go one way: `tracks` → `level3`, never back. `docs/radar.md`
//! describes both. `spool` is the adapter of a radar feed's spool
//! directory: it hands each product to the service (`service::radar`).
pub mod level3;
pub mod spool;
pub mod tracks;
