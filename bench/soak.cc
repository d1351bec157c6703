#include "bench/soak.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "bench/load_client.h"
#include "store/database.h"

namespace tabula::bench {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

// How far the server's RSS may grow from the end of the warm-up to the end
// of the run: what SQLite's page cache took meanwhile (it grows with the
// database up to its cap, 64 MiB: store/sqlite.cc), times kCacheOverhead for
// the allocator's share (measured 1.35: docs/reliability.md, "Soak"), plus
// kRssMarginKib. Everything else the server keeps reaches its bound within
// the warm-up: a player per connection (made at the first hello), the last
// 1,024 finished games (ServerOptions::finished_games_kept: seconds of play),
// a session per connection. What is left is allocator noise, well under
// 8 MiB; a leak of 64 bytes per game over the 140,000 games of a 10-minute
// run, or of 24 bytes per move, is more.
constexpr long kRssMarginKib = 8 * 1024;
constexpr double kCacheOverhead = 1.5;

struct SoakOptions {
  std::string tabula = "build/tabula";
  int connections = 1000;
  double seconds = 600;
  double warmup = -1;            // seconds; default: a tenth of the run, at most 60
  double rate = 1;               // requests per second per connection
  double malformed = 0.01;       // share of requests sent malformed
  double checkers = 0.02;        // share of new games that are checkers
  double disconnect_every = 20;  // mean seconds between a connection's drops
  double ai_movetime = 0.01;     // the checkers search's move time (server flag)
  int server_threads = 1;
  std::uint64_t seed = 2026;
  std::string keep_db;  // --db PATH: the database file to use and keep
};

// A game as the clients saw it, kept for the check against SQLite.
struct SeenGame {
  bool finished = false;    // a client received its final state
  bool end_unseen = false;  // it ended while its player was away and was no longer in memory
  bool checkers = false;
  std::string status;  // of the last state seen
  int winner = -1;
  std::string moves;  // the inside of the last state's "moves" array
};

// What the players found; one client thread, so no locks.
struct Stats {
  std::int64_t requests = 0, moves = 0, games_started = 0, games_finished = 0;
  std::int64_t reconnects = 0, clean_closes = 0, resets = 0;
  std::int64_t moves_cut = 0, new_games_cut = 0;  // requests in flight at a drop
  std::int64_t malformed_sent = 0, malformed_answered = 0;
  std::int64_t stale_move_errors = 0;
  std::int64_t watches = 0, watch_not_found = 0;
  std::int64_t failures = 0;
  std::vector<double> latencies_us;
  std::map<int, int> slow_moves;  // second of the run -> moves answered after over 100 ms
  Clock::time_point start;
  std::unordered_map<std::string, SeenGame> seen;
  bool playing = false, stopping = false;

  void fail(const std::string& what) {
    if (failures++ < 20) std::cerr << "soak: FAILED: " << what << "\n";
  }
};

std::string_view quoted(std::string_view text) {  // text starts after an opening quote
  return text.substr(0, text.find('"'));
}

// A reply's id is its last field ("id": is never inside a string: a quote
// there is escaped). -1 for a frame without one.
long long reply_id(std::string_view frame) {
  const auto at = frame.rfind(R"("id":)");
  long long id = -1;
  if (at != std::string_view::npos)
    std::from_chars(frame.data() + at + 5, frame.data() + frame.size(), id);
  return id;
}

// One malformed request and the error code the protocol promises for it
// (docs/protocol.md, "error").
struct Malformed {
  std::string text;
  const char* code;
  bool binary = false;
};

class SoakPlayer : public std::enable_shared_from_this<SoakPlayer> {
 public:
  SoakPlayer(net::io_context& io, Pacer& pacer, Stats& stats, const SoakOptions& options,
             unsigned short port, std::uint64_t seed)
      : io_(io), pacer_(pacer), stats_(stats), options_(options), port_(port), rng_(seed) {
    interval_ = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1 / options.rate));
  }

  void start() { connect(); }
  bool ready() const { return !token_.empty(); }

  // Starts playing from a random phase of the request schedule (so that the
  // connections do not send in bursts) and schedules the first drop.
  void play(double phase) {
    next_slot_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(interval_ * phase);
    schedule_drop();
    proceed();
  }

 private:
  enum class Waiting { kConnecting, kHello, kSync, kNothing, kNewGame, kMove, kMalformed, kWatch };

  // One WebSocket connection; a drop replaces it, and the handlers of the old
  // one (which keep it alive) see that it is no longer current.
  struct Connection {
    explicit Connection(net::io_context& io) : ws(io) {}
    websocket::stream<beast::tcp_stream> ws;
    beast::flat_buffer buffer;
    std::deque<std::pair<std::string, bool>> outgoing;  // text, binary
  };

  struct Game {
    int seat = 0;
    int to_move = -1;  // -1 once over
    bool checkers = false;
    bool confirmed = true;  // resumed (or learnt) since the last reconnect
    std::string legal;      // the inside of "legal_moves"
  };

  void connect() {
    auto conn = std::make_shared<Connection>(io_);
    conn_ = conn;
    waiting_ = Waiting::kConnecting;
    beast::get_lowest_layer(conn->ws).async_connect(
        tcp::endpoint(net::ip::make_address("127.0.0.1"), port_),
        [self = shared_from_this(), conn](beast::error_code ec) {
          if (conn != self->conn_) return;
          if (ec) return self->connection_failed("connect", ec);
          beast::get_lowest_layer(conn->ws).socket().set_option(tcp::no_delay(true), ec);
          conn->ws.async_handshake("127.0.0.1", "/ws", [self, conn](beast::error_code ec) {
            if (conn != self->conn_) return;
            if (ec) return self->connection_failed("handshake", ec);
            self->waiting_ = Waiting::kHello;
            self->request_id_ = ++self->next_id_;
            std::string hello = R"({"type":"hello","protocol":1,"name":"soak")";
            if (!self->token_.empty()) hello += R"(,"token":")" + self->token_ + '"';
            self->send(hello + R"(,"id":)" + std::to_string(self->request_id_) + "}");
            self->read();
          });
        });
  }

  void connection_failed(const char* what, beast::error_code ec) {
    if (stats_.stopping) return;
    stats_.fail(std::string(what) + ": " + ec.message());
    conn_.reset();
    pacer_.at(Clock::now() + std::chrono::seconds(1), [self = shared_from_this()] {
      if (!self->stats_.stopping) self->connect();
    });
  }

  void send(std::string text, bool binary = false) {
    ++stats_.requests;
    conn_->outgoing.emplace_back(std::move(text), binary);
    if (conn_->outgoing.size() == 1) write(conn_);
  }

  void write(const std::shared_ptr<Connection>& conn) {
    conn->ws.binary(conn->outgoing.front().second);
    conn->ws.async_write(
        net::buffer(conn->outgoing.front().first),
        [self = shared_from_this(), conn](beast::error_code ec, std::size_t) {
          if (ec) return;  // the read sees it too
          conn->outgoing.pop_front();
          if (conn == self->conn_ && self->drop_in_flight_ &&
              (self->waiting_ == Waiting::kMove || self->waiting_ == Waiting::kNewGame)) {
            self->drop_in_flight_ = false;
            return self->disconnect();
          }
          if (!conn->outgoing.empty()) self->write(conn);
        });
  }

  void read() {
    auto conn = conn_;
    conn->ws.async_read(conn->buffer,
                        [self = shared_from_this(), conn](beast::error_code ec, std::size_t) {
                          if (conn != self->conn_) return;  // dropped by this client
                          if (ec) {
                            if (self->stats_.stopping) return;  // the server's close at SIGTERM
                            self->stats_.fail("the server ended a connection: " + ec.message());
                            self->conn_.reset();
                            self->resuming_ = true;
                            return self->connect();
                          }
                          const auto data = conn->buffer.cdata();  // a flat_buffer is one piece
                          self->on_frame({static_cast<const char*>(data.data()), data.size()});
                          conn->buffer.consume(conn->buffer.size());
                          self->read();
                        });
  }

  void on_frame(std::string_view text) {
    const auto type = after(text, R"(type":")");
    const long long id = reply_id(text);
    const bool answer = id == request_id_;
    if (type.starts_with("state")) {
      const auto game_id = std::string(quoted(after(text, R"(game_id":")")));
      update(game_id, text);
      if (answer && waiting_ == Waiting::kMove) {
        ++stats_.moves;
        const double us = std::chrono::duration<double, std::micro>(Clock::now() - sent_).count();
        stats_.latencies_us.push_back(us);
        if (us > 100'000) {
          ++stats_.slow_moves[static_cast<int>(
              std::chrono::duration<double>(sent_ - stats_.start).count())];
        }
        stale_ = false;
        waiting_ = Waiting::kNothing;
      } else if (answer && waiting_ == Waiting::kWatch) {
        if (stats_.seen[game_id].status == "ongoing") {
          stats_.fail("game " + game_id + " is ongoing but was not resumed at hello");
        }
        waiting_ = Waiting::kNothing;
      }
    } else if (type.starts_with("game_started")) {
      const auto game_id = std::string(quoted(after(text, R"(game_id":")")));
      Game& game = games_[game_id];
      game.seat = after(text, R"("you":)").starts_with("1") ? 1 : 0;
      game.checkers = after(text, R"("game":")").starts_with("checkers");
      game.confirmed = true;
      stats_.seen[game_id].checkers = game.checkers;
      update(game_id, text);
      if (answer && waiting_ == Waiting::kNewGame) {
        ++stats_.games_started;
        waiting_ = Waiting::kNothing;
      }
    } else if (type.starts_with("welcome") && answer && waiting_ == Waiting::kHello) {
      token_ = std::string(quoted(after(text, R"(token":")")));
      if (resuming_) {
        // The server sends a game_started for each unfinished game right
        // after the welcome: a request answered after them marks their end.
        for (auto& [game_id, game] : games_) game.confirmed = false;
        waiting_ = Waiting::kSync;
        request_id_ = ++next_id_;
        send(R"({"type":"unsubscribe","lobby":true,"id":)" + std::to_string(request_id_) + "}");
      } else {
        waiting_ = Waiting::kNothing;
      }
    } else if (type.starts_with("ok") && answer && waiting_ == Waiting::kSync) {
      resuming_ = false;
      // A game that was not resumed ended while this player was away.
      for (auto it = games_.begin(); it != games_.end();) {
        if (it->second.confirmed) {
          ++it;
          continue;
        }
        to_watch_.push_back(it->first);
        it = games_.erase(it);
      }
      waiting_ = Waiting::kNothing;
    } else if (type.starts_with("error")) {
      on_error(text, answer);
    } else {
      stats_.fail("unexpected frame: " + std::string(text.substr(0, 200)));
    }
    proceed();
  }

  void on_error(std::string_view text, bool answer) {
    const auto code = quoted(after(text, R"(code":")"));
    // A bad_json error has no id: the frame's id could not be read.
    if (waiting_ == Waiting::kMalformed && (answer || reply_id(text) == -1)) {
      if (code == expected_code_) {
        ++stats_.malformed_answered;
      } else {
        stats_.fail("malformed frame (" + std::string(expected_code_) + ") answered with " +
                    std::string(text.substr(0, 200)));
      }
      waiting_ = Waiting::kNothing;
      return;
    }
    if (answer && waiting_ == Waiting::kWatch && code == "not_found") {
      // Ended and no longer in the server's memory (only the last 1,024
      // finished games are): SQLite must still have it, finished.
      ++stats_.watch_not_found;
      stats_.seen[watching_].end_unseen = true;
      waiting_ = Waiting::kNothing;
      return;
    }
    // A move sent from what the player knew before a drop cut its last move:
    // the cut move may have been played after all (the old connection's frames
    // can be served after the new hello), so this one can be out of turn,
    // illegal now, or late.
    if (answer && waiting_ == Waiting::kMove && stale_ &&
        (code == "not_your_turn" || code == "illegal_move" || code == "game_over")) {
      ++stats_.stale_move_errors;
      stale_ = false;
      waiting_ = Waiting::kNothing;
      return;
    }
    stats_.fail("error frame for a good request: " + std::string(text.substr(0, 300)));
    if (answer) waiting_ = Waiting::kNothing;
  }

  // Takes a state (alone or inside game_started) into the game and the record.
  void update(const std::string& game_id, std::string_view text) {
    SeenGame& seen = stats_.seen[game_id];
    if (seen.finished) return;  // nothing after the end
    const auto status = quoted(after(text, R"("status":")"));
    const auto moves = after(text, R"("moves":[)");
    seen.moves.assign(moves.substr(0, moves.find(']')));
    seen.status.assign(status);
    const auto winner = after(text, R"("winner":)");
    seen.winner = winner.empty() || winner[0] == 'n' ? -1 : winner[0] - '0';
    const auto game = games_.find(game_id);
    if (status != "ongoing") {
      seen.finished = true;
      ++stats_.games_finished;
      if (game != games_.end()) games_.erase(game);
      return;
    }
    if (game == games_.end()) return;  // a watched game
    const auto to_move = after(text, R"("to_move":)");
    game->second.to_move = to_move.starts_with("1") ? 1 : to_move.starts_with("0") ? 0 : -1;
    const auto legal = after(text, R"(legal_moves":[)");
    game->second.legal.assign(legal.substr(0, legal.find(']')));
  }

  // Sends the next request when nothing is awaited: a watch of a game that
  // ended while away, else (in the request schedule's next slot) a move, a
  // new game, or a malformed frame.
  void proceed() {
    if (stats_.stopping || !stats_.playing || waiting_ != Waiting::kNothing || scheduled_) return;
    if (!to_watch_.empty()) {
      watching_ = to_watch_.front();
      to_watch_.pop_front();
      ++stats_.watches;
      waiting_ = Waiting::kWatch;
      request_id_ = ++next_id_;
      send(R"({"type":"watch","game_id":")" + watching_ + R"(","id":)" +
           std::to_string(request_id_) + "}");
      return;
    }
    if (!my_turn() && !games_.empty()) return;  // the AI is thinking
    const auto slot = next_slot_;
    next_slot_ += interval_;
    if (slot <= Clock::now()) return act();
    scheduled_ = true;
    pacer_.at(slot, [self = shared_from_this(), generation = ++schedule_generation_] {
      // A drop since then has made this slot void.
      if (generation != self->schedule_generation_) return;
      self->scheduled_ = false;
      if (self->waiting_ == Waiting::kNothing) self->act();
    });
  }

  // The game in which this player is to move, if any.
  std::pair<const std::string, Game>* my_turn() {
    for (auto& entry : games_) {
      if (entry.second.to_move == entry.second.seat) return &entry;
    }
    return nullptr;
  }

  void act() {
    if (stats_.stopping) return;
    if (std::bernoulli_distribution(options_.malformed)(rng_)) return send_malformed();
    request_id_ = ++next_id_;
    const std::string id = std::to_string(request_id_);
    if (auto* game = my_turn()) {
      waiting_ = Waiting::kMove;
      sent_ = Clock::now();
      send(R"({"type":"move","game_id":")" + game->first + R"(","move":)" +
           random_move(game->second.legal) + R"(,"id":)" + id + "}");
    } else if (games_.empty()) {
      waiting_ = Waiting::kNewGame;
      const bool checkers = std::bernoulli_distribution(options_.checkers)(rng_);
      const bool first = std::bernoulli_distribution(0.5)(rng_);
      send(std::string(R"({"type":"new_game","game":")") + (checkers ? "checkers" : "tictactoe") +
           R"(","opponent":"ai","side":")" + (first ? "first" : "second") + R"(","id":)" + id +
           "}");
    }
  }

  // One of the quoted moves in `legal` ("a","b",...), quotes included.
  std::string random_move(std::string_view legal) {
    const auto count = std::count(legal.begin(), legal.end(), ',') + 1;
    auto pick = std::uniform_int_distribution<long>(0, count - 1)(rng_);
    std::size_t at = 0;
    while (pick-- > 0) at = legal.find(',', at) + 1;
    return std::string(legal.substr(at, legal.find(',', at) - at));
  }

  void send_malformed() {
    request_id_ = ++next_id_;
    const std::string id = std::to_string(request_id_);
    auto* game = my_turn();
    const std::string game_id = game ? game->first : "g0123456789abcdef";
    std::vector<Malformed> kinds = {
        {R"({"type":"move","game_id":")" + game_id + R"(","move":)", "bad_json"},
        {"[1,2,3]", "bad_message"},
        {R"({"type":"move","game_id":")" + game_id + R"(","move":4,"id":)" + id + "}",
         "bad_message"},
        {R"({"type":"move","id":)" + id + "}", "bad_message"},
        {R"({"type":"list_games","id":)" + id + "}", "bad_message", /*binary=*/true},
        {R"({"type":"teleport","id":)" + id + "}", "unknown_type"},
        {R"({"type":"new_game","game":"chess","id":)" + id + "}", "unknown_game"},
        {R"({"type":"move","game_id":"g0123456789abcdef","move":"4","id":)" + id + "}",
         "not_found"},
    };
    // A move that parses in neither game; illegal (not out of turn) only in
    // this player's turn.
    if (game) {
      kinds.push_back(
          {R"({"type":"move","game_id":")" + game_id + R"(","move":"9","id":)" + id + "}",
           "illegal_move"});
    }
    const Malformed& chosen =
        kinds[std::uniform_int_distribution<std::size_t>(0, kinds.size() - 1)(rng_)];
    ++stats_.malformed_sent;
    expected_code_ = chosen.code;
    waiting_ = Waiting::kMalformed;
    send(chosen.text, chosen.binary);
  }

  // Drops the connection at a random time (exponential, mean
  // --disconnect-every), half the time with a close handshake, half with a
  // reset; comes back after up to a second. Not while a malformed frame's
  // answer is awaited (its answer is what is counted) nor before the first
  // welcome (the player would be a new one).
  void schedule_drop() {
    const double mean = options_.disconnect_every;
    const double wait = std::exponential_distribution<double>(1 / mean)(rng_);
    pacer_.at(Clock::now() +
                  std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait)),
              [self = shared_from_this()] { self->drop(); });
  }

  void drop() {
    if (stats_.stopping) return;
    if (!conn_ || waiting_ == Waiting::kMalformed || waiting_ == Waiting::kConnecting ||
        waiting_ == Waiting::kHello || token_.empty()) {
      pacer_.at(Clock::now() + std::chrono::milliseconds(100),
                [self = shared_from_this()] { self->drop(); });
      return;
    }
    // Replies come back in well under a millisecond, so a drop at a random
    // time almost never cuts one: half the drops wait for the next move or
    // new_game to be written and cut its reply.
    if (waiting_ == Waiting::kNothing && std::bernoulli_distribution(0.5)(rng_)) {
      drop_in_flight_ = true;
      return;
    }
    disconnect();
  }

  void disconnect() {
    ++stats_.reconnects;
    drop_in_flight_ = false;
    if (waiting_ == Waiting::kMove) {
      ++stats_.moves_cut;
      stale_ = true;
    }
    if (waiting_ == Waiting::kNewGame) ++stats_.new_games_cut;
    if (waiting_ == Waiting::kWatch) to_watch_.push_front(watching_);
    auto old = std::move(conn_);
    conn_.reset();
    // A close handshake may not overlap a write (Beast allows one of each).
    if (old->outgoing.empty() && std::bernoulli_distribution(0.5)(rng_)) {
      ++stats_.clean_closes;
      old->ws.async_close(websocket::close_code::normal, [old](beast::error_code) {});
    } else {
      ++stats_.resets;
      beast::get_lowest_layer(old->ws).close();
    }
    waiting_ = Waiting::kConnecting;
    scheduled_ = false;
    ++schedule_generation_;
    const double back = std::uniform_real_distribution<double>(0.05, 1.0)(rng_);
    pacer_.at(Clock::now() +
                  std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(back)),
              [self = shared_from_this()] {
                if (self->stats_.stopping) return;
                self->resuming_ = true;
                self->next_slot_ = std::max(self->next_slot_, Clock::now());
                self->connect();
                self->schedule_drop();
              });
  }

  net::io_context& io_;
  Pacer& pacer_;
  Stats& stats_;
  const SoakOptions& options_;
  unsigned short port_;
  std::mt19937_64 rng_;
  Clock::duration interval_;
  Clock::time_point next_slot_{}, sent_{};
  std::shared_ptr<Connection> conn_;
  std::string token_;
  std::map<std::string, Game> games_;  // this player's ongoing games
  std::deque<std::string> to_watch_;
  std::string watching_;
  Waiting waiting_ = Waiting::kConnecting;
  long long next_id_ = 0, request_id_ = -1;
  std::uint64_t schedule_generation_ = 0;
  const char* expected_code_ = "";
  bool resuming_ = false, scheduled_ = false, stale_ = false, drop_in_flight_ = false;
};

struct StoredGame {
  std::string status;
  int winner = -1;
  std::string moves;  // as in a state frame: "a","b",...
  int plies = 0;
};

// Reads the games and players the server wrote; failures go to `stats`.
std::unordered_map<std::string, StoredGame> read_database(const std::string& path, Stats& stats,
                                                          std::int64_t* players) {
  std::unordered_map<std::string, StoredGame> games;
  auto url = store::parse_database_url(path);
  if (!url) {
    stats.fail(url.error());
    return games;
  }
  auto db = store::connect(*url, store::Access::kRead);
  if (!db) {
    stats.fail(db.error());
    return games;
  }
  auto query = [&](const char* text, const std::function<void(store::Statement&)>& row) {
    auto statement = (*db)->prepare(text);
    if (!statement) return stats.fail(statement.error());
    while (true) {
      auto step = (*statement)->step();
      if (!step) return stats.fail(step.error());
      if (!*step) return;
      row(**statement);
    }
  };
  query("PRAGMA integrity_check", [&](store::Statement& s) {
    if (s.column_text(0) != "ok") stats.fail("integrity_check: " + std::string(s.column_text(0)));
  });
  query("SELECT COUNT(*) FROM players", [&](store::Statement& s) { *players = s.column_int(0); });
  query("SELECT id, status, winner FROM games", [&](store::Statement& s) {
    StoredGame& game = games[std::string(s.column_text(0))];
    game.status = s.column_text(1);
    game.winner = static_cast<int>(s.column_int(2));
  });
  query("SELECT game_id, ply, move FROM game_moves ORDER BY game_id, ply",
        [&](store::Statement& s) {
          const std::string game_id(s.column_text(0));
          StoredGame& game = games[game_id];
          if (s.column_int(1) != game.plies) {
            stats.fail("game " + game_id + ": ply " + std::to_string(s.column_int(1)) + " after " +
                       std::to_string(game.plies) + " moves");
          }
          if (game.plies++ > 0) game.moves += ',';
          game.moves += '"';
          game.moves += s.column_text(2);
          game.moves += '"';
        });
  return games;
}

struct RecordCheck {
  std::int64_t stored = 0, stored_finished = 0, seen = 0, seen_finished = 0, unseen = 0;
  std::int64_t checkers_finished = 0;
};

// Every game the clients saw is stored once (a primary key), with the result
// and moves they saw if they saw it end.
RecordCheck check_records(const std::unordered_map<std::string, StoredGame>& stored, Stats& stats) {
  RecordCheck check;
  check.stored = static_cast<std::int64_t>(stored.size());
  for (const auto& [id, game] : stored) check.stored_finished += game.status != "ongoing";
  for (const auto& [id, seen] : stats.seen) {
    ++check.seen;
    const auto it = stored.find(id);
    if (it == stored.end()) {
      stats.fail("game " + id + " (seen " + seen.status + ") is not in the database");
      continue;
    }
    const StoredGame& game = it->second;
    if (seen.finished) {
      ++check.seen_finished;
      check.checkers_finished += seen.checkers;
      if (game.status != seen.status || game.winner != seen.winner || game.moves != seen.moves) {
        stats.fail("game " + id + ": seen " + seen.status + " " + std::to_string(seen.winner) +
                   " [" + seen.moves + "], stored " + game.status + " " +
                   std::to_string(game.winner) + " [" + game.moves + "]");
      }
    } else if (seen.end_unseen && game.status == "ongoing") {
      stats.fail("game " + id + " ended while its player was away but is stored ongoing");
    } else if (!game.moves.starts_with(seen.moves)) {
      // Still ongoing when the run stopped: a move in flight may have been
      // played after the last state seen.
      stats.fail("game " + id + ": seen [" + seen.moves + "], stored [" + game.moves + "]");
    }
  }
  // A game nobody saw: a new_game whose reply a drop cut, served after the
  // player's next hello (so not resumed then): no move of the player's in it.
  for (const auto& [id, game] : stored) {
    if (stats.seen.count(id)) continue;
    ++check.unseen;
    if (game.status != "ongoing" || game.plies > 1) {
      stats.fail("game " + id + " was never seen by a client but is stored " + game.status +
                 " with " + std::to_string(game.plies) + " moves");
    }
  }
  if (check.unseen > stats.new_games_cut) {
    stats.fail(std::to_string(check.unseen) + " stored games no client saw, but only " +
               std::to_string(stats.new_games_cut) + " new_game replies were cut");
  }
  return check;
}

// The heap SQLite holds in the server (GET /healthz, "sqlite_memory_bytes"),
// in KiB; -1 when it cannot be read. A blocking request: a few a run.
long sqlite_memory_kib(net::io_context& io, unsigned short port) {
  namespace http = beast::http;
  beast::error_code ec;
  tcp::socket socket(io);
  socket.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port), ec);
  if (ec) return -1;
  http::request<http::empty_body> request(http::verb::get, "/healthz", 11);
  request.set(http::field::host, "127.0.0.1");
  http::write(socket, request, ec);
  if (ec) return -1;
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(socket, buffer, response, ec);
  if (ec) return -1;
  const auto bytes = after(response.body(), R"("sqlite_memory_bytes":)");
  long long value = -1;
  std::from_chars(bytes.data(), bytes.data() + bytes.size(), value);
  return value < 0 ? -1 : static_cast<long>(value / 1024);
}

bool parse_options(int argc, char** argv, SoakOptions& options) {
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return false;
    const char* value = argv[i + 1];
    if (flag == "--tabula")
      options.tabula = value;
    else if (flag == "--connections")
      options.connections = std::atoi(value);
    else if (flag == "--seconds")
      options.seconds = std::atof(value);
    else if (flag == "--warmup")
      options.warmup = std::atof(value);
    else if (flag == "--rate")
      options.rate = std::atof(value);
    else if (flag == "--malformed")
      options.malformed = std::atof(value);
    else if (flag == "--checkers")
      options.checkers = std::atof(value);
    else if (flag == "--disconnect-every")
      options.disconnect_every = std::atof(value);
    else if (flag == "--ai-movetime")
      options.ai_movetime = std::atof(value);
    else if (flag == "--server-threads")
      options.server_threads = std::atoi(value);
    else if (flag == "--seed")
      options.seed = std::strtoull(value, nullptr, 10);
    else if (flag == "--db")
      options.keep_db = value;
    else
      return false;
  }
  return options.connections > 0 && options.seconds > 0 && options.rate > 0 &&
         options.disconnect_every > 0;
}

}  // namespace

int run_soak(int argc, char** argv) {
  SoakOptions options;
  if (!parse_options(argc, argv, options)) {
    std::cerr << "usage: server_load --soak [--tabula PATH] [--connections N] [--seconds S] "
                 "[--warmup S] [--rate REQUESTS_PER_S_PER_CONNECTION] [--malformed SHARE] "
                 "[--checkers SHARE] [--disconnect-every MEAN_S] [--ai-movetime S] "
                 "[--server-threads N] [--seed N] [--db PATH (kept)]\n";
    return 2;
  }
  if (options.warmup < 0) options.warmup = std::min(60.0, options.seconds / 10);
  const std::string db = !options.keep_db.empty()
                             ? options.keep_db
                             : (std::filesystem::temp_directory_path() /
                                ("tabula_soak_" + std::to_string(getpid()) + ".db"))
                                   .string();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  char movetime[32];
  std::snprintf(movetime, sizeof movetime, "%g", options.ai_movetime);
  const double load_start = load_average();
  const auto [pid, port] = spawn_server({options.tabula,
                                         db,
                                         options.server_threads,
                                         options.connections + 100,
                                         {"--ai-movetime", movetime},
                                         {}});
  net::io_context io;
  Pacer pacer(io);
  Stats stats;
  std::mt19937_64 seeds(options.seed);
  std::vector<std::shared_ptr<SoakPlayer>> players;
  for (int i = 0; i < options.connections; ++i) {
    players.push_back(std::make_shared<SoakPlayer>(io, pacer, stats, options, port, seeds()));
    players.back()->start();
  }
  const auto greet_deadline = Clock::now() + std::chrono::seconds(60);
  auto greeted = [&] {
    return std::count_if(players.begin(), players.end(), [](const auto& p) { return p->ready(); });
  };
  while (greeted() < options.connections && Clock::now() < greet_deadline) {
    io.run_for(std::chrono::milliseconds(50));
  }
  if (greeted() < options.connections) {
    stats.fail(std::to_string(greeted()) + " of " + std::to_string(options.connections) +
               " connections greeted in 60 s");
  }
  // The server's memory: VmRSS, and how much of it is SQLite's heap.
  struct Memory {
    long rss = -1, sqlite = -1;  // KiB
  };
  const Memory at_start{rss_kib(pid), sqlite_memory_kib(io, port)};
  stats.playing = true;
  std::uniform_real_distribution<double> phase(0, 1);
  for (auto& player : players) player->play(phase(seeds));
  const auto start = Clock::now();
  stats.start = start;
  Memory warm = at_start, middle, end;
  long rss_max_after_warm = -1;
  bool server_died = false;
  double load_middle = -1;
  const int seconds = static_cast<int>(options.seconds);
  const int warm_second = static_cast<int>(options.warmup);
  // Per second of the run: how long the server's threads and this client
  // waited for a CPU.
  std::vector<double> server_waited(static_cast<std::size_t>(seconds) + 1),
      client_waited(server_waited.size());
  double server_wait_before = run_queue_seconds(pid),
         client_wait_before = run_queue_seconds(getpid());
  const double server_wait_start = server_wait_before, client_wait_start = client_wait_before;
  for (int second = 1; second <= seconds; ++second) {
    io.run_until(start + std::chrono::seconds(second));
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      stats.fail("the server exited during the run (status " + std::to_string(status) + ")");
      server_died = true;
      break;
    }
    const double server_wait = run_queue_seconds(pid), client_wait = run_queue_seconds(getpid());
    server_waited[static_cast<std::size_t>(second - 1)] = server_wait - server_wait_before;
    client_waited[static_cast<std::size_t>(second - 1)] = client_wait - client_wait_before;
    server_wait_before = server_wait;
    client_wait_before = client_wait;
    const long rss = rss_kib(pid);
    if (second >= warm_second) rss_max_after_warm = std::max(rss_max_after_warm, rss);
    // A line at every tenth of the run: how the memory moves over time.
    const bool report = second % std::max(1, seconds / 10) == 0;
    if (!report && second != warm_second && second != seconds / 2 && second != seconds) continue;
    const Memory now{rss, sqlite_memory_kib(io, port)};
    if (second == warm_second) warm = now;
    if (second == seconds / 2) {
      middle = now;
      load_middle = load_average();
    }
    if (second == seconds) end = now;
    if (report) {
      std::printf(
          "%5d s: server RSS %ld KiB (SQLite's heap %ld KiB), %lld moves, %lld games finished, "
          "%lld reconnects, load %.2f\n",
          second, now.rss, now.sqlite, static_cast<long long>(stats.moves),
          static_cast<long long>(stats.games_finished), static_cast<long long>(stats.reconnects),
          load_average());
      std::fflush(stdout);
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const double load_end = load_average();
  // Stop as a deployment does: SIGTERM with every client still connected.
  stats.stopping = true;
  int exit_status = -1;
  if (!server_died) {
    kill(pid, SIGTERM);
    const auto stop_deadline = Clock::now() + std::chrono::seconds(60);
    int status = 0;
    while (Clock::now() < stop_deadline) {
      io.run_for(std::chrono::milliseconds(50));
      if (waitpid(pid, &status, WNOHANG) == pid) {
        exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        break;
      }
    }
    if (exit_status != 0)
      stats.fail("the server's exit after SIGTERM: " + std::to_string(exit_status));
  }
  std::int64_t stored_players = 0;
  const auto stored = read_database(db, stats, &stored_players);
  const RecordCheck records = check_records(stored, stats);
  if (stored_players != options.connections) {
    stats.fail(std::to_string(stored_players) + " players stored for " +
               std::to_string(options.connections) + " connections");
  }
  if (stats.malformed_answered != stats.malformed_sent) {
    stats.fail(std::to_string(stats.malformed_sent - stats.malformed_answered) +
               " malformed frames without their error");
  }
  // Flat: the growth since the warm-up is the page cache's, within a margin.
  const long cache_growth = std::max(0L, end.sqlite - warm.sqlite);
  const long rss_bound = warm.rss +
                         static_cast<long>(kCacheOverhead * static_cast<double>(cache_growth)) +
                         kRssMarginKib;
  if (end.sqlite < 0 && !server_died) stats.fail("cannot read sqlite_memory_bytes from /healthz");
  if (end.rss > rss_bound) {
    stats.fail("the server's RSS grew from " + std::to_string(warm.rss) +
               " KiB after the warm-up to " + std::to_string(end.rss) + " KiB (bound " +
               std::to_string(rss_bound) + ")");
  }
  if (records.seen_finished == 0) stats.fail("no game finished");
  std::printf("soak: %d connections for %.0f s (warm-up %.0f s), %.3g requests/s each, pid %d\n",
              options.connections, elapsed, options.warmup, options.rate, pid);
  std::printf("load average: %.2f at start, %.2f in the middle, %.2f at the end (%ld cores)\n",
              load_start, load_middle, load_end, sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("requests: %lld sent, %lld moves answered, %lld games started\n",
              static_cast<long long>(stats.requests), static_cast<long long>(stats.moves),
              static_cast<long long>(stats.games_started));
  std::printf(
      "reconnects: %lld (%lld close handshakes, %lld resets; cut in flight: %lld moves, %lld "
      "new_game); %lld stale moves refused after a resume; %lld watches of games ended while "
      "away (%lld no longer in memory)\n",
      static_cast<long long>(stats.reconnects), static_cast<long long>(stats.clean_closes),
      static_cast<long long>(stats.resets), static_cast<long long>(stats.moves_cut),
      static_cast<long long>(stats.new_games_cut), static_cast<long long>(stats.stale_move_errors),
      static_cast<long long>(stats.watches), static_cast<long long>(stats.watch_not_found));
  std::printf("malformed: %lld sent (%.2f%% of requests), %lld answered with the right error\n",
              static_cast<long long>(stats.malformed_sent),
              100.0 * static_cast<double>(stats.malformed_sent) /
                  static_cast<double>(std::max<std::int64_t>(1, stats.requests)),
              static_cast<long long>(stats.malformed_answered));
  std::printf(
      "server RSS (KiB; SQLite's heap in it): %ld (%ld) at start (connections open), %ld (%ld) "
      "after the warm-up, %ld (%ld) in the middle, %ld (%ld) at the end; max after the warm-up "
      "%ld, bound %ld\n",
      at_start.rss, at_start.sqlite, warm.rss, warm.sqlite, middle.rss, middle.sqlite, end.rss,
      end.sqlite, rss_max_after_warm, rss_bound);
  std::printf(
      "RSS bound: %ld KiB = after the warm-up %ld + %.1f x the page cache's growth %ld + %ld; "
      "RSS growth per KiB of cache growth: %.2f\n",
      rss_bound, warm.rss, kCacheOverhead, cache_growth, kRssMarginKib,
      cache_growth > 0 ? static_cast<double>(end.rss - warm.rss) / static_cast<double>(cache_growth)
                       : 0.0);
  std::printf("move -> state: p50 %.2f ms, p99 %.2f ms, max %.2f ms (%zu samples)\n",
              percentile(stats.latencies_us, 0.50) / 1000,
              percentile(stats.latencies_us, 0.99) / 1000,
              percentile(stats.latencies_us, 1.0) / 1000, stats.latencies_us.size());
  // When the slow moves were sent: a stall of the whole server (or of this
  // client, or of the machine) shows as many in the same second.
  std::vector<std::pair<int, int>> slow(stats.slow_moves.begin(), stats.slow_moves.end());
  std::sort(slow.begin(), slow.end(), [](auto a, auto b) { return a.second > b.second; });
  std::int64_t slow_total = 0;
  for (const auto& [second, count] : slow) slow_total += count;
  std::printf("moves answered after over 100 ms: %lld, sent in %zu different seconds%s",
              static_cast<long long>(slow_total), slow.size(), slow.empty() ? "" : "; most at");
  for (std::size_t i = 0; i < std::min<std::size_t>(5, slow.size()); ++i) {
    const auto at = static_cast<std::size_t>(std::min(std::max(slow[i].first, 0), seconds));
    std::printf(" %d s (%d; CPU waits: server %.2f s, client %.2f s)", slow[i].first,
                slow[i].second, server_waited[at], client_waited[at]);
  }
  std::printf("\n");
  std::printf("waited for a CPU over the run: server threads %.1f s, this client %.1f s\n",
              server_wait_before - server_wait_start, client_wait_before - client_wait_start);
  std::printf(
      "SQLite: %lld games (%lld finished), %lld players; clients saw %lld games, %lld of them "
      "finish (%lld checkers); %lld stored games no client saw (new_game replies cut)\n",
      static_cast<long long>(records.stored), static_cast<long long>(records.stored_finished),
      static_cast<long long>(stored_players), static_cast<long long>(records.seen),
      static_cast<long long>(records.seen_finished),
      static_cast<long long>(records.checkers_finished), static_cast<long long>(records.unseen));
  std::printf("server exit status after SIGTERM: %d\n", exit_status);
  if (options.keep_db.empty()) {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  }
  if (stats.failures > 0) {
    std::printf("soak: FAILED (%lld invariant violations)\n",
                static_cast<long long>(stats.failures));
    return 1;
  }
  std::printf("soak: passed\n");
  return 0;
}

}  // namespace tabula::bench
