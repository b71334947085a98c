-- NEXRAD Level-III products received (issue 14, `docs/radar.md`): the raw
-- bytes, keyed by their SHA-256, with what the mapping to tracks used (its
-- `RadarTrackConfig` and the time shift of a retimed product), so that the
-- tracks can be derived again from the stored product. Append-only. The
-- store checks SHA-256(product) against `sha256` whenever it reads a row;
-- the decision records and the track answers of the product's tracks carry
-- the hash in the audit chain, so a changed product is detected.
CREATE TABLE radar_products (
    sha256            TEXT PRIMARY KEY NOT NULL,
    product           BLOB NOT NULL,
    product_code      INTEGER NOT NULL,
    radar_id          TEXT NOT NULL,
    volume_scan_time  TEXT NOT NULL,
    mapping_config    TEXT NOT NULL,
    retimed_by_s      INTEGER NOT NULL,
    received_at       TEXT NOT NULL
);
CREATE TRIGGER radar_products_no_update BEFORE UPDATE ON radar_products
BEGIN
    SELECT RAISE(ABORT, 'radar products are append-only');
END;
CREATE TRIGGER radar_products_no_delete BEFORE DELETE ON radar_products
BEGIN
    SELECT RAISE(ABORT, 'radar products are append-only');
END;
-- As for the other append-only tables (20261218000001): a replacing INSERT
-- of a stored key is refused before conflict resolution deletes the row.
CREATE TRIGGER radar_products_no_replace BEFORE INSERT ON radar_products
WHEN EXISTS (SELECT 1 FROM radar_products WHERE sha256 = NEW.sha256)
BEGIN
    SELECT RAISE(ABORT, 'radar products are append-only: the key is already stored');
END;
