-- Append-only in the schema itself, whatever the statement (issue 13).
--
-- `decisions` and `vortex_tracks` already refuse UPDATE, DELETE (row
-- triggers) and TRUNCATE (statement triggers); `INSERT … ON CONFLICT DO
-- UPDATE` and `MERGE … WHEN MATCHED` fire the same row triggers, and
-- PostgreSQL has no REPLACE. `master_data` versions are kept forever (a
-- decision names the versions it used) and had no protection at all: the
-- same triggers now guard them.
--
-- What no trigger can refuse: the table owner's `ALTER TABLE … DISABLE
-- TRIGGER`, a superuser's `session_replication_role = replica`, DDL. Run the
-- service as a role that does not own the tables to close those; the hash
-- chain (`tornado-guard audit verify`) finds a changed or missing decision.

CREATE TRIGGER master_data_append_only BEFORE UPDATE OR DELETE ON master_data
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER master_data_no_truncate BEFORE TRUNCATE ON master_data
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();
