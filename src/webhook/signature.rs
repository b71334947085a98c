//! The signature of a webhook delivery (`docs/events.md`):
//!
//! ```text
//! Tornado-Guard-Signature: t=<Unix seconds>,v1=<hex HMAC-SHA256(secret, "<t>." + body)>
//! ```
//!
//! The key is the subscription's secret (its UTF-8 bytes, `whsec_…`
//! included), the message the decimal timestamp, a `.` and the exact body
//! bytes. A receiver recomputes it over the body it received, compares in
//! constant time, and refuses a timestamp outside its replay window
//! (5 minutes is usual); it de-duplicates by `Tornado-Guard-Event-Id`.

use hmac::{Hmac, Mac};
use sha2::Sha256;

/// The header carrying the signature.
pub const SIGNATURE_HEADER: &str = "tornado-guard-signature";
/// The header carrying the event id (the receiver's idempotency key).
pub const EVENT_ID_HEADER: &str = "tornado-guard-event-id";
/// The header carrying the event type.
pub const EVENT_TYPE_HEADER: &str = "tornado-guard-event-type";
/// The header naming the subscription.
pub const SUBSCRIPTION_HEADER: &str = "tornado-guard-subscription";

/// The signature header's value for `body` sent at Unix second `t`.
pub fn signature(secret: &str, t: i64, body: &[u8]) -> String {
    let mut mac =
        Hmac::<Sha256>::new_from_slice(secret.as_bytes()).expect("HMAC takes a key of any length");
    mac.update(t.to_string().as_bytes());
    mac.update(b".");
    mac.update(body);
    format!("t={t},v1={}", hex::encode(mac.finalize().into_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The expected value is Python's, computed independently:
    /// `hmac.new(b"key", b"1.body", "sha256").hexdigest()`.
    #[test]
    fn matches_an_independent_hmac() {
        assert_eq!(
            signature("key", 1, b"body"),
            "t=1,v1=91b5374b153842ad05b2c4eab9349b8321b14703165bd3fb8b034dfb8be98ae5"
        );
    }
}
