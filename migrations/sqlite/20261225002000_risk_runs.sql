-- Tornado risk runs (issue 19, `docs/risk.md`): a Monte Carlo job asked for
-- over HTTP and run by one instance. `inputs` is the canonical JSON of
-- everything the run takes (the request, the full RiskConfig, the
-- DecisionConfig, the SPC record's SHA-256, the line's and rolling stock's
-- stored versions), so that the CLI reproduces it bit for bit.
--
-- Claiming is a compare-and-set in one write transaction: a run is taken
-- when it is queued, or running with `lease_until` in the past (its
-- instance was killed or cut off); `owner` names the instance holding the
-- lease and every later change is conditional on it. `attempts` counts the
-- claims. A run in a final state (done, failed) does not change.
CREATE TABLE risk_runs (
    id              TEXT PRIMARY KEY NOT NULL,
    state           TEXT NOT NULL CHECK (state IN ('queued', 'running', 'done', 'failed')),
    inputs          TEXT NOT NULL,
    tornadoes       INTEGER NOT NULL,
    tornadoes_done  INTEGER NOT NULL,
    owner           TEXT,
    lease_until     TEXT,
    attempts        INTEGER NOT NULL,
    result          TEXT,
    sections_csv    TEXT,
    error           TEXT,
    created_by      TEXT NOT NULL,
    created_at      TEXT NOT NULL,
    updated_at      TEXT NOT NULL
);
CREATE INDEX risk_runs_claimable ON risk_runs (state, created_at);
CREATE TRIGGER risk_runs_final_is_final BEFORE UPDATE ON risk_runs
    FOR EACH ROW WHEN OLD.state IN ('done', 'failed')
    BEGIN SELECT RAISE(ABORT, 'a risk run in a final state does not change'); END;
