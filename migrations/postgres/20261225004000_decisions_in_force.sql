-- The decisions a pass of the lost-vortex watch starts from (issue 13):
-- recommendations and escalations by the end of their window, so that
-- "in force at t" (window_end IS NULL OR window_end > t) is a range of this
-- index rather than a scan of every decision ever stored.
CREATE INDEX decisions_in_force ON decisions (window_end)
    WHERE kind IN ('recommendation', 'escalation');
