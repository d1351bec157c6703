// Shared by the endgame learning tests: trains a model from endgame starts
// through the run-time API (train_model, an SQLite file, load_model) and
// measures it against the database built in memory.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "engine/model.h"
#include "engine/registry.h"
#include "engine/training.h"
#include "games/checkers/endgame_eval.h"
#include "store/models.h"
#include "tests/scratch_dir.h"

namespace tabula::checkers::testing {

// The hyper-parameters that learn the 3-piece endgames exactly (README.md,
// "Checkers endgames"): the learner's defaults (alpha 1, gamma 0.9, epsilon 1
// down to 0.1) with a Q(lambda) backup of 0.7, one thread.
inline EndgameEvaluation train_and_evaluate(const std::string& signatures, std::int64_t episodes) {
  tabula::testing::ScratchDir dir("endgame_learning");
  auto game = make_game("checkers", {{"start", "endgame:" + signatures}});
  EXPECT_TRUE(game.ok()) << game.error();
  TrainOptions options;
  options.model = "endgame";
  options.episodes = episodes;
  options.checkpoint_every = episodes;
  options.checkpoint_seconds = 0;  // one checkpoint, at the end
  options.learner.lambda = 0.7;
  const auto start = std::chrono::steady_clock::now();
  const std::string url = dir.file("tabula.db");
  auto sink = store::TrainingStore::open(url);
  EXPECT_TRUE(sink.ok()) << sink.error();
  auto report = train_model(**game, options, **sink);
  EXPECT_TRUE(report.ok()) << report.error();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  auto model = load_model(*(*sink)->models(), options.model, **game);
  EXPECT_TRUE(model.ok()) << model.error();
  auto signature_list = parse_signatures(signatures);
  int pieces = 0;
  for (const Signature& s : *signature_list) pieces = std::max(pieces, s.pieces());
  EndgameBuildOptions build;
  build.max_pieces = pieces;
  auto solved = build_endgame(build);
  EXPECT_TRUE(solved.ok());
  const auto db = EndgameDb::from_solved(*solved, pieces);
  const EndgameEvaluation e = evaluate_against_endgame_db(**game, **model, *db, *signature_list);
  std::printf(
      "%s: %lld episodes in %.1f s; %lld positions, value kept %lld, sign agrees %lld, "
      "fastest wins %lld of %lld\n",
      signatures.c_str(), static_cast<long long>(episodes), seconds,
      static_cast<long long>(e.positions), static_cast<long long>(e.value_kept),
      static_cast<long long>(e.sign_agrees), static_cast<long long>(e.fastest_wins),
      static_cast<long long>(e.won));
  return e;
}

}  // namespace tabula::checkers::testing
