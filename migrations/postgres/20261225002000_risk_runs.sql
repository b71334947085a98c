-- Tornado risk runs (issue 19, `docs/risk.md`): a Monte Carlo job asked for
-- over HTTP and run by one instance. `inputs` is the canonical JSON of
-- everything the run takes (the request, the full RiskConfig, the
-- DecisionConfig, the SPC record's SHA-256, the line's and rolling stock's
-- stored versions), so that the CLI reproduces it bit for bit.
--
-- Claiming is one conditional UPDATE over `FOR UPDATE SKIP LOCKED`: a run
-- is taken when it is queued, or running with `lease_until` in the past
-- (its instance was killed or cut off), so of several instances on one
-- database exactly one takes it; `owner` names the instance holding the
-- lease and every later change is conditional on it. `attempts` counts the
-- claims. A run in a final state (done, failed) does not change.
CREATE TABLE risk_runs (
    id              UUID PRIMARY KEY,
    state           TEXT NOT NULL CHECK (state IN ('queued', 'running', 'done', 'failed')),
    inputs          TEXT NOT NULL,
    tornadoes       BIGINT NOT NULL,
    tornadoes_done  BIGINT NOT NULL,
    owner           TEXT,
    lease_until     TIMESTAMPTZ,
    attempts        INTEGER NOT NULL,
    result          TEXT,
    sections_csv    TEXT,
    error           TEXT,
    created_by      UUID NOT NULL,
    created_at      TIMESTAMPTZ NOT NULL,
    updated_at      TIMESTAMPTZ NOT NULL
);
CREATE INDEX risk_runs_claimable ON risk_runs (state, created_at);

CREATE FUNCTION risk_run_final_is_final() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    RAISE EXCEPTION 'a risk run in a final state does not change'
        USING ERRCODE = 'restrict_violation';
END;
$$;
CREATE TRIGGER risk_runs_final_is_final BEFORE UPDATE ON risk_runs
    FOR EACH ROW WHEN (OLD.state IN ('done', 'failed'))
    EXECUTE FUNCTION risk_run_final_is_final();
