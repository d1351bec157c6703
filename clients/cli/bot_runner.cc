#include "clients/cli/bot_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "clients/cli/common.h"
#include "clients/cli/shipped_models.h"
#include "clients/cli/ws_url.h"
#include "engine/agent.h"
#include "engine/registry.h"
#include "server/ws_client.h"

namespace tabula::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// The rules and the agent for one game the server asks the bot to play.
struct GameKit {
  std::unique_ptr<DynGame> rules;
  std::unique_ptr<Agent> agent;
  std::string note;  // why it plays random moves instead, said at its first game
};

// One game in progress. The position is replayed from the moves of each state
// frame rather than read from its text, so checkers keeps the history its
// repetition rule needs.
struct Board {
  int you = 0;
  GameKit* kit = nullptr;
  std::unique_ptr<DynState> state;
  std::size_t applied = 0;          // moves of the frame's list applied to `state`
  std::size_t answered = SIZE_MAX;  // the ply a move was sent for
};

class BotPlayer {
 public:
  explicit BotPlayer(const BotRunOptions& options) : options_(options), rng_(options.seed) {}

  // Reads and answers frames until the connection fails (then it throws).
  void play(server::WsClient& client) {
    // A frame that arrived while the bot was busy (thinking in another game)
    // may have waited since the last read that had to wait: counting its time
    // from there is the safe side of the server's clock.
    Clock::time_point waited_until = Clock::now();
    while (true) {
      bool waited = false;
      const json frame = client.receive(waited);
      const auto read = Clock::now();
      if (waited) waited_until = read;
      on_frame(client, frame, waited_until, read);
    }
  }

  // Makes the rules and agent of every two-player game before the bot says
  // hello: a search's table or a model loaded during a first move would eat
  // into that move's time. (Not minimax: it solves the game first, which only
  // small games allow.)
  // Each agent also makes one short search here: its transposition table
  // (16 MiB for a value model) is allocated and touched now, not in the first
  // move of the first game, where it once cost that move its time.
  void prepare() {
    if (options_.kind != "alphabeta" && options_.kind != "model") return;
    for (const GameInfo& info : registered_games()) {
      GameKit* kit = kit_for(info.name);
      if (!kit) continue;
      if (kit->rules->num_players() != 2) {
        kits_.erase(info.name);
        continue;
      }
      Rng warm_up(0);
      kit->agent->set_movetime(0.001);
      kit->agent->choose_move(*kit->rules->initial_state(), warm_up);
    }
  }

  int games_finished() const { return finished_; }
  void set_name(std::string name) { name_ = std::move(name); }

 private:
  void on_frame(server::WsClient& client, const json& frame, Clock::time_point arrived,
                Clock::time_point read) {
    const std::string type = frame.value("type", "");
    if (type == "game_started") {
      const std::string id = frame.value("game_id", "");
      GameKit* kit = kit_for(frame.value("game", ""));
      if (!kit) return;
      if (!kit->note.empty()) {
        std::cerr << name_ << ": " << kit->note << "\n";
        kit->note.clear();
      }
      Board& board = boards_[id];
      board = Board{};
      board.you = frame.value("you", 0);
      board.kit = kit;
      on_state(client, frame["state"], arrived, read);
    } else if (type == "state") {
      on_state(client, frame, arrived, read);
    } else if (type == "error" && !options_.quiet) {
      std::cerr << name_ << ": server says " << frame.value("code", "?") << ": "
                << frame.value("message", "") << "\n";
    }
  }

  void on_state(server::WsClient& client, const json& state, Clock::time_point arrived,
                Clock::time_point read) {
    const auto it = boards_.find(state.value("game_id", ""));
    if (it == boards_.end()) return;
    Board& board = it->second;
    if (state.value("status", "") != "ongoing") {
      report_end(board, state);
      boards_.erase(it);
      ++finished_;
      return;
    }
    if (!sync(board, state)) return;
    const json& to_move = state["to_move"];
    const std::size_t ply = state["moves"].size();
    if (!to_move.is_number() || to_move.get<int>() != board.you || board.answered == ply) return;
    if (state.contains("clock") && state["clock"].is_object()) {
      // The server counts move_ms from when it sent the state.
      const double move_seconds = state["clock"].value("move_ms", 1000) / 1000.0;
      const double spent = std::chrono::duration<double>(Clock::now() - arrived).count();
      const double budget = std::min(move_seconds * options_.think_fraction,
                                     move_seconds - options_.margin_ms / 1000.0);
      board.kit->agent->set_movetime(std::max(0.001, budget - spent));
    } else {
      board.kit->agent->set_movetime(options_.movetime);
    }
    const Move move = board.kit->agent->choose_move(*board.state, rng_);
    const std::string text = board.kit->rules->move_to_text(*board.state, move);
    const auto thought = std::chrono::duration<double, std::milli>(Clock::now() - read).count();
    client.send({{"type", "move"},
                 {"game_id", it->first},
                 {"move", text},
                 {"ms", static_cast<std::int64_t>(std::lround(thought))}});
    board.answered = ply;
  }

  // Brings the board to the frame's moves; false (and the game dropped) if
  // they do not replay, which only a server speaking another protocol causes.
  bool sync(Board& board, const json& state) {
    const DynGame& rules = *board.kit->rules;
    const json& moves = state["moves"];
    if (!board.state || moves.size() < board.applied) {
      const json& start = state.contains("start") ? state["start"] : json();
      if (start.is_string()) {
        auto parsed = rules.parse_state(start.get<std::string>());
        if (!parsed) return drop(state, "bad start: " + parsed.error());
        board.state = std::move(parsed).value();
      } else {
        board.state = rules.initial_state();
      }
      board.applied = 0;
    }
    for (; board.applied < moves.size(); ++board.applied) {
      auto move = rules.parse_move(*board.state, moves[board.applied].get<std::string>());
      if (!move) return drop(state, move.error());
      rules.apply(*board.state, *move, rng_);
    }
    return true;
  }

  bool drop(const json& state, const std::string& why) {
    std::cerr << name_ << ": cannot follow game " << state.value("game_id", "") << ": " << why
              << "\n";
    boards_.erase(state.value("game_id", ""));
    return false;
  }

  void report_end(const Board& board, const json& state) {
    if (options_.quiet) return;
    const json& winner = state["winner"];
    const std::string outcome = state.value("status", "") == "aborted" ? "aborted"
                                : winner.is_null()                     ? "drawn"
                                : winner.get<int>() == board.you       ? "won"
                                                                       : "lost";
    const std::string reason =
        state["reason"].is_string() ? state["reason"].get<std::string>() : "on the board";
    std::cerr << name_ << ": game " << state.value("game_id", "") << " " << state.value("game", "")
              << " " << outcome << " (" << reason << ")\n";
  }

  // The rules and agent for `game`, made on first use; a kind that cannot play
  // the game (minimax on checkers, a model of another game) plays random moves.
  GameKit* kit_for(const std::string& game) {
    auto& kit = kits_[game];
    if (kit.rules) return &kit;
    auto rules = make_game(game);
    if (!rules) {
      std::cerr << name_ << ": cannot play " << game << ": " << rules.error() << "\n";
      kits_.erase(game);
      return nullptr;
    }
    kit.rules = std::move(rules).value();
    AgentOptions agent_options;
    agent_options.models = model_library(options_.db);
    agent_options.movetime = options_.movetime;
    agent_options.oracle_dir = options_.endgame;
    agent_options.hash_mb = options_.hash_mb;
    agent_options.search_threads = options_.search_threads;
    agent_options.book = options_.book;
    const std::string spec = options_.kind == "model" ? "model:" + options_.model : options_.kind;
    ensure_shipped_model(options_.db, game, spec);
    auto agent = make_agent(*kit.rules, spec, agent_options);
    if (!agent && options_.kind == "alphabeta" && !options_.endgame.empty()) {
      agent_options.oracle_dir.clear();  // an unreadable endgame file: search without it
      agent = make_agent(*kit.rules, spec, agent_options);
    }
    if (!agent) {
      kit.note = spec + " cannot play " + game + " (" + agent.error() + "); playing random moves";
      agent = make_agent(*kit.rules, "random", agent_options);
    }
    kit.agent = std::move(agent).value();
    return &kit;
  }

  const BotRunOptions& options_;
  Rng rng_;
  std::string name_ = "bot";
  std::map<std::string, GameKit> kits_;
  std::map<std::string, Board> boards_;
  int finished_ = 0;
};

}  // namespace

void run_bot(const BotRunOptions& options) {
  const WsUrl url = parse_ws_url(options.url);
  if (options.token.empty()) throw UsageError("bot run: --token (or TABULA_TOKEN) is required");
  BotPlayer player(options);
  player.prepare();
  bool connected_once = false;
  auto last_contact = Clock::now();
  std::string last_error;
  while (true) {
    bool connected = false;
    try {
      server::WsClient client(url.host, url.port, url.path, 5);
      const json welcome =
          client.request({{"type", "hello"}, {"protocol", 1}, {"token", options.token}});
      if (welcome.value("type", "") == "error") {
        throw RunError("bot run: " + options.url +
                       " refused the token: " + welcome.value("message", welcome.dump()));
      }
      player.set_name(welcome.value("name", "bot"));
      if (!connected_once && !options.quiet) {
        std::cerr << welcome.value("name", "bot") << ": " << options.kind
                  << (options.kind == "model" ? " " + options.model : "") << " bot on "
                  << options.url << "\n";
      }
      connected_once = connected = true;
      client.set_timeout(0);  // games come when the director starts them
      player.play(client);
    } catch (const RunError&) {
      throw;
    } catch (const std::exception& e) {
      last_error = e.what();
    }
    if (connected) last_contact = Clock::now();
    if (Clock::now() - last_contact > std::chrono::duration<double>(options.retry_seconds)) {
      if (!connected_once)
        throw RunError("bot run: cannot reach " + options.url + ": " + last_error);
      if (!options.quiet) {
        std::cerr << "bot run: " << options.url << " gone (" << last_error << ") after "
                  << player.games_finished() << " games\n";
      }
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

void add_bot_run(CLI::App& bot) {
  auto options = std::make_shared<BotRunOptions>();
  auto* command = bot.add_subcommand(
      "run", "Play tournament games on a server as a built-in bot (a protocol v1 client)");
  command->add_option("--kind", options->kind, "random, minimax, alphabeta or model")
      ->check(CLI::IsMember({"random", "minimax", "alphabeta", "model"}))
      ->capture_default_str();
  command->add_option("--model", options->model, "With --kind model: the learned model's name");
  command->add_option("--url", options->url, "The server: ws://HOST:PORT/ws")
      ->envname("TABULA_URL")
      ->required();
  command->add_option("--token", options->token, "The bot's token (tabula bot add)")
      ->envname("TABULA_TOKEN")
      ->required();
  add_db_option(*command, options->db, "Database with the learned model");
  add_endgame_option(*command, options->endgame, "Checkers endgames for the searches");
  command
      ->add_option("--think-fraction", options->think_fraction,
                   "alphabeta, model: share of the clock's move_ms spent searching")
      ->check(CLI::Range(0.01, 0.95))
      ->capture_default_str();
  command
      ->add_option("--margin-ms", options->margin_ms,
                   "alphabeta, model: least of move_ms left for the round trip")
      ->check(CLI::Range(0.0, 60'000.0))
      ->capture_default_str();
  command->add_option("--movetime", options->movetime, "alphabeta, model: seconds per untimed move")
      ->check(CLI::Range(0.001, 600.0))
      ->capture_default_str();
  command
      ->add_option("--retry-seconds", options->retry_seconds,
                   "Give up after the server has been unreachable this long")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  command->add_option("--seed", options->seed, "Seed of the random choices")->capture_default_str();
  command->add_flag("--quiet", options->quiet, "No line per game on stderr");
  add_search_options(*command, options->hash_mb, options->search_threads, options->book);
  command->callback([options] {
    if (options->kind == "model" && options->model.empty()) {
      throw UsageError("bot run --kind model needs --model NAME");
    }
    run_bot(*options);
  });
}

}  // namespace tabula::cli
