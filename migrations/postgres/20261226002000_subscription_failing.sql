-- A subscription marked failing (issue 16, docs/events.md): its
-- deliveries have failed for at least --webhook-failing-after-s. Set, and
-- its `subscription.failing` event appended, in the transaction that
-- records the failed attempt crossing that age; cleared, with a
-- `subscription.recovered` event, in the one that records the next
-- delivery (or moves the cursor past the event it was stuck at). Unix
-- milliseconds (UTC); NULL: not failing.
ALTER TABLE webhook_subscriptions ADD COLUMN failing_marked_ms BIGINT;
