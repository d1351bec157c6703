-- Tabula database schema, version 2 (engine/store.h: Store::kSchemaVersion).
-- Embedded into the binary at build time (engine/CMakeLists.txt); engine/store.cc
-- runs it on a new file and then sets PRAGMA user_version and application_id.

-- One learned model: a Q-table for one game with fixed parameters.
CREATE TABLE models (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  game TEXT NOT NULL,
  game_params TEXT NOT NULL DEFAULT '{}',  -- JSON object; play/resume need the same
  hyperparams TEXT NOT NULL DEFAULT '{}',  -- JSON object of the learner's settings
  episodes INTEGER NOT NULL DEFAULT 0,     -- episodes trained, as of the last checkpoint
  states INTEGER NOT NULL DEFAULT 0,       -- rows of the Q-table
  entries INTEGER NOT NULL DEFAULT 0,      -- (state, move) entries in q_values
  created_at TEXT NOT NULL,                -- ISO 8601 UTC
  updated_at TEXT NOT NULL
);

-- The Q-table. `state` is the game's exact canonical key (symmetries folded),
-- `move` a dense move number in the canonical frame. `state_hash` is the game's
-- 64-bit Zobrist hash of that state, kept so a table loads without the rules.
CREATE TABLE q_values (
  model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
  state BLOB NOT NULL,
  move INTEGER NOT NULL,
  q REAL NOT NULL,
  visits INTEGER NOT NULL,
  state_hash INTEGER NOT NULL,
  PRIMARY KEY (model_id, state, move)
) WITHOUT ROWID;

-- A value model's opening book (engine/opening_book.h), built by the search of
-- its checkpoint at `games` (`tabula book build`); played by that checkpoint.
-- (Schema version 3; IF NOT EXISTS because the same text migrates version 2.)
CREATE TABLE IF NOT EXISTS value_books (
  model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
  games INTEGER NOT NULL,       -- the checkpoint whose search built it
  positions INTEGER NOT NULL,   -- entries in the book
  book BLOB NOT NULL,           -- OpeningBook::serialize()
  created_at TEXT NOT NULL,
  PRIMARY KEY (model_id, games)
) WITHOUT ROWID;

-- One `tabula train` invocation on a model.
CREATE TABLE training_runs (
  id INTEGER PRIMARY KEY,
  model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
  started_at TEXT NOT NULL,
  ended_at TEXT,                       -- the last checkpoint
  episodes_start INTEGER NOT NULL,     -- the model's episodes when the run began
  episodes INTEGER NOT NULL DEFAULT 0, -- episodes this run trained, as of its last checkpoint
  seed INTEGER NOT NULL,
  threads INTEGER NOT NULL,
  opponent TEXT NOT NULL,
  status TEXT NOT NULL,                -- running, finished, interrupted
  metrics TEXT NOT NULL DEFAULT '[]'   -- JSON array: one object per checkpoint
);
CREATE INDEX training_runs_by_model ON training_runs(model_id);

-- The weights of a learned value function (engine/ntuple.h), one row per
-- checkpoint, every checkpoint kept: each is playable as NAME@GAMES. The
-- newest row is the model. `evaluation` holds the checkpoint's matches against
-- the fixed opponents (JSON, engine/value_training.h): the learning curve.
-- (Schema version 2; IF NOT EXISTS because the same text migrates version 1.)
CREATE TABLE IF NOT EXISTS value_checkpoints (
  model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
  games INTEGER NOT NULL,                 -- self-play games learned when saved
  seconds REAL NOT NULL,                  -- training time up to here (wall clock)
  weights BLOB NOT NULL,                  -- NTupleNetwork::serialize()
  evaluation TEXT NOT NULL DEFAULT '{}',  -- JSON object of match results, '{}' until measured
  created_at TEXT NOT NULL,
  PRIMARY KEY (model_id, games)
) WITHOUT ROWID;
