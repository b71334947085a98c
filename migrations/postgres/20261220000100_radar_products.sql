-- NEXRAD Level-III products received (issue 14, `docs/radar.md`): the raw
-- bytes, keyed by their SHA-256, with what the mapping to tracks used (its
-- `RadarTrackConfig` and the time shift of a retimed product), so that the
-- tracks can be derived again from the stored product. Append-only. The
-- store checks SHA-256(product) against `sha256` whenever it reads a row;
-- the decision records and the track answers of the product's tracks carry
-- the hash in the audit chain, so a changed product is detected.
CREATE TABLE radar_products (
    sha256            TEXT PRIMARY KEY NOT NULL,
    product           BYTEA NOT NULL,
    product_code      INTEGER NOT NULL,
    radar_id          TEXT NOT NULL,
    volume_scan_time  TIMESTAMPTZ NOT NULL,
    mapping_config    TEXT NOT NULL,
    retimed_by_s      BIGINT NOT NULL,
    received_at       TIMESTAMPTZ NOT NULL
);
CREATE TRIGGER radar_products_append_only BEFORE UPDATE OR DELETE ON radar_products
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER radar_products_no_truncate BEFORE TRUNCATE ON radar_products
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();
