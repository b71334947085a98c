//! Webhook subscriptions, managed by an administrator (issue 16,
//! `docs/events.md`): create or change one (a receiver URL and the event
//! log's filters), list, read, delete, rotate its signing secret, read its
//! delivery attempts. The delivery itself is `crate::webhook`'s.
//!
//! The secret is generated here and shown once, at creation or rotation;
//! the store keeps it (it is the HMAC key of every delivery's signature).

use crate::access::Role;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::store::{DeliveryAttempt, EventType, Subscription, SubscriptionWrite, now_utc_millis};
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;

/// Longest accepted receiver URL, characters.
pub const MAX_URL_LEN: usize = 2048;

/// Most delivery attempts in one read.
pub const MAX_ATTEMPTS_PAGE: i64 = 1000;

/// A subscription to create or change.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SubscriptionRequest {
    /// Where each event is POSTed: an `http` or `https` URL with a host,
    /// without credentials or white space (production receivers should be
    /// `https`); any other text is a 422 at `/url`.
    #[schema(max_length = 2048)]
    pub url: String,
    /// Only events of these types; empty or absent: every type webhooks
    /// deliver (all but `subscription.failing` and
    /// `subscription.recovered`, which are on the event log only).
    #[serde(default)]
    pub types: Vec<WebhookEventType>,
    /// Only events of this line.
    #[schema(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub line: Option<String>,
    /// Only events of this section.
    #[schema(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub section: Option<String>,
}

/// The event types a webhook delivers: every event type but the
/// subscriptions' own health events (`subscription.failing`,
/// `subscription.recovered`), which are on the event log only (a name of
/// theirs in `types` is a 422 at its index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
pub enum WebhookEventType {
    #[serde(rename = "decision.created")]
    DecisionCreated,
    #[serde(rename = "decision.escalated")]
    DecisionEscalated,
    #[serde(rename = "decision.released")]
    DecisionReleased,
    #[serde(rename = "section.status_changed")]
    SectionStatusChanged,
    #[serde(rename = "vortex.stale")]
    VortexStale,
    #[serde(rename = "dynamic_check.progress")]
    DynamicCheckProgress,
    #[serde(rename = "dynamic_check.finished")]
    DynamicCheckFinished,
    #[serde(rename = "track.received")]
    TrackReceived,
}

impl From<WebhookEventType> for EventType {
    fn from(t: WebhookEventType) -> Self {
        match t {
            WebhookEventType::DecisionCreated => EventType::DecisionCreated,
            WebhookEventType::DecisionEscalated => EventType::DecisionEscalated,
            WebhookEventType::DecisionReleased => EventType::DecisionReleased,
            WebhookEventType::SectionStatusChanged => EventType::SectionStatusChanged,
            WebhookEventType::VortexStale => EventType::VortexStale,
            WebhookEventType::DynamicCheckProgress => EventType::DynamicCheckProgress,
            WebhookEventType::DynamicCheckFinished => EventType::DynamicCheckFinished,
            WebhookEventType::TrackReceived => EventType::TrackReceived,
        }
    }
}

/// How deliveries to a subscription go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DeliveryState {
    /// The last attempt succeeded (or none was needed yet).
    Delivering,
    /// The event after the cursor failed; it is retried at `next_attempt_at`.
    Retrying,
    /// Deliveries have failed for `--webhook-failing-after-s` (since
    /// `failing_since`; a `subscription.failing` event said so); retries
    /// go on at the cap, and the next delivery ends it
    /// (`subscription.recovered`).
    Failing,
}

/// A subscription as an administrator reads it (never its secret).
#[derive(Debug, Serialize, ToSchema)]
pub struct SubscriptionView {
    pub id: String,
    pub url: String,
    pub types: Vec<EventType>,
    pub line: Option<String>,
    pub section: Option<String>,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub created_at: OffsetDateTime,
    /// The cursor: every event passing the filters with an id at most this
    /// has been delivered (a 2xx received). Starts at the newest event id
    /// when the subscription is created.
    pub delivered_through: i64,
    pub state: DeliveryState,
    /// Consecutive failed attempts at the event after the cursor.
    pub attempts: i64,
    /// Since when deliveries fail.
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub failing_since: Option<OffsetDateTime>,
    /// No attempt before this time.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub next_attempt_at: OffsetDateTime,
}

/// A subscription just created: the only time its secret is shown.
#[derive(Debug, Serialize, ToSchema)]
pub struct CreatedSubscription {
    #[serde(flatten)]
    pub subscription: SubscriptionView,
    /// The HMAC-SHA256 key of the `Tornado-Guard-Signature` header. Store
    /// it now: it is not shown again (rotate it to get a new one).
    pub secret: String,
}

/// A new secret (after rotation).
#[derive(Debug, Serialize, ToSchema)]
pub struct SubscriptionSecret {
    pub secret: String,
}

/// One delivery attempt.
#[derive(Debug, Serialize, ToSchema)]
pub struct DeliveryView {
    pub event_id: i64,
    /// 1 for the first attempt at this event, then 2, 3, …
    pub attempt: i64,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub attempted_at: OffsetDateTime,
    pub duration_ms: i64,
    /// Whether the receiver answered 2xx.
    pub delivered: bool,
    /// The receiver's HTTP status; null when there was no response.
    pub status_code: Option<i64>,
    /// Why it failed.
    pub error: Option<String>,
    /// When the next attempt is due (a failed attempt).
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub next_attempt_at: Option<OffsetDateTime>,
}

/// A subscription's attempts, newest first.
#[derive(Debug, Serialize, ToSchema)]
pub struct DeliveryPage {
    pub deliveries: Vec<DeliveryView>,
}

/// What a PUT did.
pub enum PutSubscription {
    Created(CreatedSubscription),
    Changed(SubscriptionView),
}

impl Service {
    /// Create subscription `id` (with a new secret, its cursor at the
    /// newest event) or change its URL and filters (keeping its secret and
    /// cursor). Invalid input writes nothing.
    pub async fn put_subscription(
        &self,
        actor: &Actor,
        id: &str,
        request: SubscriptionRequest,
    ) -> Result<PutSubscription, ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        check_url(&request.url)?;
        let filter = self.event_filter(request.line, request.section, None)?;
        let write = SubscriptionWrite {
            id: id.to_string(),
            url: request.url,
            filter: crate::store::EventFilter {
                types: request.types.into_iter().map(EventType::from).collect(),
                ..filter
            },
            secret: new_secret(),
            now: now_utc_millis(),
        };
        let created = self.store.put_subscription(&write).await?;
        let view = self.subscription(actor, id).await?;
        tracing::info!(subscription = id, created, by = %actor.token_id, "webhook subscription stored");
        Ok(if created {
            PutSubscription::Created(CreatedSubscription {
                subscription: view,
                secret: write.secret,
            })
        } else {
            PutSubscription::Changed(view)
        })
    }

    /// Every subscription, by id.
    pub async fn subscriptions(
        &self,
        actor: &Actor,
    ) -> Result<Vec<SubscriptionView>, ServiceError> {
        actor.require(&[Role::Admin])?;
        Ok(self.store.subscriptions().await?.iter().map(view).collect())
    }

    /// One subscription.
    pub async fn subscription(
        &self,
        actor: &Actor,
        id: &str,
    ) -> Result<SubscriptionView, ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        let stored = self.store.subscription(id).await?;
        stored.as_ref().map(view).ok_or_else(|| not_found(id))
    }

    /// Delete a subscription and its attempts.
    pub async fn delete_subscription(&self, actor: &Actor, id: &str) -> Result<(), ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        if !self.store.delete_subscription(id).await? {
            return Err(not_found(id));
        }
        tracing::info!(subscription = id, by = %actor.token_id, "webhook subscription deleted");
        Ok(())
    }

    /// Replace a subscription's secret with a new one, shown once.
    pub async fn rotate_subscription_secret(
        &self,
        actor: &Actor,
        id: &str,
    ) -> Result<SubscriptionSecret, ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        let secret = new_secret();
        if !self.store.rotate_secret(id, &secret).await? {
            return Err(not_found(id));
        }
        tracing::info!(subscription = id, by = %actor.token_id, "webhook secret rotated");
        Ok(SubscriptionSecret { secret })
    }

    /// Up to `limit` (1 to [`MAX_ATTEMPTS_PAGE`]) attempts, newest first.
    pub async fn subscription_deliveries(
        &self,
        actor: &Actor,
        id: &str,
        limit: i64,
    ) -> Result<DeliveryPage, ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        if !(1..=MAX_ATTEMPTS_PAGE).contains(&limit) {
            return Err(ServiceError::invalid(
                "/limit",
                format!("must be 1 to {MAX_ATTEMPTS_PAGE}"),
            ));
        }
        if self.store.subscription(id).await?.is_none() {
            return Err(not_found(id));
        }
        let attempts = self.store.delivery_attempts(id, limit).await?;
        Ok(DeliveryPage {
            deliveries: attempts.iter().map(delivery_view).collect(),
        })
    }
}

fn check_id(id: &str) -> Result<(), ServiceError> {
    if crate::ids::valid_id(id) {
        Ok(())
    } else {
        Err(ServiceError::InvalidId(format!("`{id}` is not a valid id")))
    }
}

/// A receiver URL: `http` or `https`, with a host, without credentials
/// (they would be shown to every administrator listing subscriptions) or
/// white space. The text itself is checked first (the URL parser would
/// strip white space and read `@` as credentials), then parsed.
fn check_url(text: &str) -> Result<(), ServiceError> {
    let invalid = |why: &str| Err(ServiceError::invalid("/url", why));
    if text.chars().count() > MAX_URL_LEN {
        return invalid("longer than 2048 characters");
    }
    if text.chars().any(char::is_whitespace) {
        return invalid("must not contain white space");
    }
    let lower = text.to_ascii_lowercase();
    let Some(rest) = lower
        .strip_prefix("http://")
        .or_else(|| lower.strip_prefix("https://"))
    else {
        return invalid("must be an http or https URL");
    };
    let authority = rest.split(['/', '?', '#']).next().unwrap_or_default();
    if authority.contains('@') {
        return invalid("must not carry credentials");
    }
    if authority.is_empty() {
        return invalid("must name a host");
    }
    let Ok(url) = url::Url::parse(text) else {
        return invalid("not a URL");
    };
    if !matches!(url.scheme(), "http" | "https") {
        return invalid("must be an http or https URL");
    }
    if url.host_str().is_none_or(str::is_empty) {
        return invalid("must name a host");
    }
    if !url.username().is_empty() || url.password().is_some() {
        return invalid("must not carry credentials");
    }
    Ok(())
}

/// A new signing secret: `whsec_` and 32 random bytes in hex. The key of
/// the HMAC is the whole text's UTF-8 bytes.
fn new_secret() -> String {
    format!("whsec_{}", hex::encode(rand::random::<[u8; 32]>()))
}

fn not_found(id: &str) -> ServiceError {
    ServiceError::NotFound(format!("no subscription `{id}`"))
}

fn view(s: &Subscription) -> SubscriptionView {
    SubscriptionView {
        id: s.id.clone(),
        url: s.url.clone(),
        types: s.filter.types.clone(),
        line: s.filter.line_id.as_ref().map(|l| l.to_string()),
        section: s.filter.section_id.as_ref().map(|l| l.to_string()),
        created_at: s.created_at,
        delivered_through: s.delivered_through,
        state: if s.marked_failing_at.is_some() {
            DeliveryState::Failing
        } else if s.attempts == 0 {
            DeliveryState::Delivering
        } else {
            DeliveryState::Retrying
        },
        attempts: s.attempts,
        failing_since: s.failing_since,
        next_attempt_at: s.next_attempt_at,
    }
}

fn delivery_view(a: &DeliveryAttempt) -> DeliveryView {
    DeliveryView {
        event_id: a.event_id,
        attempt: a.attempt,
        attempted_at: a.attempted_at,
        duration_ms: a.duration_ms,
        delivered: a.delivered(),
        status_code: a.status_code,
        error: a.error.clone(),
        next_attempt_at: a.next_attempt_at,
    }
}

#[cfg(test)]
mod tests {
    use super::{WebhookEventType, check_url};
    use crate::store::EventType;

    /// A subscription names exactly the types webhooks deliver, by the
    /// names of the event log.
    #[test]
    fn webhook_types_are_the_delivered_event_types() {
        for t in EventType::ALL {
            let named = serde_json::from_value::<WebhookEventType>(t.as_str().into());
            assert_eq!(named.is_ok(), t.delivered_by_webhooks(), "{t:?}");
            if let Ok(w) = named {
                assert_eq!(EventType::from(w), t);
            }
        }
    }

    #[test]
    fn only_http_and_https_urls_without_credentials() {
        assert!(check_url("http://127.0.0.1:9000/hook").is_ok());
        assert!(check_url("https://dispatch.example/hook").is_ok());
        for bad in [
            "ftp://x/",
            "file:///etc/passwd",
            "javascript:alert(1)",
            "http://user:pw@x/",
            "http://x/\thook",
            "http:///hook",
            "not a url",
        ] {
            assert!(check_url(bad).is_err(), "{bad}");
        }
    }
}
