-- Dynamic checks (operations.md §3) get a lease and final states.
--
-- `lease_until`: the instance running a check renews it while the check is
-- queued or running (service::dynamic::lease); a check whose lease ran out
-- was abandoned (its instance was killed or cut off from the database) and
-- any instance marks it failed. NULL for rows written before the lease: the
-- deadline rule alone applies to them.
--
-- Every change of a check is a compare-and-set on its state in the store
-- (queued -> running | refused | failed, running -> running | done | failed);
-- this trigger also refuses, in the database, any change to a check in a
-- final state (done, refused, failed), so a late runner can never overwrite
-- "failed".
ALTER TABLE dynamic_checks ADD COLUMN lease_until TEXT;

CREATE TRIGGER dynamic_checks_final_is_final BEFORE UPDATE ON dynamic_checks
    FOR EACH ROW WHEN OLD.state IN ('done', 'refused', 'failed')
    BEGIN SELECT RAISE(ABORT, 'a dynamic check in a final state does not change'); END;
