// `tabula train --role learner|worker`: distributed self-play training
// (engine/distributed_training.h) behind the same command. cmd_train.cc adds
// the flags and hands the run over; the learner takes the value learner's
// flags as `--learner ntuple` does (cmd_train_learned.h), a worker only --db
// and --model (and --refresh-games): the rest is the learner's run.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "clients/cli/cmd_train_learned.h"
#include "engine/distributed_training.h"
#include "engine/training.h"

namespace tabula::cli {

struct DistributedFlags {
  std::string role;  // "", "learner" or "worker"
  std::int64_t max_staleness = 2;
  std::int64_t refresh_games = 20;
  std::int64_t publish_every = kDefaultPublishEvery;
  bool workers_learn = true;
  std::string worker_name;  // "": host:pid
};

// Adds --role, --max-staleness, --refresh-games, --publish-every,
// --workers-learn and --worker-name.
std::shared_ptr<DistributedFlags> add_distributed_flags(CLI::App& command);

// The learner: prints its summary (JSON with `json`); `stop` publishes what it
// has learned and ends the run (exit 1: the same command resumes it).
void run_distributed_learner(const CLI::App& command, const DistributedFlags& distributed,
                             const ValueTrainFlags& flags, const std::string& game,
                             const std::vector<std::string>& params, const TrainOptions& train,
                             const std::string& db, bool json, const std::atomic<bool>* stop);

// A worker: plays until the learner's run ends (exit 0) or `stop` (exit 0).
void run_distributed_worker(const CLI::App& command, const DistributedFlags& distributed,
                            const std::string& model, const std::string& db, bool json,
                            const std::atomic<bool>* stop);

}  // namespace tabula::cli
