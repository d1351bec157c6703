// Load generator for the game server (issues 5 and 24): starts `tabula serve` as
// a child process on a free loopback port (a fresh database, so the first start
// trains the tic-tac-toe model), opens N WebSocket connections (Beast, one
// client thread), measures the server's memory per idle connection, then has
// every connection play tic-tac-toe against the AI for a while and reports
// moves/s and the move -> state round trip (p50/p99). By default each
// connection moves as soon as it is answered (a closed loop: the round trip is
// then connections / throughput); --rate R paces each connection to R moves
// per second, so the latency is measured at a given offered load. --trace FILE
// writes each measured move's send time and round trip, to see the latency
// over time.
//
//   build/bench/server_load --tabula build/tabula --connections 1000 --seconds 10
//   build/bench/server_load --tabula build/tabula --connections 1000 --seconds 10 --rate 10
//
// Slow work beside the players, in the same run (issue 24):
//   --trace-fetchers N    N HTTP clients (a thread of their own) fetching
//                         GET /api/gridworld/trace?QUERY back to back
//                         (--trace-query, --trace-vary-seed: a new seed each
//                         fetch, so the server's cache cannot answer;
//                         Accept-Encoding: gzip as a browser sends it, but with
//                         --trace-identity); a refused fetch is sent again at
//                         once, whatever Retry-After says;
//   --checkers-games N    N more connections each playing checkers against the
//                         AI (first legal move, as soon as the AI has
//                         answered); the AI's reply time (from sending the move
//                         to the AI's state) is reported against
//                         --ai-movetime, which is passed to the server.
// Against a bare Beast echo server of the same shape (bench/ws_echo.cc):
//   --echo PATH           measures the echo server instead: each connection
//                         sends a move-shaped frame and waits for two frames;
//   --compare-echo PATH   measures tabula and the echo alternately, --rounds
//                         times each (default 3), in one run, and prints the
//                         ratio; the echo's replies are as long as the frames
//                         tabula sent in the round before;
//   --echo-no-idle-timeout  the echo without Beast's idle timeout.
//
// With --soak as its first argument it runs the soak test instead
// (bench/soak.h: reconnects, malformed frames, records checked in SQLite).
//
// The server runs one I/O thread unless --server-threads says otherwise: this
// generator takes most of a core itself, and on a 2-core machine a second I/O
// thread costs more in locking and wake-ups than it brings (docs/benchmarks.md).
//
// Frames are scanned as text, not parsed: the client shares the machine with
// the server, and a full JSON parse per frame would measure the client. What
// this and the soak share is bench/load_client.h.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench/load_client.h"
#include "bench/soak.h"
#include "server/ws_client.h"

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using namespace tabula::bench;

namespace {

struct Options {
  std::string tabula = "build/tabula";
  int connections = 1000;
  double seconds = 10;
  int server_threads = 1;
  double rate = 0;      // moves per second per connection; 0: as fast as answered
  bool persist = true;  // --no-db: the server keeps nothing (to see what the records cost)
  std::string db;       // --db URL: this (empty) database instead of a new SQLite file
  // --instances N: N `tabula serve --instance iK` over --db (PostgreSQL), the
  // connections dealt to them in turn as a balancer would (issue 26).
  int instances = 1;
  std::string trace;  // --trace FILE: each measured move's send time and round trip
  std::vector<std::string> serve_args;  // --serve-arg: more `tabula serve` flags
  // Slow work in the same run.
  int trace_fetchers = 0;
  std::string trace_query = "episodes=1000";
  bool trace_vary_seed = false;
  bool trace_gzip = true;  // --trace-identity: no Accept-Encoding
  int checkers_games = 0;
  double ai_movetime = 0;  // passed to the server when > 0
  // The echo.
  std::string echo;          // --echo PATH: measure the echo instead of tabula
  std::string compare_echo;  // --compare-echo PATH: both, alternately
  int rounds = 3;
  std::size_t reply_bytes = 420;
  bool echo_idle_timeout = true;  // --echo-no-idle-timeout: the echo without Beast's idle timer
};

enum class Kind { kTicTacToe, kCheckers, kEcho };

struct Totals {
  std::int64_t moves = 0;  // the clients' moves answered (tic-tac-toe or echo)
  std::int64_t games = 0;
  std::int64_t errors = 0;
  std::int64_t frames = 0, frame_bytes = 0;  // tic-tac-toe frames received while measuring
  std::vector<double> latencies_us;
  std::vector<Clock::time_point> sent_at;
  // Checkers against the AI: from sending the move to the AI's reply.
  std::int64_t checkers_games = 0;
  std::vector<double> ai_reply_ms;
  int connected = 0, idle_ready = 0;
  bool playing = false, stop = false;
};

class Player : public std::enable_shared_from_this<Player> {
 public:
  Player(net::io_context& io, Pacer& pacer, Totals& totals, unsigned short port, double rate,
         Kind kind)
      : ws_(io), pacer_(pacer), totals_(totals), port_(port), kind_(kind) {
    if (rate > 0 && kind != Kind::kCheckers) {
      interval_ =
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1 / rate));
    }
  }

  void start() {
    beast::get_lowest_layer(ws_).async_connect(
        tcp::endpoint(net::ip::make_address("127.0.0.1"), port_),
        [self = shared_from_this()](beast::error_code ec) {
          if (ec) return self->fail("connect", ec);
          beast::get_lowest_layer(self->ws_).socket().set_option(tcp::no_delay(true), ec);
          self->ws_.async_handshake("127.0.0.1", "/ws", [self](beast::error_code ec) {
            if (ec) return self->fail("handshake", ec);
            ++self->totals_.connected;
            if (self->kind_ == Kind::kEcho) {
              ++self->totals_.idle_ready;  // an echo has no hello
            } else {
              self->send(R"({"type":"hello","protocol":1,"name":"load"})");
            }
            self->read();
          });
        });
  }

  // Called once every connection is idle and measured. A paced connection
  // moves on a fixed schedule of slots, one per 1/rate from a random phase:
  // started together, connections would hit the server in bursts of every
  // connection at once; and a schedule taken from each actual send would let
  // one stall of this client shift every delayed connection to the same
  // moment, so that they stay bunched from then on.
  void play(double phase) {
    if (interval_.count() > 0) {
      next_slot_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(interval_ * phase);
    }
    if (kind_ == Kind::kEcho) return echo_next();
    new_game();
  }

 private:
  void fail(const char* what, beast::error_code ec) {
    if (totals_.errors++ < 5) std::cerr << "server_load: " << what << ": " << ec.message() << "\n";
  }

  void send(std::string text) {
    outgoing_.push_back(std::move(text));
    if (outgoing_.size() == 1) write();
  }
  void write() {
    ws_.async_write(net::buffer(outgoing_.front()),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      if (ec) return self->fail("write", ec);
                      self->outgoing_.erase(self->outgoing_.begin());
                      if (!self->outgoing_.empty()) self->write();
                    });
  }

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        if (!self->totals_.stop) self->fail("read", ec);
        return;
      }
      const auto data = self->buffer_.cdata();  // a flat_buffer is one piece
      self->on_frame({static_cast<const char*>(data.data()), data.size()});
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }

  void new_game() {
    if (totals_.stop) return;
    send(kind_ == Kind::kCheckers
             ? R"({"type":"new_game","game":"checkers","opponent":"ai","side":"first"})"
             : R"({"type":"new_game","game":"tictactoe","opponent":"ai","side":"first"})");
  }

  // The echo: a frame shaped like a move request, answered by two frames.
  void echo_next() {
    if (totals_.stop) return;
    move_id_ = ++next_id_;
    std::string move = R"({"type":"move","game_id":"g0000018f3a2b4c5d","move":"4","id":)" +
                       std::to_string(move_id_) + "}";
    frames_seen_ = 0;
    waiting_ = true;
    schedule(std::move(move));
  }

  void sample() {
    ++totals_.moves;
    if (totals_.playing) {
      totals_.latencies_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - sent_).count());
      totals_.sent_at.push_back(sent_);
    }
  }

  // Keys are searched without their opening quote: a frame is mostly quotes,
  // and a search stops to compare at every occurrence of the key's first byte.
  void on_frame(std::string_view text) {
    if (kind_ == Kind::kEcho) {
      if (totals_.playing) {
        ++totals_.frames;
        totals_.frame_bytes += static_cast<std::int64_t>(text.size());
      }
      if (waiting_ && ++frames_seen_ == 2) {
        waiting_ = false;
        sample();
        echo_next();
      }
      return;
    }
    const auto type = after(text, R"(type":")");
    if (type.starts_with("welcome")) {
      ++totals_.idle_ready;
      return;
    }
    if (type.starts_with("error")) {
      if (totals_.errors++ < 5) std::cerr << "server_load: " << text << "\n";
      return;
    }
    if (kind_ == Kind::kTicTacToe && totals_.playing) {
      ++totals_.frames;
      totals_.frame_bytes += static_cast<std::int64_t>(text.size());
    }
    if (type.starts_with("game_started")) {
      const auto id = after(text, R"(game_id":")");
      game_id_ = std::string(id.substr(0, id.find('"')));
    }
    // A state (alone or inside game_started). A reply's id is its last field.
    const auto id_at = text.rfind(R"("id":)");
    if (id_at != std::string_view::npos && waiting_) {
      int reply_id = -1;
      std::from_chars(text.data() + id_at + 5, text.data() + text.size(), reply_id);
      if (reply_id == move_id_) {
        waiting_ = false;
        if (kind_ == Kind::kTicTacToe) sample();
        if (kind_ == Kind::kCheckers) ai_pending_ = true;
      }
    } else if (id_at == std::string_view::npos && ai_pending_ && type.starts_with("state")) {
      ai_pending_ = false;  // the AI's move
      if (totals_.playing) {
        totals_.ai_reply_ms.push_back(
            std::chrono::duration<double, std::milli>(Clock::now() - sent_).count());
      }
    }
    const auto status = after(text, R"(status":")");
    if (!status.starts_with("ongoing")) {
      if (!status.empty()) {
        ai_pending_ = false;
        ++(kind_ == Kind::kCheckers ? totals_.checkers_games : totals_.games);
        new_game();
      }
      return;
    }
    if (waiting_ || !after(text, R"(to_move":)").starts_with("0")) return;
    const auto legal = after(text, R"(legal_moves":[")");
    if (legal.empty()) return;
    move_id_ = ++next_id_;
    waiting_ = true;
    std::string move = R"({"type":"move","game_id":")" + game_id_ + R"(","move":")" +
                       std::string(legal.substr(0, legal.find('"'))) + R"(","id":)" +
                       std::to_string(move_id_) + "}";
    schedule(std::move(move));
  }

  // Paced: the move goes in its slot, or at once if its slot has passed
  // (the round trip is then timed from now, when the move could first go).
  void schedule(std::string move) {
    if (interval_.count() > 0) {
      const auto slot = next_slot_;
      next_slot_ += interval_;
      if (Clock::now() < slot) {
        pacer_.at(slot, [self = shared_from_this(), move = std::move(move)]() mutable {
          self->send_move(std::move(move));
        });
        return;
      }
    }
    send_move(std::move(move));
  }

  void send_move(std::string move) {
    if (totals_.stop) return;
    sent_ = Clock::now();
    send(std::move(move));
  }

  websocket::stream<beast::tcp_stream> ws_;
  Pacer& pacer_;
  Clock::duration interval_{0};
  Clock::time_point next_slot_{};
  Totals& totals_;
  unsigned short port_;
  Kind kind_;
  beast::flat_buffer buffer_;
  std::vector<std::string> outgoing_;
  std::string game_id_;
  int next_id_ = 0, move_id_ = -1, frames_seen_ = 0;
  bool waiting_ = false, ai_pending_ = false;
  Clock::time_point sent_;
};

// HTTP clients fetching the grid-world trace back to back on a thread of
// their own (keep-alive; a refused or failed fetch is retried at once, as a
// client that ignores Retry-After would).
class TraceFetchers {
 public:
  TraceFetchers(unsigned short port, int count, std::string query, bool vary_seed, bool gzip)
      : port_(port), query_(std::move(query)), vary_seed_(vary_seed), gzip_(gzip) {
    for (int i = 0; i < count; ++i) fetchers_.push_back(std::make_shared<Fetcher>(*this, i));
    for (auto& fetcher : fetchers_) fetcher->connect();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~TraceFetchers() { stop(); }

  void measure(bool on) {
    std::lock_guard lock(mutex_);
    measuring_ = on;
  }
  void stop() {
    if (!thread_.joinable()) return;
    stopping_ = true;
    io_.stop();
    thread_.join();
  }
  void report(double elapsed) {
    std::lock_guard lock(mutex_);
    std::string statuses;
    for (const auto& [status, count] : statuses_) {
      statuses +=
          (statuses.empty() ? "" : ", ") + std::to_string(count) + " x " + std::to_string(status);
    }
    std::printf(
        "trace fetchers: %zu, GET /api/gridworld/trace?%s%s%s: %.1f answers/s (%s), %.1f MB/s, "
        "200 body %.0f KB; answer time p50 %.1f ms, p99 %.1f ms\n",
        fetchers_.size(), query_.c_str(), vary_seed_ ? " (a new seed each fetch)" : "",
        gzip_ ? " (gzip)" : " (identity)", static_cast<double>(answers_) / elapsed,
        statuses.empty() ? "none" : statuses.c_str(), static_cast<double>(bytes_) / elapsed / 1e6,
        ok_ > 0 ? static_cast<double>(ok_bytes_) / static_cast<double>(ok_) / 1e3 : 0.0,
        percentile(times_ms_, 0.5), percentile(times_ms_, 0.99));
  }

 private:
  struct Fetcher : std::enable_shared_from_this<Fetcher> {
    Fetcher(TraceFetchers& owner, int index) : owner(owner), stream(owner.io_), index(index) {}
    void connect() {
      stream.async_connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), owner.port_),
                           [self = shared_from_this()](beast::error_code ec) {
                             if (ec) return self->retry();
                             self->fetch();
                           });
    }
    void retry() {
      if (owner.stopping_) return;
      beast::error_code ignored;
      stream.socket().close(ignored);
      connect();
    }
    void fetch() {
      if (owner.stopping_) return;
      std::string target = "/api/gridworld/trace?" + owner.query_;
      if (owner.vary_seed_) {
        target += "&seed=" + std::to_string(owner.next_seed_.fetch_add(1) * 64 + index + 1);
      }
      request = {http::verb::get, target, 11};
      request.set(http::field::host, "127.0.0.1");
      if (owner.gzip_) request.set(http::field::accept_encoding, "gzip, deflate");
      response.emplace();
      response->body_limit(64 * 1024 * 1024);
      started = Clock::now();
      http::async_write(stream, request,
                        [self = shared_from_this()](beast::error_code ec, std::size_t) {
                          if (ec) return self->retry();
                          http::async_read(self->stream, self->buffer, *self->response,
                                           [self](beast::error_code ec, std::size_t bytes) {
                                             if (ec) return self->retry();
                                             self->owner.record(self->response->get().result_int(),
                                                                bytes, self->started);
                                             if (!self->response->get().keep_alive())
                                               return self->retry();
                                             self->fetch();
                                           });
                        });
    }
    TraceFetchers& owner;
    beast::tcp_stream stream;
    int index;
    beast::flat_buffer buffer;
    http::request<http::empty_body> request;
    std::optional<http::response_parser<http::string_body>> response;
    Clock::time_point started;
  };

  void record(unsigned status, std::size_t bytes, Clock::time_point started) {
    std::lock_guard lock(mutex_);
    if (!measuring_) return;
    ++answers_;
    ++statuses_[status];
    bytes_ += static_cast<std::int64_t>(bytes);
    if (status == 200) {
      ++ok_;
      ok_bytes_ += static_cast<std::int64_t>(bytes);
    }
    times_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - started).count());
  }

  net::io_context io_;
  unsigned short port_;
  std::string query_;
  bool vary_seed_;
  bool gzip_;  // Accept-Encoding: gzip, as a browser sends it
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> next_seed_{0};
  std::vector<std::shared_ptr<Fetcher>> fetchers_;
  std::thread thread_;
  std::mutex mutex_;
  bool measuring_ = false;
  std::int64_t answers_ = 0, bytes_ = 0, ok_ = 0, ok_bytes_ = 0;
  std::map<unsigned, std::int64_t> statuses_;
  std::vector<double> times_ms_;
};

// One line per measured move: when it was sent (ms into the measurement) and
// its round trip (us), to see how the latency moves over time.
void write_trace(const std::string& path, const Totals& totals, Clock::time_point start) {
  std::ofstream out(path);
  for (std::size_t i = 0; i < totals.sent_at.size(); ++i) {
    out << std::chrono::duration<double, std::milli>(totals.sent_at[i] - start).count() << ' '
        << totals.latencies_us[i] << '\n';
  }
  if (!out) std::cerr << "server_load: cannot write " << path << "\n";
}

struct RunResult {
  double moves_per_second = 0;
  double mean_frame_bytes = 0;
};

// One measurement: a server (tabula, or the echo at `echo`), the connections,
// the warm-up and the measured window; prints its figures.
RunResult run_once(const Options& options, const std::string& echo) {
  const bool is_echo = !echo.empty();
  const std::string file =
      (std::filesystem::temp_directory_path() / ("tabula_load_" + std::to_string(getpid()) + ".db"))
          .string();
  const std::string db = options.db.empty() ? file : options.db;
  ServerChild child{options.tabula,         options.persist ? db : "",
                    options.server_threads, options.connections + options.checkers_games + 100,
                    options.serve_args,     {}};
  if (options.ai_movetime > 0) {
    child.extra_args.push_back("--ai-movetime");
    child.extra_args.push_back(std::to_string(options.ai_movetime));
  }
  if (is_echo) {
    child.command = {echo,
                     "--port",
                     "0",
                     "--threads",
                     std::to_string(options.server_threads),
                     "--reply-bytes",
                     std::to_string(options.reply_bytes)};
  }
  std::vector<pid_t> pids;
  std::vector<unsigned short> ports;
  const int instances = is_echo ? 1 : std::max(1, options.instances);
  for (int i = 0; i < instances; ++i) {
    ServerChild one = child;
    if (instances > 1) {
      std::string name = "i";
      name += std::to_string(i + 1);
      one.extra_args.insert(one.extra_args.end(), {"--instance", name});
      // The first trains the tic-tac-toe model the others then find.
      if (i > 0) one.extra_args.push_back("--no-train");
    }
    const auto [started, started_port] = spawn_server(one);
    pids.push_back(started);
    ports.push_back(started_port);
  }
  const pid_t pid = pids.front();
  const unsigned short port = ports.front();
  const auto summed = [&](auto measure) {
    double total = 0;
    for (const pid_t each : pids) total += static_cast<double>(measure(each));
    return total;
  };
  if (instances > 1) std::printf("tabula: %d instances over %s\n", instances, db.c_str());
  net::io_context io;
  Pacer pacer(io);
  Totals totals;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long rss_before = static_cast<long>(summed(rss_kib));
  std::vector<std::shared_ptr<Player>> players;
  const Kind kind = is_echo ? Kind::kEcho : Kind::kTicTacToe;
  for (int i = 0; i < options.connections; ++i) {
    players.push_back(
        std::make_shared<Player>(io, pacer, totals, ports[i % ports.size()], options.rate, kind));
    players.back()->start();
  }
  const int checkers = is_echo ? 0 : options.checkers_games;
  for (int i = 0; i < checkers; ++i) {
    players.push_back(
        std::make_shared<Player>(io, pacer, totals, port, options.rate, Kind::kCheckers));
    players.back()->start();
  }
  const int total = static_cast<int>(players.size());
  // Open and greet every connection, then measure the idle server.
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (totals.idle_ready + totals.errors < total && Clock::now() < deadline) {
    io.run_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const long rss_idle = static_cast<long>(summed(rss_kib));
  std::printf("%s: connections: %d open, %lld errors\n", is_echo ? "echo" : "tabula",
              totals.idle_ready, static_cast<long long>(totals.errors));
  std::printf("server memory: %ld KiB before, %ld KiB with %d idle connections: %.1f KiB each\n",
              rss_before, rss_idle, totals.idle_ready,
              static_cast<double>(rss_idle - rss_before) / std::max(1, totals.idle_ready));
  std::optional<TraceFetchers> fetchers;
  if (options.trace_fetchers > 0 && !is_echo) {
    fetchers.emplace(port, options.trace_fetchers, options.trace_query, options.trace_vary_seed,
                     options.trace_gzip);
  }
  // Warm up for a second, then measure.
  std::mt19937_64 phases(2026);
  std::uniform_real_distribution<double> phase(0, 1);
  for (auto& player : players) player->play(phase(phases));
  io.run_for(std::chrono::seconds(1));
  totals.playing = true;
  if (fetchers) fetchers->measure(true);
  const std::int64_t moves_before = totals.moves, games_before = totals.games;
  const std::int64_t checkers_before = totals.checkers_games;
  const auto start = Clock::now();
  const double load_before = load_average();
  const double server_cpu_before = summed(cpu_seconds), client_cpu_before = cpu_seconds(getpid());
  const double server_sleeps_before = summed(voluntary_switches);
  const double server_waits_before = summed(run_queue_seconds);
  io.run_for(std::chrono::milliseconds(static_cast<long>(options.seconds * 1000)));
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  totals.playing = false;
  if (fetchers) fetchers->measure(false);
  const double server_cpu = summed(cpu_seconds) - server_cpu_before;
  const double server_sleeps = summed(voluntary_switches) - server_sleeps_before;
  const double server_waits = summed(run_queue_seconds) - server_waits_before;
  const double client_cpu = cpu_seconds(getpid()) - client_cpu_before;
  totals.stop = true;
  if (!options.trace.empty()) write_trace(options.trace, totals, start);
  const double moves = static_cast<double>(totals.moves - moves_before);
  if (is_echo) {
    std::printf("load: %.0f echo requests/s (two frames back each) over %.1f s\n", moves / elapsed,
                elapsed);
  } else {
    std::printf(
        "load: %.0f client moves/s (%.0f with the AI's replies), %.0f games/s over %.1f s\n",
        moves / elapsed, 2 * moves / elapsed,
        static_cast<double>(totals.games - games_before) / elapsed, elapsed);
  }
  std::printf(
      "move -> state round trip: p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, p99.9 %.2f ms, max %.2f "
      "ms (%zu samples)\n",
      percentile(totals.latencies_us, 0.50) / 1000, percentile(totals.latencies_us, 0.90) / 1000,
      percentile(totals.latencies_us, 0.99) / 1000, percentile(totals.latencies_us, 0.999) / 1000,
      percentile(totals.latencies_us, 1.0) / 1000, totals.latencies_us.size());
  if (checkers > 0) {
    const double limit_ms = options.ai_movetime * 1000;
    const auto late = std::count_if(totals.ai_reply_ms.begin(), totals.ai_reply_ms.end(),
                                    [&](double ms) { return ms > 1.5 * limit_ms; });
    std::printf(
        "checkers against the AI: %d games at once, %lld finished; %zu AI replies: p50 %.1f ms, "
        "p99 %.1f ms, max %.1f ms; %lld over 1.5 x the %.0f ms limit\n",
        checkers, static_cast<long long>(totals.checkers_games - checkers_before),
        totals.ai_reply_ms.size(), percentile(totals.ai_reply_ms, 0.5),
        percentile(totals.ai_reply_ms, 0.99), percentile(totals.ai_reply_ms, 1.0),
        static_cast<long long>(late), limit_ms);
  }
  if (fetchers) {
    fetchers->stop();
    fetchers->report(elapsed);
  }
  std::printf(
      "cpu: server %.2f cores, this client %.2f cores (of %ld); server threads slept %.0f "
      "times/s, waited %.2f s for a CPU; load average %.2f -> %.2f\n",
      server_cpu / elapsed, client_cpu / elapsed, sysconf(_SC_NPROCESSORS_ONLN),
      server_sleeps / elapsed, server_waits, load_before, load_average());
  // Whether the store kept up: what it still had queued when the load stopped.
  const auto health =
      is_echo
          ? nlohmann::json()
          : nlohmann::json::parse(tabula::server::http_get(port, "/healthz").body, nullptr, false);
  if (health.is_object() && health["database"].is_object()) {
    std::printf("store: %s, %lld writes queued at the end, %lld failed batches\n",
                health["database"].value("backend", "?").c_str(),
                static_cast<long long>(health["database"].value("queued_writes", 0)),
                static_cast<long long>(health["database"].value("write_failures", 0)));
  }
  int status = 0;
  for (const pid_t each : pids) kill(each, SIGTERM);
  for (const pid_t each : pids) waitpid(each, each == pid ? &status : nullptr, 0);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(file + suffix);
  std::printf("server exit status after SIGTERM: %d\n",
              WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  std::fflush(stdout);
  RunResult result;
  result.moves_per_second = moves / elapsed;
  if (totals.frames > 0) {
    result.mean_frame_bytes =
        static_cast<double>(totals.frame_bytes) / static_cast<double>(totals.frames);
  }
  return result;
}

double median(std::vector<double> values) {
  return percentile(values, 0.5);
}

int usage() {
  std::cerr
      << "usage: server_load [--tabula PATH] [--connections N] [--seconds S] "
         "[--server-threads N] [--rate MOVES_PER_S_PER_CONNECTION] [--no-db | --db URL "
         "[--instances N]] "
         "[--trace FILE] [--serve-arg FLAG]...\n"
         "         [--trace-fetchers N [--trace-query Q] [--trace-vary-seed] [--trace-identity]]\n"
         "         [--checkers-games N] [--ai-movetime S]\n"
         "         [--echo PATH | --compare-echo PATH [--rounds N]] [--reply-bytes B]\n"
         "         [--echo-no-idle-timeout]\n"
         "       server_load --soak ... (server_load --soak --help)\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string_view(argv[1]) == "--soak") return run_soak(argc - 1, argv + 1);
  Options options;
  for (int i = 1; i < argc; i += 2) {
    std::string flag = argv[i];
    if (flag == "--no-db") {
      options.persist = false;
      --i;
      continue;
    }
    if (flag == "--echo-no-idle-timeout") {
      options.echo_idle_timeout = false;
      --i;
      continue;
    }
    if (flag == "--trace-identity") {
      options.trace_gzip = false;
      --i;
      continue;
    }
    if (flag == "--trace-vary-seed") {
      options.trace_vary_seed = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) return usage();
    const std::string value = argv[i + 1];
    if (flag == "--tabula")
      options.tabula = value;
    else if (flag == "--connections")
      options.connections = std::atoi(value.c_str());
    else if (flag == "--seconds")
      options.seconds = std::atof(value.c_str());
    else if (flag == "--rate")
      options.rate = std::atof(value.c_str());
    else if (flag == "--trace")
      options.trace = value;
    else if (flag == "--server-threads")
      options.server_threads = std::atoi(value.c_str());
    else if (flag == "--instances")
      options.instances = std::stoi(value);
    else if (flag == "--db")
      options.db = value;
    else if (flag == "--serve-arg")
      options.serve_args.push_back(value);
    else if (flag == "--trace-fetchers")
      options.trace_fetchers = std::atoi(value.c_str());
    else if (flag == "--trace-query")
      options.trace_query = value;
    else if (flag == "--checkers-games")
      options.checkers_games = std::atoi(value.c_str());
    else if (flag == "--ai-movetime")
      options.ai_movetime = std::atof(value.c_str());
    else if (flag == "--echo")
      options.echo = value;
    else if (flag == "--compare-echo")
      options.compare_echo = value;
    else if (flag == "--rounds")
      options.rounds = std::max(1, std::atoi(value.c_str()));
    else if (flag == "--reply-bytes")
      options.reply_bytes = static_cast<std::size_t>(std::atol(value.c_str()));
    else
      return usage();
  }
  if (options.compare_echo.empty()) {
    run_once(options, options.echo);
    return 0;
  }
  // Tabula and the echo alternately, so that both see the same phases of a
  // shared machine; the echo's replies as long as tabula's frames were.
  std::vector<double> tabula, echo;
  for (int round = 1; round <= options.rounds; ++round) {
    std::printf("--- round %d of %d: tabula\n", round, options.rounds);
    const RunResult t = run_once(options, "");
    if (t.mean_frame_bytes > 0) options.reply_bytes = static_cast<std::size_t>(t.mean_frame_bytes);
    std::printf("--- round %d of %d: echo (%zu-byte replies)\n", round, options.rounds,
                options.reply_bytes);
    const RunResult e = run_once(options, options.compare_echo);
    tabula.push_back(t.moves_per_second);
    echo.push_back(e.moves_per_second);
    std::printf("round %d: tabula %.0f client moves/s, echo %.0f requests/s: %.2fx\n", round,
                t.moves_per_second, e.moves_per_second,
                e.moves_per_second > 0 ? t.moves_per_second / e.moves_per_second : 0.0);
  }
  std::printf("median: tabula %.0f, echo %.0f: %.2fx\n", median(tabula), median(echo),
              median(echo) > 0 ? median(tabula) / median(echo) : 0.0);
  return 0;
}
