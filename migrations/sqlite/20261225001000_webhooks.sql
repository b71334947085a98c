-- Webhook subscriptions and their delivery attempts (issue 16,
-- docs/events.md). The events table is the outbox: a subscription keeps
-- only its cursor (the last event id delivered), so an event committed
-- and not yet delivered when an instance dies is delivered after restart.
-- Times are Unix milliseconds (UTC).
CREATE TABLE webhook_subscriptions (
    id               TEXT PRIMARY KEY NOT NULL,
    url              TEXT NOT NULL,
    line_id          TEXT,
    section_id       TEXT,
    -- JSON array of event type names; empty: every type.
    types            TEXT NOT NULL,
    -- The HMAC-SHA256 key of the signatures (shown once to the admin).
    secret           TEXT NOT NULL,
    -- The cursor: every event passing the filters with an id at most this
    -- is delivered.
    delivered_through INTEGER NOT NULL,
    created_at_ms    INTEGER NOT NULL,
    -- Consecutive failed attempts at the event after the cursor.
    attempts         INTEGER NOT NULL DEFAULT 0,
    -- Since when deliveries fail (NULL: the last attempt succeeded).
    failing_since_ms INTEGER,
    -- No attempt before this time (the retry backoff).
    next_attempt_ms  INTEGER NOT NULL,
    -- The instance delivering now, and until when its lease holds.
    lease_owner      TEXT,
    lease_until_ms   INTEGER
);

CREATE TABLE webhook_deliveries (
    id              INTEGER PRIMARY KEY AUTOINCREMENT,
    subscription_id TEXT NOT NULL REFERENCES webhook_subscriptions (id) ON DELETE CASCADE,
    event_id        INTEGER NOT NULL,
    attempt         INTEGER NOT NULL,
    attempted_at_ms INTEGER NOT NULL,
    duration_ms     INTEGER NOT NULL,
    -- The receiver's HTTP status, or NULL when there was no response.
    status_code     INTEGER,
    -- Why the attempt failed (a status outside 2xx, a connection error).
    error           TEXT,
    -- When the next attempt is due (NULL: delivered).
    next_attempt_ms INTEGER
);
CREATE INDEX webhook_deliveries_by_subscription ON webhook_deliveries (subscription_id, id);
