-- Every version of every master-data document (lines, rolling stock), kept
-- forever, addressed by the SHA-256 of its RFC 8785 canonical JSON. A decision
-- names the versions it used.
CREATE TABLE master_data (
    kind          TEXT NOT NULL CHECK (kind IN ('line', 'rolling_stock')),
    id            TEXT NOT NULL,
    version       INTEGER NOT NULL CHECK (version >= 1),
    content_hash  TEXT NOT NULL,
    body          TEXT NOT NULL,
    created_at    TEXT NOT NULL,
    created_by    TEXT NOT NULL,
    PRIMARY KEY (kind, id, version)
);
CREATE INDEX master_data_by_hash ON master_data (kind, id, content_hash);

-- Which line owns each section now (section ids are unique over the network).
CREATE TABLE section_owner (
    section_id  TEXT PRIMARY KEY NOT NULL,
    line_id     TEXT NOT NULL
);
CREATE INDEX section_owner_by_line ON section_owner (line_id);
