-- The sections of each loss of a vortex (operations.md §4). A loss is
-- identified by the vortex's newest scan (radar, vortex, observation time);
-- each section inside its grown corridor gets one lost-vortex decision,
-- whichever instance's watch finds it: the key is checked and inserted in
-- the transaction that appends the decision (under the chain's advisory
-- lock; the primary key refuses a duplicate anyway). A released section
-- keeps its row, so the watch never writes it again for the same loss.
CREATE TABLE lost_vortex_sections (
    radar_id     TEXT NOT NULL,
    vortex_id    TEXT NOT NULL,
    observed_at  TIMESTAMPTZ NOT NULL,
    section_id   TEXT NOT NULL,
    decision_id  UUID NOT NULL UNIQUE REFERENCES decisions (id),
    PRIMARY KEY (radar_id, vortex_id, observed_at, section_id)
);
CREATE TRIGGER lost_vortex_sections_append_only BEFORE UPDATE OR DELETE ON lost_vortex_sections
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER lost_vortex_sections_no_truncate BEFORE TRUNCATE ON lost_vortex_sections
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();
