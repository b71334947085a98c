-- Status reads at network scale (issue 20). A section's status is read in
-- one query over the indexed columns of `decisions` (the chain's own rows:
-- window, verdict, track identity, amends) with the supersession, release
-- and newest-scan facts taken from the chain's track and release entries
-- by index (docs/storage.md, "Status reads"). What that query cannot take
-- from an indexed column — the governing rolling stock and the reasons a
-- status shows of a decision — is kept here, one row per recommendation or
-- escalation, written in the transaction that appends the decision; the
-- rows of decisions stored before this migration are written by the
-- service when it migrates. Derived data: a read uses a row only when its
-- hash is the decision's chain hash (and parses the record otherwise), and
-- chain verification compares every row with its record. No foreign key:
-- derived data does not hold the chain's rows in place.
CREATE TABLE status_display (
    seq      BIGINT PRIMARY KEY,
    hash     TEXT NOT NULL,
    display  TEXT NOT NULL
);
CREATE TRIGGER status_display_append_only BEFORE UPDATE OR DELETE ON status_display
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER status_display_no_truncate BEFORE TRUNCATE ON status_display
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();
