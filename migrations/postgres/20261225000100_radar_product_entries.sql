-- Each received radar product is an entry of the audit chain (issue 14,
-- `docs/radar.md`, `src/audit/product_entry.rs`): kind `radar_product`,
-- no verdict, `radar_id` and `observed_at` the product's radar and volume
-- scan time, `document` = `radar_product/<sha256>` (at most one entry per
-- product). Products stored before this migration are brought under the
-- chain by the service when it migrates (entries marked `backfilled`).
ALTER TABLE decisions DROP CONSTRAINT decisions_kind_check;
ALTER TABLE decisions ADD CONSTRAINT decisions_kind_check
    CHECK (kind IN ('recommendation', 'escalation', 'release', 'track', 'master_data', 'radar_product'));
ALTER TABLE decisions DROP CONSTRAINT decisions_verdict_by_kind;
ALTER TABLE decisions ADD CONSTRAINT decisions_verdict_by_kind
    CHECK ((kind IN ('track', 'master_data', 'radar_product')) = (recommendation IS NULL));
CREATE UNIQUE INDEX decisions_one_product_entry ON decisions (document)
    WHERE kind = 'radar_product';

-- The storm-tracking companion of a product is looked up by radar and
-- volume scan time.
CREATE INDEX radar_products_by_scan ON radar_products (radar_id, volume_scan_time, product_code);
