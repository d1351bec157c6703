// The learner's tables as the tabula before the one migration list (store/
// migrations.cc) wrote them into SQLite files (its data/schema.sql at version
// 2: ISO 8601 text times), for the tests that upgrade such a file: the input
// is what that tabula made, not what today's store would make.
#pragma once

namespace tabula::testing {

inline constexpr const char* kPreStoreLearnerTables = R"sql(
  CREATE TABLE models (id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, game TEXT NOT NULL,
    game_params TEXT NOT NULL DEFAULT '{}', hyperparams TEXT NOT NULL DEFAULT '{}',
    episodes INTEGER NOT NULL DEFAULT 0, states INTEGER NOT NULL DEFAULT 0,
    entries INTEGER NOT NULL DEFAULT 0, created_at TEXT NOT NULL, updated_at TEXT NOT NULL);
  CREATE TABLE q_values (model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
    state BLOB NOT NULL, move INTEGER NOT NULL, q REAL NOT NULL, visits INTEGER NOT NULL,
    state_hash INTEGER NOT NULL, PRIMARY KEY (model_id, state, move)) WITHOUT ROWID;
  CREATE TABLE training_runs (id INTEGER PRIMARY KEY, model_id INTEGER NOT NULL
    REFERENCES models(id) ON DELETE CASCADE, started_at TEXT NOT NULL, ended_at TEXT,
    episodes_start INTEGER NOT NULL, episodes INTEGER NOT NULL DEFAULT 0, seed INTEGER NOT NULL,
    threads INTEGER NOT NULL, opponent TEXT NOT NULL, status TEXT NOT NULL,
    metrics TEXT NOT NULL DEFAULT '[]');
  CREATE INDEX training_runs_by_model ON training_runs(model_id);
  CREATE TABLE value_checkpoints (model_id INTEGER NOT NULL REFERENCES models(id)
    ON DELETE CASCADE, games INTEGER NOT NULL, seconds REAL NOT NULL, weights BLOB NOT NULL,
    evaluation TEXT NOT NULL DEFAULT '{}', created_at TEXT NOT NULL,
    PRIMARY KEY (model_id, games)) WITHOUT ROWID;
  PRAGMA application_id = 1413562956;  -- "TABL"
)sql";

}  // namespace tabula::testing
