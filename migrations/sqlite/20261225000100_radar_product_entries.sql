-- Each received radar product is an entry of the audit chain (issue 14,
-- `docs/radar.md`, `src/audit/product_entry.rs`): kind `radar_product`,
-- no verdict, `radar_id` and `observed_at` the product's radar and volume
-- scan time, `document` = `radar_product/<sha256>` (at most one entry per
-- product). Products stored before this migration are brought under the
-- chain by the service when it migrates (entries marked `backfilled`).
--
-- SQLite cannot change a CHECK constraint in place: `decisions` is rebuilt
-- as in 20261218000010. `lost_vortex_sections` references it, so it is
-- set aside and rebuilt after (dropping the parent with its child rows in
-- place would break the foreign key); DROP TABLE fires no trigger, and
-- every index and trigger of both tables is created again.

CREATE TABLE decisions_v3 (
    seq             INTEGER PRIMARY KEY NOT NULL CHECK (seq >= 1),
    id              TEXT NOT NULL UNIQUE,
    kind            TEXT NOT NULL CHECK (kind IN ('recommendation', 'escalation', 'release', 'track', 'master_data', 'radar_product')),
    section_id      TEXT,
    line_id         TEXT,
    radar_id        TEXT,
    vortex_id       TEXT,
    observed_at     TEXT,
    recommendation  TEXT CHECK (recommendation IN ('STOP', 'RESTRICT', 'CONTINUE', 'RELEASE')),
    speed_kmh       REAL,
    window_start    TEXT,
    window_end      TEXT,
    amends          TEXT,
    created_at      TEXT NOT NULL,
    record          TEXT NOT NULL,
    prev_hash       TEXT NOT NULL,
    hash            TEXT NOT NULL UNIQUE,
    document        TEXT,
    CHECK ((kind IN ('track', 'master_data', 'radar_product')) = (recommendation IS NULL))
);
INSERT INTO decisions_v3 SELECT seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at,
    recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash, document
FROM decisions ORDER BY seq;

CREATE TABLE lost_vortex_sections_kept AS SELECT * FROM lost_vortex_sections;
DROP TABLE lost_vortex_sections;
DROP TABLE decisions;
ALTER TABLE decisions_v3 RENAME TO decisions;

CREATE INDEX decisions_by_section ON decisions (section_id, window_end);
CREATE INDEX decisions_by_vortex ON decisions (radar_id, vortex_id, observed_at);
CREATE INDEX decisions_by_amends ON decisions (amends);
CREATE UNIQUE INDEX decisions_one_track_entry ON decisions (radar_id, vortex_id, observed_at)
    WHERE kind = 'track';
CREATE UNIQUE INDEX decisions_one_document_entry ON decisions (document)
    WHERE kind = 'master_data';
CREATE UNIQUE INDEX decisions_one_product_entry ON decisions (document)
    WHERE kind = 'radar_product';

CREATE TRIGGER decisions_no_update BEFORE UPDATE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;
CREATE TRIGGER decisions_no_delete BEFORE DELETE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;
CREATE TRIGGER decisions_no_replace BEFORE INSERT ON decisions
WHEN EXISTS (SELECT 1 FROM decisions WHERE seq = NEW.seq OR id = NEW.id OR hash = NEW.hash
             OR (NEW.kind = 'track' AND kind = 'track' AND radar_id = NEW.radar_id
                 AND vortex_id = NEW.vortex_id AND observed_at = NEW.observed_at)
             OR (NEW.kind IN ('master_data', 'radar_product') AND kind = NEW.kind
                 AND document = NEW.document))
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only: the key is already stored');
END;

CREATE TABLE lost_vortex_sections (
    radar_id     TEXT NOT NULL,
    vortex_id    TEXT NOT NULL,
    observed_at  TEXT NOT NULL,
    section_id   TEXT NOT NULL,
    decision_id  TEXT NOT NULL UNIQUE REFERENCES decisions (id),
    PRIMARY KEY (radar_id, vortex_id, observed_at, section_id)
);
INSERT INTO lost_vortex_sections SELECT radar_id, vortex_id, observed_at, section_id, decision_id
FROM lost_vortex_sections_kept;
DROP TABLE lost_vortex_sections_kept;
CREATE TRIGGER lost_vortex_sections_no_update BEFORE UPDATE ON lost_vortex_sections
BEGIN
    SELECT RAISE(ABORT, 'lost vortex sections are append-only');
END;
CREATE TRIGGER lost_vortex_sections_no_delete BEFORE DELETE ON lost_vortex_sections
BEGIN
    SELECT RAISE(ABORT, 'lost vortex sections are append-only');
END;

-- The storm-tracking companion of a product is looked up by radar and
-- volume scan time.
CREATE INDEX radar_products_by_scan ON radar_products (radar_id, volume_scan_time, product_code);
