-- Times in one fixed width, so that SQLite's text order is the time order.
--
-- SQLite compares TEXT byte by byte. Before this migration times were
-- written by sqlx's RFC 3339 encoding, which trims trailing zeros of the
-- fraction: '10:00:00Z' sorted after '10:00:00.5Z' (so a decision whose
-- window started on a whole second was not yet covering for up to a second)
-- and '10:00:00.12Z' after '10:00:00.123Z'. The store now writes and binds
-- every time as UTC with exactly nine fractional digits
-- ('2026-12-13T10:00:00.120000000Z', `SortableTime` in src/store/sqlite.rs);
-- this rewrites the values written before. The service has only ever stored
-- UTC ('Z') times; a value in any other form is left as it is.
--
-- The append-only triggers are lifted for the rewrite and put back as they
-- were. The rewrite changes no instant, and the audit chain hashes the
-- record (JSON), not these index columns.

DROP TRIGGER decisions_no_update;
DROP TRIGGER vortex_tracks_no_update;

UPDATE api_tokens SET
    created_at = CASE
        WHEN created_at GLOB '????-??-??T??:??:??Z' THEN substr(created_at, 1, 19) || '.000000000Z'
        WHEN created_at GLOB '????-??-??T??:??:??.*Z' THEN substr(created_at, 1, 20) || substr(substr(created_at, 21, length(created_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE created_at END,
    revoked_at = CASE
        WHEN revoked_at GLOB '????-??-??T??:??:??Z' THEN substr(revoked_at, 1, 19) || '.000000000Z'
        WHEN revoked_at GLOB '????-??-??T??:??:??.*Z' THEN substr(revoked_at, 1, 20) || substr(substr(revoked_at, 21, length(revoked_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE revoked_at END;

UPDATE master_data SET
    created_at = CASE
        WHEN created_at GLOB '????-??-??T??:??:??Z' THEN substr(created_at, 1, 19) || '.000000000Z'
        WHEN created_at GLOB '????-??-??T??:??:??.*Z' THEN substr(created_at, 1, 20) || substr(substr(created_at, 21, length(created_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE created_at END;

UPDATE decisions SET
    observed_at = CASE
        WHEN observed_at GLOB '????-??-??T??:??:??Z' THEN substr(observed_at, 1, 19) || '.000000000Z'
        WHEN observed_at GLOB '????-??-??T??:??:??.*Z' THEN substr(observed_at, 1, 20) || substr(substr(observed_at, 21, length(observed_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE observed_at END,
    window_start = CASE
        WHEN window_start GLOB '????-??-??T??:??:??Z' THEN substr(window_start, 1, 19) || '.000000000Z'
        WHEN window_start GLOB '????-??-??T??:??:??.*Z' THEN substr(window_start, 1, 20) || substr(substr(window_start, 21, length(window_start) - 21) || '000000000', 1, 9) || 'Z'
        ELSE window_start END,
    window_end = CASE
        WHEN window_end GLOB '????-??-??T??:??:??Z' THEN substr(window_end, 1, 19) || '.000000000Z'
        WHEN window_end GLOB '????-??-??T??:??:??.*Z' THEN substr(window_end, 1, 20) || substr(substr(window_end, 21, length(window_end) - 21) || '000000000', 1, 9) || 'Z'
        ELSE window_end END,
    created_at = CASE
        WHEN created_at GLOB '????-??-??T??:??:??Z' THEN substr(created_at, 1, 19) || '.000000000Z'
        WHEN created_at GLOB '????-??-??T??:??:??.*Z' THEN substr(created_at, 1, 20) || substr(substr(created_at, 21, length(created_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE created_at END;

UPDATE vortex_tracks SET
    observed_at = CASE
        WHEN observed_at GLOB '????-??-??T??:??:??Z' THEN substr(observed_at, 1, 19) || '.000000000Z'
        WHEN observed_at GLOB '????-??-??T??:??:??.*Z' THEN substr(observed_at, 1, 20) || substr(substr(observed_at, 21, length(observed_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE observed_at END,
    received_at = CASE
        WHEN received_at GLOB '????-??-??T??:??:??Z' THEN substr(received_at, 1, 19) || '.000000000Z'
        WHEN received_at GLOB '????-??-??T??:??:??.*Z' THEN substr(received_at, 1, 20) || substr(substr(received_at, 21, length(received_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE received_at END;

UPDATE dynamic_checks SET
    observed_at = CASE
        WHEN observed_at GLOB '????-??-??T??:??:??Z' THEN substr(observed_at, 1, 19) || '.000000000Z'
        WHEN observed_at GLOB '????-??-??T??:??:??.*Z' THEN substr(observed_at, 1, 20) || substr(substr(observed_at, 21, length(observed_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE observed_at END,
    created_at = CASE
        WHEN created_at GLOB '????-??-??T??:??:??Z' THEN substr(created_at, 1, 19) || '.000000000Z'
        WHEN created_at GLOB '????-??-??T??:??:??.*Z' THEN substr(created_at, 1, 20) || substr(substr(created_at, 21, length(created_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE created_at END,
    updated_at = CASE
        WHEN updated_at GLOB '????-??-??T??:??:??Z' THEN substr(updated_at, 1, 19) || '.000000000Z'
        WHEN updated_at GLOB '????-??-??T??:??:??.*Z' THEN substr(updated_at, 1, 20) || substr(substr(updated_at, 21, length(updated_at) - 21) || '000000000', 1, 9) || 'Z'
        ELSE updated_at END,
    deadline = CASE
        WHEN deadline GLOB '????-??-??T??:??:??Z' THEN substr(deadline, 1, 19) || '.000000000Z'
        WHEN deadline GLOB '????-??-??T??:??:??.*Z' THEN substr(deadline, 1, 20) || substr(substr(deadline, 21, length(deadline) - 21) || '000000000', 1, 9) || 'Z'
        ELSE deadline END;

CREATE TRIGGER decisions_no_update BEFORE UPDATE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;
CREATE TRIGGER vortex_tracks_no_update BEFORE UPDATE ON vortex_tracks
BEGIN
    SELECT RAISE(ABORT, 'vortex tracks are append-only');
END;
