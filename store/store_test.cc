// The store as a user meets it, through the real `tabula` binary and real
// databases (a SQLite file; a PostgreSQL database on the server the tests
// start): a run killed with SIGKILL leaves a database that passes its
// integrity check and resumes; SIGINT checkpoints; a checkpoint that meets a
// full disk is a clear error and the previous one stays; missing, corrupt,
// foreign, newer-schema and read-only files, foreign and newer PostgreSQL
// databases, and a server that does not answer give a one-line error naming
// the database, exit code 1, and leave it as it was.
#include <libpq-fe.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include <nlohmann/json.hpp>

#include "engine/ntuple.h"
#include "store/database.h"
#include "store/migrations.h"
#include "store/models.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula {
namespace {

namespace fs = std::filesystem;
using store::Backend;
using testing::run_process;
using testing::tabula_binary;
using testing::TestDatabase;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// `tabula` started in the background (stdout to `out`, stderr to `err`), its
// files limited to `file_limit` bytes (`ulimit -f`: a write past it fails with
// EFBIG, as a write to a full disk fails with ENOSPC; SIGXFSZ is ignored, as a
// shell's `trap '' XFSZ` does).
pid_t spawn_tabula(const std::vector<std::string>& args, const std::string& out = "/dev/null",
                   const std::string& err = "/dev/null", rlim_t file_limit = RLIM_INFINITY) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    const std::string binary = tabula_binary();
    argv.push_back(const_cast<char*>(binary.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (FILE* file = std::fopen(err.c_str(), "w")) dup2(fileno(file), STDERR_FILENO);
    if (FILE* file = std::fopen(out.c_str(), "w")) dup2(fileno(file), STDOUT_FILENO);
    if (file_limit != RLIM_INFINITY) {
      signal(SIGXFSZ, SIG_IGN);
      const rlimit limit{file_limit, file_limit};
      setrlimit(RLIMIT_FSIZE, &limit);
    }
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Sends `sig` to `pid` and waits for it to end; its wait status.
int signal_and_wait(pid_t pid, int sig) {
  if (kill(pid, sig) != 0) {
    ADD_FAILURE() << "cannot send signal " << sig << " to " << pid;
    return 0;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

std::int64_t checkpointed_episodes(const std::string& db, const std::string& model) {
  // PostgreSQL is watched on one connection (a new one per look would take
  // longer than the intervals measured); a SQLite file is opened anew each time.
  static std::map<std::string, std::shared_ptr<store::ModelLibrary>> watched;
  std::shared_ptr<store::ModelLibrary> models;
  if (db.rfind("postgresql:", 0) == 0) models = watched[db];
  if (!models) {
    auto opened = store::ModelLibrary::open(db);
    if (!opened) return 0;
    models = *opened;
    if (db.rfind("postgresql:", 0) == 0) watched[db] = models;
  }
  auto info = models->find_model(model);
  return info && *info ? (*info)->episodes : 0;
}

// The newest checkpoint of value model `model` in `db`.
std::optional<ValueCheckpoint> newest_checkpoint(const std::string& db, const std::string& model,
                                                 ModelInfo* info = nullptr) {
  auto models = store::ModelLibrary::open(db);
  EXPECT_TRUE(models.ok()) << models.error();
  if (!models) return std::nullopt;
  auto found = require_model(**models, model);
  EXPECT_TRUE(found.ok()) << found.error();
  if (!found) return std::nullopt;
  if (info) *info = *found;
  auto checkpoint = (*models)->load_value_checkpoint(found->id, std::nullopt);
  EXPECT_TRUE(checkpoint.ok()) << checkpoint.error();
  return checkpoint ? *checkpoint : std::nullopt;
}

// Waits (at most 30 s) until the model has a checkpoint.
bool wait_for_checkpoint(const std::string& db, const std::string& model) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    if (checkpointed_episodes(db, model) > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string integrity_check(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  std::string result = "(no answer)";
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW) {
    result = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return result;
}

// `tabula db check DB` said everything is in order.
void expect_db_check_ok(const std::string& db) {
  const auto checked = run_process(tabula_binary(), {"db", "check", db});
  EXPECT_EQ(checked.exit_code, 0) << checked.out << checked.err;
}

void exec_sql(const std::string& path, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

class StoreTest : public ::testing::Test {
 protected:
  virtual Backend backend() const { return Backend::kSqlite; }
  std::string path(const std::string& name) const { return dir_.file(name); }
  // A new database of the test's backend; `name` is its file on SQLite.
  std::string database(const std::string& name) {
    databases_.push_back(std::make_unique<TestDatabase>(backend(), dir_, name));
    return databases_.back()->url();
  }
  const TestDatabase& of(const std::string& url) const {
    for (const auto& db : databases_) {
      if (db->url() == url) return *db;
    }
    throw std::logic_error("no test database " + url);
  }
  // The backend's integrity check of a database made by database().
  std::string integrity(const std::string& url) const { return of(url).integrity(); }

  std::vector<std::string> train_args(const std::string& db, std::int64_t episodes) const {
    return {"train",
            "--game",
            "tictactoe",
            "--model",
            "m",
            "--db",
            db,
            "--episodes",
            std::to_string(episodes),
            "--checkpoint-every",
            "1024",
            "--seed",
            "5"};
  }

  // `tabula train` of the n-tuple checkers model v in `db` to `games` games,
  // a checkpoint every 100, without matches.
  std::vector<std::string> value_train_args(const std::string& db, std::int64_t games) const {
    return {"train",
            "--game",
            "checkers",
            "--learner",
            "ntuple",
            "--model",
            "v",
            "--episodes",
            std::to_string(games),
            "--checkpoint-every",
            "100",
            "--eval-pairs",
            "0",
            "--seed",
            "3",
            "--db",
            db};
  }

  // Model m in `db` stands at `saved` episodes with its table and counters from
  // one transaction, and train_args() resumes from there.
  void expect_whole_checkpoint_that_resumes(const std::string& db, std::int64_t saved) {
    {
      auto models = store::ModelLibrary::open(db);
      ASSERT_TRUE(models.ok()) << models.error();
      auto info = require_model(**models, "m");
      ASSERT_TRUE(info.ok());
      EXPECT_EQ(info->episodes, saved);
      QTable table;
      ASSERT_TRUE((*models)->load_table(info->id, table).ok());
      EXPECT_EQ(table.num_entries(), info->entries);
    }
    auto args = train_args(db, saved + 4096);
    args.push_back("--json");
    const auto resumed = run_process(tabula_binary(), args);
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    const auto report = nlohmann::json::parse(resumed.out);
    EXPECT_EQ(report["resumed"], true);
    EXPECT_EQ(report["episodes_before"], saved);
    EXPECT_EQ(report["episodes"], saved + 4096);
    EXPECT_EQ(integrity(db), "ok");
    expect_db_check_ok(db);
  }

  // The newest checkpoint of v in `db` is a whole one: at a checkpoint's games,
  // the model's counters from the same transaction, weights that read.
  void expect_whole_value_checkpoint(const std::string& db) {
    ModelInfo model;
    const auto checkpoint = newest_checkpoint(db, "v", &model);
    ASSERT_TRUE(checkpoint.has_value());
    EXPECT_EQ(checkpoint->games % 100, 0);
    EXPECT_EQ(checkpoint->games, model.episodes);
    EXPECT_TRUE(NTupleNetwork::deserialize(checkpoint->weights).ok());
  }

  // value_train_args() resumes v from its newest checkpoint.
  void expect_value_training_resumes(const std::string& db) {
    const std::int64_t saved = checkpointed_episodes(db, "v");
    auto resumed_args = value_train_args(db, saved + 100);
    resumed_args.push_back("--json");
    const auto resumed = run_process(tabula_binary(), resumed_args);
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    EXPECT_EQ(nlohmann::json::parse(resumed.out)["episodes_before"], saved);
  }

  // A small trained model in `db`, changed by `sql`, then out of WAL mode so the
  // file alone is the whole database.
  void trained_then(const std::string& db, const std::string& sql) {
    ASSERT_EQ(run_process(tabula_binary(), train_args(db, 1024)).exit_code, 0);
    exec_sql(db, (sql + "; PRAGMA wal_checkpoint(TRUNCATE); PRAGMA journal_mode = DELETE").c_str());
  }

  // Every command that reads or writes `file` fails with one line naming it and
  // `problem`, exit code 1, and leaves it byte for byte as it was.
  void expect_refused(const std::string& file, const std::string& problem) {
    const std::string before = read_bytes(file);
    const std::vector<std::vector<std::string>> commands = {
        train_args(file, 100),
        {"eval", "--game", "tictactoe", "--model", "m", "--db", file, "--games", "10"},
        {"models", "--db", file},
        {"export", "--model", "m", "--db", file}};
    for (const auto& args : commands) {
      const auto r = run_process(tabula_binary(), args);
      EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.err;
      EXPECT_NE(r.err.find(file), std::string::npos) << args[0] << ": " << r.err;
      EXPECT_NE(r.err.find(problem), std::string::npos) << args[0] << ": " << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args[0] << ": " << r.err;
      EXPECT_EQ(read_bytes(file), before) << args[0] << " changed " << file;
      EXPECT_FALSE(fs::exists(file + "-wal")) << args[0];
    }
  }

  tabula::testing::ScratchDir dir_{"tabula_store_"};
  std::vector<std::unique_ptr<TestDatabase>> databases_;
};

// The tests a user meets the same way on both backends.
class StoreOnBothTest : public StoreTest, public ::testing::WithParamInterface<Backend> {
 protected:
  Backend backend() const override { return GetParam(); }
};
INSTANTIATE_TEST_SUITE_P(Backends, StoreOnBothTest, ::testing::ValuesIn(testing::both_backends()),
                         testing::backend_test_name);

TEST_P(StoreOnBothTest, SigkillMidRunLeavesAConsistentDatabaseThatResumes) {
  const std::string db = database("kill.db");
  const pid_t pid = spawn_tabula(train_args(db, 500'000'000));
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_checkpoint(db, "m"));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // well into later rounds
  ASSERT_TRUE(WIFSIGNALED(signal_and_wait(pid, SIGKILL)));

  EXPECT_EQ(integrity(db), "ok");
  const std::int64_t saved = checkpointed_episodes(db, "m");
  EXPECT_GT(saved, 0);
  EXPECT_EQ(saved % 1024, 0);  // a checkpoint (every 1024 episodes) is all or nothing
  expect_whole_checkpoint_that_resumes(db, saved);
}

// The default checkpoints, by wall time: watched from outside (the file read every
// 5 ms while the run writes it), they come one interval apart; SIGKILL then loses
// at most the work of one interval, the file passes integrity_check, and the same
// command resumes from the last checkpoint.
TEST_P(StoreOnBothTest, SigkillWithTimedCheckpointsLosesAtMostOneInterval) {
  using Clock = std::chrono::steady_clock;
  const std::string db = database("timed.db");
  constexpr double kInterval = 0.25;  // --checkpoint-seconds
  constexpr double kSlack = 0.5;      // a loaded machine's scheduling delays
  const std::vector<std::string> command = {
      "train", "--game",     "tictactoe",  "--model", "m", "--db",
      db,      "--episodes", "2000000000", "--seed",  "3", "--checkpoint-seconds",
      "0.25",  "--json"};
  const auto start = Clock::now();
  const pid_t pid = spawn_tabula(command);
  ASSERT_GT(pid, 0);
  const auto since_start = [&] {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  // When each checkpoint was first seen, and its episodes.
  std::vector<std::pair<double, std::int64_t>> seen;
  while (seen.size() < 4 && since_start() < 60) {
    const std::int64_t episodes = checkpointed_episodes(db, "m");
    if (episodes > 0 && (seen.empty() || episodes != seen.back().second)) {
      seen.emplace_back(since_start(), episodes);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(seen.size(), 4u) << "no checkpoints by time";
  for (std::size_t i = 1; i < seen.size(); ++i) {
    const double gap = seen[i].first - seen[i - 1].first;
    EXPECT_GT(gap, kInterval - 0.05) << "checkpoint " << i;  // less only by the polling
    EXPECT_LT(gap, kInterval + kSlack) << "checkpoint " << i;
    EXPECT_GT(seen[i].second, seen[i - 1].second);
  }
  // Kill it most of an interval after the last checkpoint seen.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const double killed_at = since_start();
  ASSERT_TRUE(WIFSIGNALED(signal_and_wait(pid, SIGKILL)));

  EXPECT_EQ(integrity(db), "ok");
  const std::int64_t saved = checkpointed_episodes(db, "m");
  EXPECT_GE(saved, seen.back().second);
  EXPECT_EQ(saved % 4096, 0);  // a whole round: a checkpoint is all or nothing
  // The work lost: from the last checkpoint (the last one seen, or one after it)
  // to the kill.
  const double last_saved = saved == seen.back().second ? seen.back().first : killed_at;
  EXPECT_LT(killed_at - last_saved, kInterval + kSlack);

  // The same command resumes there: run it until it has saved once more, then
  // stop it with SIGINT, which reports the run.
  const std::string report_file = path("resumed.json");
  const pid_t again = spawn_tabula(command, report_file);
  ASSERT_GT(again, 0);
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  while (checkpointed_episodes(db, "m") == saved && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const int status = signal_and_wait(again, SIGINT);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);  // interrupted
  const auto report = nlohmann::json::parse(read_bytes(report_file));
  EXPECT_EQ(report["resumed"], true);
  EXPECT_EQ(report["episodes_before"], saved);
  EXPECT_GT(report["episodes"].get<std::int64_t>(), saved);
  EXPECT_EQ(integrity(db), "ok");
  // Both runs are recorded: the killed one as of its last checkpoint.
  auto models = store::ModelLibrary::open(db);
  ASSERT_TRUE(models.ok()) << models.error();
  auto model = require_model(**models, "m");
  ASSERT_TRUE(model.ok()) << model.error();
  auto runs = (*models)->list_runs(model->id);
  ASSERT_TRUE(runs.ok()) << runs.error();
  ASSERT_EQ(runs->size(), 2u);
  EXPECT_EQ((*runs)[0].status, RunStatus::kRunning);  // it never got to say otherwise
  EXPECT_EQ((*runs)[0].episodes_start, 0);
  EXPECT_EQ((*runs)[0].episodes, saved);
  EXPECT_EQ((*runs)[1].status, RunStatus::kInterrupted);
  EXPECT_EQ((*runs)[1].episodes_start, saved);
  EXPECT_EQ((*runs)[1].episodes_start + (*runs)[1].episodes, report["episodes"]);
}

// The value learner (`--learner ntuple`): killed after a checkpoint, the same
// command resumes from it and ends with the weights of a run never killed (on
// SQLite, for both backends: the weights do not depend on where they are kept).
TEST_P(StoreOnBothTest, SigkillDuringValueLearningResumesToTheUninterruptedWeights) {
  const auto args = [&](const std::string& db) {
    return std::vector<std::string>{"train",    "--game",
                                    "checkers", "--learner",
                                    "ntuple",   "--model",
                                    "v",        "--episodes",
                                    "6000",     "--checkpoint-every",
                                    "100",      "--eval-pairs",
                                    "0",        "--seed",
                                    "3",        "--db",
                                    db};
  };
  const std::string db = database("kill.db");
  const pid_t pid = spawn_tabula(args(db));
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_checkpoint(db, "v"));
  ASSERT_TRUE(WIFSIGNALED(signal_and_wait(pid, SIGKILL)));
  EXPECT_EQ(integrity(db), "ok");
  const std::int64_t saved = checkpointed_episodes(db, "v");
  EXPECT_EQ(saved % 100, 0);
  EXPECT_LT(saved, 6000);
  const auto resumed = run_process(tabula_binary(), [&] {
    auto a = args(db);
    a.push_back("--json");
    return a;
  }());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const auto report = nlohmann::json::parse(resumed.out);
  EXPECT_EQ(report["resumed"], true);
  EXPECT_EQ(report["episodes_before"], saved);
  EXPECT_EQ(report["episodes"], 6000);
  const std::string straight = path("straight.db");
  ASSERT_EQ(run_process(tabula_binary(), args(straight)).exit_code, 0);
  const auto newest_weights = [](const std::string& url) {
    const auto checkpoint = newest_checkpoint(url, "v");
    return checkpoint ? checkpoint->weights : std::string();
  };
  EXPECT_EQ(newest_weights(db), newest_weights(straight));
  EXPECT_FALSE(newest_weights(db).empty());
}

// Whether the write-ahead log `wal` ends in a transaction that was never
// committed: its last frame of the current generation (the header's salts) is
// not a commit frame (a commit frame records the database size;
// sqlite.org/fileformat2.html#walformat).
bool wal_ends_mid_transaction(const std::string& wal) {
  const std::string bytes = read_bytes(wal);
  const auto word = [&](std::size_t at) {
    const auto b = [&](std::size_t i) {
      return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + i]));
    };
    return b(0) << 24 | b(1) << 16 | b(2) << 8 | b(3);
  };
  if (bytes.size() < 32) return false;
  const std::size_t page_size = word(8);
  bool last_commits = true;
  for (std::size_t at = 32; at + 24 + page_size <= bytes.size(); at += 24 + page_size) {
    if (word(at + 8) != word(16) || word(at + 12) != word(20)) break;  // an older generation
    last_commits = word(at + 4) != 0;
  }
  return !last_commits;
}

// SIGKILL while a checkpoint is being written (the n-tuple learner writes 1.2 MB
// of weights per checkpoint; the test kills when the write-ahead log has grown
// by a quarter of that, and reads the log to make sure the kill did land inside
// a transaction): the
// file passes integrity_check, the newest checkpoint is a whole one, and the same
// command resumes from it.
TEST_F(StoreTest, SigkillInTheMiddleOfAValueCheckpointKeepsTheOneBefore) {
  const std::string db = database("mid.db");
  const auto args = [&](std::int64_t games) { return value_train_args(db, games); };
  ASSERT_EQ(run_process(tabula_binary(), args(200)).exit_code, 0);  // checkpoints to keep
  const std::string wal = db + "-wal";
  int torn = 0;
  for (int attempt = 0; attempt < 8 && torn == 0; ++attempt) {
    const pid_t pid = spawn_tabula(args(1'000'000));
    ASSERT_GT(pid, 0);
    // Past the start of the run (a few pages), into a checkpoint's 300 pages.
    std::error_code error;
    const std::uintmax_t before = fs::exists(wal) ? fs::file_size(wal) : 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      const std::uintmax_t size = fs::file_size(wal, error);
      if (!error && size >= before + 256 * 1024) break;
    }
    ASSERT_TRUE(WIFSIGNALED(signal_and_wait(pid, SIGKILL)));
    if (wal_ends_mid_transaction(wal)) ++torn;

    EXPECT_EQ(integrity(db), "ok");
    expect_whole_value_checkpoint(db);
  }
  EXPECT_GE(torn, 1) << "no kill landed inside a checkpoint's transaction in 8 tries";
  expect_value_training_resumes(db);
}

// The same on PostgreSQL: the kill comes while the server shows tabula's
// session inside a checkpoint's transaction (pg_stat_activity: a transaction
// open, its statement one of the checkpoint's); the server rolls it back, and
// the newest checkpoint is the one before, whole.
TEST_F(StoreTest, SigkillInTheMiddleOfAValueCheckpointOnPostgresKeepsTheOneBefore) {
  const TestDatabase& postgres =
      *databases_.emplace_back(std::make_unique<TestDatabase>(Backend::kPostgres, dir_, "mid"));
  const std::string db = postgres.url();
  ASSERT_EQ(run_process(tabula_binary(), value_train_args(db, 200)).exit_code, 0);
  PGconn* watcher = PQconnectdb(db.c_str());
  ASSERT_EQ(PQstatus(watcher), CONNECTION_OK) << PQerrorMessage(watcher);
  const char* in_checkpoint =
      "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() AND "
      "application_name = 'tabula' AND xact_start IS NOT NULL AND state <> 'idle' AND "
      "(query LIKE 'INSERT INTO value_checkpoints%' OR query LIKE 'UPDATE models%' OR "
      "query LIKE 'UPDATE training_runs%')";
  int torn = 0;
  for (int attempt = 0; attempt < 8 && torn == 0; ++attempt) {
    const pid_t pid = spawn_tabula(value_train_args(db, 1'000'000));
    ASSERT_GT(pid, 0);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    bool seen = false;
    while (!seen && std::chrono::steady_clock::now() < deadline) {
      PGresult* result = PQexec(watcher, in_checkpoint);
      seen =
          PQresultStatus(result) == PGRES_TUPLES_OK && std::string(PQgetvalue(result, 0, 0)) != "0";
      PQclear(result);
    }
    ASSERT_TRUE(WIFSIGNALED(signal_and_wait(pid, SIGKILL)));
    torn += seen;
    EXPECT_EQ(postgres.integrity(), "ok");
    expect_whole_value_checkpoint(db);
  }
  PQfinish(watcher);
  EXPECT_GE(torn, 1) << "no kill came inside a checkpoint's transaction in 8 tries";
  expect_value_training_resumes(db);
}

TEST_P(StoreOnBothTest, SigintCheckpointsAndTheSameCommandContinues) {
  const std::string db = database("int.db");
  const pid_t pid = spawn_tabula(train_args(db, 500'000'000));
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_checkpoint(db, "m"));
  const int status = signal_and_wait(pid, SIGINT);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);  // interrupted: not the requested run
  EXPECT_EQ(of(db).query("SELECT status FROM training_runs"), "interrupted");
  EXPECT_EQ(of(db).query("SELECT episodes FROM training_runs"),
            std::to_string(checkpointed_episodes(db, "m")));
}

// `tabula args` run to its end with its files limited to `bytes` (as
// spawn_tabula); its exit code and standard error.
testing::ProcessResult run_with_file_limit(const std::vector<std::string>& args, rlim_t bytes,
                                           const std::string& err_file) {
  testing::ProcessResult result;
  int status = 0;
  waitpid(spawn_tabula(args, "/dev/null", err_file, bytes), &status, 0);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  result.err = read_bytes(err_file);
  return result;
}

// The count in "keeps the checkpoint at N UNIT" of a failed run's error, or -1.
std::int64_t kept_checkpoint(const std::string& err, const std::string& unit) {
  const std::string words = "keeps the checkpoint at ";
  const auto at = err.find(words);
  if (at == std::string::npos) return -1;
  std::size_t end = 0;
  const std::int64_t count = std::stoll(err.substr(at + words.size()), &end);
  return err.compare(at + words.size() + end, unit.size() + 1, " " + unit) == 0 ? count : -1;
}

// A full disk in the middle of training: the checkpoint that cannot be written
// is a one-line error that says so and where the database stands; the file
// passes integrity_check, holds the previous checkpoint whole, and the same
// command resumes from it once there is room.
TEST_F(StoreTest, AFullDiskDuringACheckpointIsAClearErrorAndKeepsThePreviousOne) {
  const std::string db = database("full.db");
  ASSERT_EQ(run_process(tabula_binary(), train_args(db, 20 * 1024)).exit_code, 0);
  // 128 KiB: room to open the file and start, not for many checkpoints (the
  // write-ahead log grows with each, the file with the table).
  const auto full = run_with_file_limit(train_args(db, 2'000'000), 128 * 1024, path("full.err"));
  EXPECT_EQ(full.exit_code, 1) << full.err;
  EXPECT_EQ(std::count(full.err.begin(), full.err.end(), '\n'), 1) << full.err;
  EXPECT_NE(full.err.find(db), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("not saved: "), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("file size limit"), std::string::npos) << full.err;
  const std::int64_t kept = kept_checkpoint(full.err, "episodes");
  EXPECT_GE(kept, 20 * 1024) << full.err;
  EXPECT_EQ(kept % 1024, 0) << full.err;

  EXPECT_EQ(integrity_check(db), "ok");
  EXPECT_EQ(checkpointed_episodes(db, "m"), kept);
  expect_whole_checkpoint_that_resumes(db, kept);
}

TEST_F(StoreTest, AFullDiskDuringAValueModelCheckpointKeepsThePreviousWeights) {
  const std::string db = database("full.db");
  const auto args = [&](std::int64_t games) { return value_train_args(db, games); };
  ASSERT_EQ(run_process(tabula_binary(), args(200)).exit_code, 0);
  const auto weights = [&] {
    const auto checkpoint = newest_checkpoint(db, "v");
    return checkpoint ? std::make_pair(checkpoint->games, checkpoint->weights)
                      : std::make_pair(std::int64_t{-1}, std::string());
  };
  const auto before = weights();
  ASSERT_EQ(before.first, 200);
  // A checkpoint's weights are more than a megabyte: the next one cannot be written.
  const auto full = run_with_file_limit(args(6000), 512 * 1024, path("full.err"));
  EXPECT_EQ(full.exit_code, 1) << full.err;
  EXPECT_NE(full.err.find("checkpoint at 300 games not saved: "), std::string::npos) << full.err;
  EXPECT_EQ(kept_checkpoint(full.err, "games"), 200) << full.err;
  EXPECT_EQ(integrity_check(db), "ok");
  EXPECT_EQ(weights(), before);
}

TEST_P(StoreOnBothTest, EvalModelsExportAndImportSpeakTheDocumentedShapes) {
  const std::string db = database("shapes.db");
  ASSERT_EQ(run_process(tabula_binary(), train_args(db, 20'000)).exit_code, 0);
  const auto eval =
      run_process(tabula_binary(), {"eval", "--game", "tictactoe", "--model", "m", "--db", db,
                                    "--vs", "random", "--games", "500", "--json"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const auto match = nlohmann::json::parse(eval.out);
  EXPECT_EQ(match["vs"], "random");
  for (const char* seat : {"first", "second"}) {
    EXPECT_EQ(match[seat]["win"].get<int>() + match[seat]["draw"].get<int>() +
                  match[seat]["loss"].get<int>(),
              500)
        << seat;
  }
  const auto optimality = run_process(tabula_binary(), {"eval", "--game", "tictactoe", "--model",
                                                        "m", "--db", db, "--optimality", "--json"});
  ASSERT_EQ(optimality.exit_code, 0) << optimality.err;
  EXPECT_EQ(nlohmann::json::parse(optimality.out)["positions"], 4520);

  // export -> import under another name -> export: the same table.
  const std::string file = path("m.csv");
  ASSERT_EQ(run_process(tabula_binary(),
                        {"export", "--model", "m", "--db", db, "--format", "csv", "-o", file})
                .exit_code,
            0);
  const auto imported =
      run_process(tabula_binary(), {"import", file, "--model", "copy", "--db", db});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  const auto again = run_process(tabula_binary(), {"import", file, "--model", "copy", "--db", db});
  EXPECT_EQ(again.exit_code, 1);  // never overwrites a model
  const auto original = run_process(tabula_binary(), {"export", "--model", "m", "--db", db});
  const auto copy = run_process(tabula_binary(), {"export", "--model", "copy", "--db", db});
  auto a = nlohmann::json::parse(original.out), b = nlohmann::json::parse(copy.out);
  EXPECT_EQ(a["q_values"], b["q_values"]);
  EXPECT_EQ(a["q_values"].size(), 2270u);

  const auto models = run_process(tabula_binary(), {"models", "--db", db, "--json"});
  ASSERT_EQ(models.exit_code, 0) << models.err;
  const auto list = nlohmann::json::parse(models.out);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["name"], "copy");
  EXPECT_EQ(list[1]["entries"], 2270);
  EXPECT_EQ(list[1]["episodes"], 20'000);
}

TEST_F(StoreTest, MissingFileIsAnErrorAndIsNotCreated) {
  const std::string db = path("missing.db");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"models", "--db", db},
        {"eval", "--game", "tictactoe", "--model", "m", "--db", db}}) {
    const auto r = run_process(tabula_binary(), args);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find(db + ": no such database file"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(db));
  }
  const auto r = run_process(tabula_binary(), train_args(path("no/such/dir/x.db"), 10));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
}

TEST_F(StoreTest, EmptyFileIsGivenTheSchemaOnlyWhenOpenedForWriting) {
  const std::string db = path("empty.db");
  std::ofstream(db).close();  // zero bytes: SQLite's empty database
  auto read = store::open_database(db, store::Access::kRead);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().find("empty database"), std::string::npos) << read.error();
  EXPECT_EQ(fs::file_size(db), 0u);
  auto written = store::open_database(db, store::Access::kWrite);
  ASSERT_TRUE(written.ok()) << written.error();
  auto version = (*written)->schema_version();
  ASSERT_TRUE(version.ok());
  EXPECT_EQ(*version, store::kSchemaVersion);
  auto models = store::ModelRepository(**written).list();
  ASSERT_TRUE(models.ok()) << models.error();
  EXPECT_TRUE(models->empty());
}

TEST_F(StoreTest, CorruptFileIsRefusedUntouched) {
  const std::string db = path("corrupt.db");
  std::ofstream(db, std::ios::binary) << std::string(8192, 'x') << "not a database";
  expect_refused(db, "not a SQLite database");
}

TEST_F(StoreTest, DamagedTabulaFileIsRefusedUntouched) {
  const std::string db = path("damaged.db");
  ASSERT_EQ(run_process(tabula_binary(), train_args(db, 2048)).exit_code, 0);
  exec_sql(db, "PRAGMA wal_checkpoint(TRUNCATE)");
  fs::remove(db + "-wal");
  fs::remove(db + "-shm");
  // Overwrite the pages after the first: the header still says SQLite.
  std::string bytes = read_bytes(db);
  ASSERT_GT(bytes.size(), 8192u);
  for (std::size_t i = 4096; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7);
  std::ofstream(db, std::ios::binary | std::ios::trunc) << bytes;
  const std::string before = read_bytes(db);
  const auto r = run_process(tabula_binary(), {"models", "--db", db});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(db), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(read_bytes(db), before);
}

TEST_F(StoreTest, ForeignSqliteFileIsRefusedUntouched) {
  const std::string db = path("foreign.db");
  exec_sql(db,
           "CREATE TABLE photos (id INTEGER PRIMARY KEY, name TEXT); "
           "INSERT INTO photos (name) VALUES ('holiday')");
  expect_refused(db, "not a Tabula database");
}

TEST_F(StoreTest, NewerSchemaIsRefusedUntouched) {
  const std::string db = path("newer.db");
  trained_then(db, "PRAGMA user_version = 99");
  expect_refused(db, "schema version 99 is newer");
}

TEST_F(StoreTest, MissingTableIsAWrongSchema) {
  const std::string db = path("wrong.db");
  trained_then(db, "DROP TABLE training_runs");
  expect_refused(db, "wrong schema: table 'training_runs' is missing");
}

TEST_F(StoreTest, ReadOnlyFileIsNotWrittenByTraining) {
  const std::string db = path("readonly.db");
  trained_then(db, "");
  fs::permissions(db, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  const std::string before = read_bytes(db);
  const auto r = run_process(tabula_binary(), train_args(db, 4096));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(db + ": file is read-only"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(read_bytes(db), before);
  // Reading it still works.
  const auto eval = run_process(tabula_binary(), {"eval", "--game", "tictactoe", "--model", "m",
                                                  "--db", db, "--games", "10", "--json"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  fs::permissions(db, fs::perms::owner_all);
}

// PostgreSQL databases the commands must not use: one that is not Tabula's
// (other tables, no Tabula schema), one from a newer Tabula, one missing a
// table. Every command fails with one line naming the database and the
// problem, exit code 1, and the database keeps what it had.
TEST_F(StoreTest, PostgresDatabasesThatAreNotThisTabulasAreRefusedUntouched) {
  const auto expect_refused_postgres = [&](const TestDatabase& db, const std::string& problem) {
    const std::string tables_query =
        "SELECT string_agg(tablename, ',' ORDER BY tablename) FROM pg_tables WHERE "
        "schemaname = current_schema()";
    const std::string tables = db.query(tables_query);
    const std::vector<std::vector<std::string>> commands = {
        train_args(db.url(), 100),
        {"eval", "--game", "tictactoe", "--model", "m", "--db", db.url(), "--games", "10"},
        {"models", "--db", db.url()},
        {"bot", "add", "x", "--db", db.url()},
        {"export", "--model", "m", "--db", db.url()}};
    for (const auto& args : commands) {
      const auto r = run_process(tabula_binary(), args);
      EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.err;
      EXPECT_NE(r.err.find(db.url()), std::string::npos) << args[0] << ": " << r.err;
      EXPECT_NE(r.err.find(problem), std::string::npos) << args[0] << ": " << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args[0] << ": " << r.err;
      EXPECT_EQ(db.query(tables_query), tables) << args[0];
    }
  };
  const TestDatabase foreign(Backend::kPostgres, dir_);
  ASSERT_TRUE(
      foreign.exec("CREATE TABLE photos (id BIGINT PRIMARY KEY, name TEXT); "
                   "INSERT INTO photos VALUES (1, 'holiday')"));
  expect_refused_postgres(foreign, "not a Tabula database");
  EXPECT_EQ(foreign.query("SELECT name FROM photos"), "holiday");

  const TestDatabase newer(Backend::kPostgres, dir_);
  ASSERT_EQ(run_process(tabula_binary(), train_args(newer.url(), 1024)).exit_code, 0);
  ASSERT_TRUE(newer.exec("UPDATE tabula_schema SET version = 99"));
  expect_refused_postgres(newer, "schema version 99 is newer");

  const TestDatabase wrong(Backend::kPostgres, dir_);
  ASSERT_EQ(run_process(tabula_binary(), train_args(wrong.url(), 1024)).exit_code, 0);
  ASSERT_TRUE(wrong.exec("DROP TABLE training_runs CASCADE"));  // and training_live's key
  expect_refused_postgres(wrong, "wrong schema: table 'training_runs' is missing");
}

// A server that does not answer is one line naming the URL; a password in
// the URL, which `ps` would show, is refused before any connection.
TEST_F(StoreTest, AnUnreachablePostgresAndAPasswordInTheUrlAreClearErrors) {
  // Port 1: nothing listens there, the connection is refused at once.
  const std::string url = "postgresql://tabula@127.0.0.1:1/tabula";
  const auto refused = run_process(tabula_binary(), {"models", "--db", url});
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_NE(refused.err.find(url + ": cannot connect"), std::string::npos) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  for (const std::string& secret : {std::string("postgresql://tabula:hunter2@127.0.0.1:5432/t"),
                                    std::string("host=127.0.0.1 password=hunter2 dbname=t")}) {
    const auto r = run_process(tabula_binary(), {"models", "--db", secret});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("PGPASSWORD or ~/.pgpass"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("hunter2"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace tabula
