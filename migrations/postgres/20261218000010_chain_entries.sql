-- The audit chain covers what the service serves from storage besides the
-- decisions (operations.md §6): each track received (its receipt) and each
-- master-data version is an entry of the chain too, in the same table and
-- the same sequence. Their records are `src/audit/entry.rs`; the store
-- checks a receipt or a master-data body against its entry whenever it
-- reads one. Receipts and versions stored before this migration are
-- brought under the chain by the service when it migrates (entries marked
-- `backfilled`).
--
-- New here: kinds `track` and `master_data`, whose `recommendation` is
-- NULL; a `document` column naming a master-data entry's version
-- (`kind/id/version`); at most one entry per track identity and per
-- document version.

ALTER TABLE decisions DROP CONSTRAINT decisions_kind_check;
ALTER TABLE decisions ADD CONSTRAINT decisions_kind_check
    CHECK (kind IN ('recommendation', 'escalation', 'release', 'track', 'master_data'));
ALTER TABLE decisions ALTER COLUMN recommendation DROP NOT NULL;
ALTER TABLE decisions ADD COLUMN document TEXT;
ALTER TABLE decisions ADD CONSTRAINT decisions_verdict_by_kind
    CHECK ((kind IN ('track', 'master_data')) = (recommendation IS NULL));
CREATE UNIQUE INDEX decisions_one_track_entry ON decisions (radar_id, vortex_id, observed_at)
    WHERE kind = 'track';
CREATE UNIQUE INDEX decisions_one_document_entry ON decisions (document)
    WHERE kind = 'master_data';
