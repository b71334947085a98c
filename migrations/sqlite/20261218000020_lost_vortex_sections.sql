-- The sections of each loss of a vortex (operations.md §4). A loss is
-- identified by the vortex's newest scan (radar, vortex, observation time);
-- each section inside its grown corridor gets one lost-vortex decision,
-- whichever instance's watch finds it: the key is checked and inserted in
-- the transaction that appends the decision. A released section keeps its
-- row, so the watch never writes it again for the same loss.
CREATE TABLE lost_vortex_sections (
    radar_id     TEXT NOT NULL,
    vortex_id    TEXT NOT NULL,
    observed_at  TEXT NOT NULL,
    section_id   TEXT NOT NULL,
    decision_id  TEXT NOT NULL UNIQUE REFERENCES decisions (id),
    PRIMARY KEY (radar_id, vortex_id, observed_at, section_id)
);
CREATE TRIGGER lost_vortex_sections_no_update BEFORE UPDATE ON lost_vortex_sections
BEGIN
    SELECT RAISE(ABORT, 'lost vortex sections are append-only');
END;
CREATE TRIGGER lost_vortex_sections_no_delete BEFORE DELETE ON lost_vortex_sections
BEGIN
    SELECT RAISE(ABORT, 'lost vortex sections are append-only');
END;
