// Load generator for the game server (issue 5): starts `tabula serve` as a child
// process on a free loopback port (a fresh database, so the first start trains
// the tic-tac-toe model), opens N WebSocket connections (Beast, one client
// thread), measures the server's memory per idle connection, then has every
// connection play tic-tac-toe against the AI for a while and reports moves/s and
// the move -> state round trip (p50/p99). By default each connection moves as
// soon as it is answered (a closed loop: the round trip is then connections /
// throughput); --rate R paces each connection to R moves per second, so the
// latency is measured at a given offered load. --trace FILE writes each
// measured move's send time and round trip, to see the latency over time.
//
//   build/bench/server_load --tabula build/tabula --connections 1000 --seconds 10
//   build/bench/server_load --tabula build/tabula --connections 1000 --seconds 10 --rate 10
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

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench/load_client.h"
#include "bench/soak.h"
#include "server/ws_client.h"

namespace beast = boost::beast;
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
  std::string trace;    // --trace FILE: each measured move's send time and round trip
};

struct Totals {
  std::int64_t moves = 0;  // the clients' moves answered
  std::int64_t games = 0;
  std::int64_t errors = 0;
  std::vector<double> latencies_us;
  std::vector<Clock::time_point> sent_at;
  int connected = 0, idle_ready = 0;
  bool playing = false, stop = false;
};

class Player : public std::enable_shared_from_this<Player> {
 public:
  Player(net::io_context& io, Pacer& pacer, Totals& totals, unsigned short port, double rate)
      : ws_(io), pacer_(pacer), totals_(totals), port_(port) {
    if (rate > 0) {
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
            self->send(R"({"type":"hello","protocol":1,"name":"load"})");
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
    if (interval_.count() == 0) return new_game();
    next_slot_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(interval_ * phase);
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
    send(R"({"type":"new_game","game":"tictactoe","opponent":"ai","side":"first"})");
  }

  // Keys are searched without their opening quote: a frame is mostly quotes,
  // and a search stops to compare at every occurrence of the key's first byte.
  void on_frame(std::string_view text) {
    const auto type = after(text, R"(type":")");
    if (type.starts_with("welcome")) {
      ++totals_.idle_ready;
      return;
    }
    if (type.starts_with("error")) {
      if (totals_.errors++ < 5) std::cerr << "server_load: " << text << "\n";
      return;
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
        ++totals_.moves;
        if (totals_.playing) {
          totals_.latencies_us.push_back(
              std::chrono::duration<double, std::micro>(Clock::now() - sent_).count());
          totals_.sent_at.push_back(sent_);
        }
      }
    }
    const auto status = after(text, R"(status":")");
    if (!status.starts_with("ongoing")) {
      if (!status.empty()) {
        ++totals_.games;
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
                       std::string(1, legal[0]) + R"(","id":)" + std::to_string(move_id_) + "}";
    // Paced: the move goes in its slot, or at once if its slot has passed
    // (the round trip is then timed from now, when the move could first go).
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
    sent_ = Clock::now();
    send(std::move(move));
  }

  websocket::stream<beast::tcp_stream> ws_;
  Pacer& pacer_;
  Clock::duration interval_{0};
  Clock::time_point next_slot_{};
  Totals& totals_;
  unsigned short port_;
  beast::flat_buffer buffer_;
  std::vector<std::string> outgoing_;
  std::string game_id_;
  int next_id_ = 0, move_id_ = -1;
  bool waiting_ = false;
  Clock::time_point sent_;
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
    if (i + 1 >= argc) flag.clear();
    if (flag == "--tabula")
      options.tabula = argv[i + 1];
    else if (flag == "--connections")
      options.connections = std::atoi(argv[i + 1]);
    else if (flag == "--seconds")
      options.seconds = std::atof(argv[i + 1]);
    else if (flag == "--rate")
      options.rate = std::atof(argv[i + 1]);
    else if (flag == "--trace")
      options.trace = argv[i + 1];
    else if (flag == "--server-threads")
      options.server_threads = std::atoi(argv[i + 1]);
    else if (flag == "--db")
      options.db = argv[i + 1];
    else {
      std::cerr << "usage: server_load [--tabula PATH] [--connections N] [--seconds S] "
                   "[--server-threads N] [--rate MOVES_PER_S_PER_CONNECTION] [--no-db | --db URL] "
                   "[--trace FILE]\n"
                   "       server_load --soak ... (server_load --soak --help)\n";
      return 2;
    }
  }
  const std::string file =
      (std::filesystem::temp_directory_path() / ("tabula_load_" + std::to_string(getpid()) + ".db"))
          .string();
  const std::string db = options.db.empty() ? file : options.db;
  const auto [pid, port] = spawn_server({options.tabula,
                                         options.persist ? db : "",
                                         options.server_threads,
                                         options.connections + 100,
                                         {}});
  net::io_context io;
  Pacer pacer(io);
  Totals totals;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long rss_before = rss_kib(pid);
  std::vector<std::shared_ptr<Player>> players;
  for (int i = 0; i < options.connections; ++i) {
    players.push_back(std::make_shared<Player>(io, pacer, totals, port, options.rate));
    players.back()->start();
  }
  // Open and greet every connection, then measure the idle server.
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (totals.idle_ready + totals.errors < options.connections && Clock::now() < deadline) {
    io.run_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const long rss_idle = rss_kib(pid);
  std::printf("connections: %d open, %lld errors\n", totals.idle_ready,
              static_cast<long long>(totals.errors));
  std::printf("server memory: %ld KiB before, %ld KiB with %d idle connections: %.1f KiB each\n",
              rss_before, rss_idle, totals.idle_ready,
              static_cast<double>(rss_idle - rss_before) / std::max(1, totals.idle_ready));
  // Warm up for a second, then measure.
  std::mt19937_64 phases(2026);
  std::uniform_real_distribution<double> phase(0, 1);
  for (auto& player : players) player->play(phase(phases));
  io.run_for(std::chrono::seconds(1));
  totals.playing = true;
  const std::int64_t moves_before = totals.moves, games_before = totals.games;
  const auto start = Clock::now();
  const double server_cpu_before = cpu_seconds(pid), client_cpu_before = cpu_seconds(getpid());
  const double server_sleeps_before = voluntary_switches(pid);
  io.run_for(std::chrono::milliseconds(static_cast<long>(options.seconds * 1000)));
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  totals.playing = false;
  totals.stop = true;
  const double server_cpu = cpu_seconds(pid) - server_cpu_before;
  const double server_sleeps = voluntary_switches(pid) - server_sleeps_before;
  if (!options.trace.empty()) write_trace(options.trace, totals, start);
  const double client_cpu = cpu_seconds(getpid()) - client_cpu_before;
  const double moves = static_cast<double>(totals.moves - moves_before);
  std::printf("load: %.0f client moves/s (%.0f with the AI's replies), %.0f games/s over %.1f s\n",
              moves / elapsed, 2 * moves / elapsed,
              static_cast<double>(totals.games - games_before) / elapsed, elapsed);
  std::printf(
      "move -> state round trip: p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, p99.9 %.2f ms (%zu "
      "samples)\n",
      percentile(totals.latencies_us, 0.50) / 1000, percentile(totals.latencies_us, 0.90) / 1000,
      percentile(totals.latencies_us, 0.99) / 1000, percentile(totals.latencies_us, 0.999) / 1000,
      totals.latencies_us.size());
  std::printf(
      "cpu: server %.2f cores, this client %.2f cores (of %ld); server threads slept %.0f "
      "times/s\n",
      server_cpu / elapsed, client_cpu / elapsed, sysconf(_SC_NPROCESSORS_ONLN),
      server_sleeps / elapsed);
  // Whether the store kept up: what it still had queued when the load stopped.
  const auto health =
      nlohmann::json::parse(tabula::server::http_get(port, "/healthz").body, nullptr, false);
  if (health.is_object() && health["database"].is_object()) {
    std::printf("store: %s, %lld writes queued at the end, %lld failed batches\n",
                health["database"].value("backend", "?").c_str(),
                static_cast<long long>(health["database"].value("queued_writes", 0)),
                static_cast<long long>(health["database"].value("write_failures", 0)));
  }
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(file + suffix);
  std::printf("server exit status after SIGTERM: %d\n",
              WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  return 0;
}
