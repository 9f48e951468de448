-- The experiment database's schema as coham 0.1 shipped it: the SQL of each migration,
-- copied from python/coham/experiment/schema.py before the tables were declared once
-- (tests/test_experiment_schema.py). Databases made with it exist; the declaration must
-- make the same tables, and a database made from this must open and migrate. Never edit.

-- migration 1
CREATE TABLE subject (
    id          INTEGER PRIMARY KEY,
    code        TEXT NOT NULL UNIQUE CHECK (length(code) BETWEEN 1 AND 32),
    notes       TEXT NOT NULL DEFAULT ''
);
CREATE TABLE session (
    id          INTEGER PRIMARY KEY,
    subject_id  INTEGER NOT NULL REFERENCES subject(id),
    day         TEXT NOT NULL CHECK (length(day) BETWEEN 1 AND 16),
    simulator   TEXT NOT NULL CHECK (simulator IN ('dome', 'centrifuge')),
    aborted     INTEGER NOT NULL DEFAULT 0 CHECK (aborted IN (0, 1)),
    aborted_after_round INTEGER,
    UNIQUE (subject_id, day, simulator)
);
CREATE TABLE round (
    id          INTEGER PRIMARY KEY,
    session_id  INTEGER NOT NULL REFERENCES session(id),
    number      INTEGER NOT NULL CHECK (number >= 1),
    condition   TEXT NOT NULL CHECK (condition IN ('rm', 'coham', 'dome')),
    comparison  TEXT CHECK (comparison IN ('R1', 'R2')),
    flown       INTEGER NOT NULL DEFAULT 1 CHECK (flown IN (0, 1)),
    run_path    TEXT,
    UNIQUE (session_id, number)
);
CREATE TABLE misc (
    round_id    INTEGER NOT NULL REFERENCES round(id),
    point       TEXT NOT NULL CHECK (point IN ('A', 'B')),
    score       INTEGER NOT NULL CHECK (score BETWEEN 0 AND 10),
    PRIMARY KEY (round_id, point)
);
CREATE TABLE aws (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    condition   TEXT NOT NULL CHECK (condition IN ('rm', 'coham')),
    metric      TEXT NOT NULL CHECK (metric IN ('sickness', 'dizziness', 'bearability')),
    score       INTEGER NOT NULL CHECK (score BETWEEN 0 AND 5),
    PRIMARY KEY (session_id, comparison, condition, metric)
);
CREATE TABLE pbws (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    category    TEXT NOT NULL CHECK (category IN ('sickness', 'dizziness', 'bearability', 'comfort')),
    choice      TEXT NOT NULL CHECK (choice IN ('first', 'second', 'neither')),
    PRIMARY KEY (session_id, comparison, category)
);
CREATE TABLE alac (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    condition   TEXT NOT NULL CHECK (condition IN ('rm', 'coham')),
    score       INTEGER NOT NULL CHECK (score BETWEEN 0 AND 5),
    PRIMARY KEY (session_id, comparison, condition)
);
CREATE TABLE ams (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    experienced TEXT NOT NULL CHECK (experienced IN ('none', 'first', 'second', 'both')),
    forward     TEXT NOT NULL CHECK (forward IN ('none', '0-5', '5-10', '>10')),
    backward    TEXT NOT NULL CHECK (backward IN ('none', '0-5', '5-10', '>10')),
    "left"      TEXT NOT NULL CHECK ("left" IN ('none', '0-5', '5-10', '>10')),
    "right"     TEXT NOT NULL CHECK ("right" IN ('none', '0-5', '5-10', '>10')),
    PRIMARY KEY (session_id, comparison)
);
CREATE TABLE preference (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    choice      TEXT NOT NULL CHECK (choice IN ('first', 'second', 'none')),
    PRIMARY KEY (session_id, comparison)
);
CREATE TABLE comment (
    id          INTEGER PRIMARY KEY,
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT CHECK (comparison IN ('R1', 'R2')),
    text        TEXT NOT NULL
);

-- migration 2
DELETE FROM comment WHERE id NOT IN (
    SELECT MIN(id) FROM comment GROUP BY session_id, comparison, text
);
CREATE UNIQUE INDEX comment_identity ON comment (session_id, COALESCE(comparison, ''), text);

-- migration 3
CREATE TABLE tilt_trial (
    subject_id  INTEGER NOT NULL REFERENCES subject(id),
    session     TEXT NOT NULL CHECK (length(session) BETWEEN 1 AND 16),
    trial       INTEGER NOT NULL CHECK (trial BETWEEN 1 AND 9999),
    condition   TEXT NOT NULL CHECK (length(condition) BETWEEN 1 AND 32),
    axis        TEXT NOT NULL CHECK (axis IN ('pitch', 'roll')),
    g_level_g   REAL NOT NULL CHECK (g_level_g BETWEEN 1 AND 15),
    direction   INTEGER NOT NULL CHECK (direction IN (-1, 1)),
    tilt_rate_deg_s REAL NOT NULL CHECK (tilt_rate_deg_s BETWEEN 0 AND 90),
    max_tilt_deg    REAL NOT NULL CHECK (max_tilt_deg BETWEEN 0 AND 90),
    response_time_s REAL CHECK (response_time_s IS NULL OR response_time_s >= 0),
    detected    INTEGER NOT NULL CHECK (detected IN (0, 1)),
    reported_direction INTEGER NOT NULL CHECK (reported_direction IN (-1, 0, 1)),
    CHECK ((tilt_rate_deg_s = 0) = (max_tilt_deg = 0)),
    CHECK ((detected = 1) = (response_time_s IS NOT NULL)),
    CHECK ((detected = 1) = (reported_direction != 0)),
    PRIMARY KEY (subject_id, session, trial)
);

-- migration 4
PRAGMA legacy_alter_table = ON;
ALTER TABLE round RENAME TO round_v3;
CREATE TABLE round (
    id          INTEGER PRIMARY KEY,
    session_id  INTEGER NOT NULL REFERENCES session(id),
    number      INTEGER NOT NULL CHECK (number >= 1),
    condition   TEXT NOT NULL CHECK (condition IN ('rm', 'coham', 'smooth', 'predictive', 'dome')),
    comparison  TEXT CHECK (comparison IN ('R1', 'R2')),
    flown       INTEGER NOT NULL DEFAULT 1 CHECK (flown IN (0, 1)),
    run_path    TEXT,
    UNIQUE (session_id, number)
);
INSERT INTO round SELECT * FROM round_v3;
DROP TABLE round_v3;
ALTER TABLE aws RENAME TO aws_v3;
CREATE TABLE aws (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    condition   TEXT NOT NULL CHECK (condition IN ('rm', 'coham', 'smooth', 'predictive')),
    metric      TEXT NOT NULL CHECK (metric IN ('sickness', 'dizziness', 'bearability')),
    score       INTEGER NOT NULL CHECK (score BETWEEN 0 AND 5),
    PRIMARY KEY (session_id, comparison, condition, metric)
);
INSERT INTO aws SELECT * FROM aws_v3;
DROP TABLE aws_v3;
ALTER TABLE alac RENAME TO alac_v3;
CREATE TABLE alac (
    session_id  INTEGER NOT NULL REFERENCES session(id),
    comparison  TEXT NOT NULL CHECK (comparison IN ('R1', 'R2')),
    condition   TEXT NOT NULL CHECK (condition IN ('rm', 'coham', 'smooth', 'predictive')),
    score       INTEGER NOT NULL CHECK (score BETWEEN 0 AND 5),
    PRIMARY KEY (session_id, comparison, condition)
);
INSERT INTO alac SELECT * FROM alac_v3;
DROP TABLE alac_v3;
PRAGMA legacy_alter_table = OFF;
