-- Mirror of migrations/sqlite/20261213000005_sortable_times.sql, which
-- rewrites SQLite's text times into one fixed width so that they compare in
-- time order. PostgreSQL stores them as TIMESTAMPTZ, which compares as
-- instants already: nothing to change. The version exists so that both
-- databases hold the same migration history.
SELECT 1;
