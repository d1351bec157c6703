#include "server/server.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/signal_set.hpp>
#include <chrono>
#include <future>
#include <thread>
#include <vector>

#include "server/cluster.h"
#include "server/context.h"
#include "server/io_mailbox.h"
#include "server/listener.h"
#include "server/lobby.h"
#include "server/log.h"
#include "server/tournaments.h"
#include "server/training_feed.h"
#include "store/game_store.h"
#include "store/models.h"
#include "store/serve_lock.h"
#include "store/url.h"

namespace tabula::server {

namespace net = boost::asio;

namespace {
// The work pool's threads yield to the I/O threads, less than the AI's searches do.
constexpr int kWorkNice = 5;

// An I/O thread runs a few microseconds per wake-up. Linux's EEVDF scheduler
// (6.6 and later) lets a thread ask for a short slice (sched_attr's
// sched_runtime, 0.1 ms here against the 3 ms default): its deadlines come
// sooner, so on waking it preempts a thread that is using its long slice (a
// search, a trace, another program) instead of waiting for that slice to end.
// Nothing needs a privilege; an older kernel ignores the field.
void ask_short_slices() {
  struct {  // struct sched_attr, its first version (the kernel's ABI; glibc has no wrapper)
    std::uint32_t size;
    std::uint32_t sched_policy;
    std::uint64_t sched_flags;
    std::int32_t sched_nice;
    std::uint32_t sched_priority;
    std::uint64_t sched_runtime, sched_deadline, sched_period;
  } attr{};
  static_assert(sizeof attr == 48);
  attr.size = sizeof attr;
  attr.sched_policy = SCHED_OTHER;
  errno = 0;
  attr.sched_nice = getpriority(PRIO_PROCESS, 0);
  attr.sched_runtime = 100'000;  // ns
  syscall(SYS_sched_setattr, 0, &attr, 0);
}
}  // namespace

std::string default_instance_name(unsigned short port) {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == 0)
    std::snprintf(host, sizeof host, "tabula");
  // Only letters, digits and . _ : - (cluster::instance_name_problem).
  std::string name;
  for (const char* c = host; *c; ++c) {
    const bool fine =
        std::isalnum(static_cast<unsigned char>(*c)) || *c == '.' || *c == '_' || *c == '-';
    name += fine ? *c : '-';
  }
  name = name.substr(0, 30);
  // The port asked for (0 included), not the one bound: a server restarted
  // as it was started is the same instance, and goes on with its own games.
  return name + ":" + std::to_string(port);
}

std::string default_web_root() {
  return TABULA_WEB_ROOT;
}

struct Server::Impl {
  explicit Impl(ServerOptions opts) : options(std::move(opts)) {
    if (options.web_root.empty()) options.web_root = default_web_root();
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    if (options.threads <= 0) options.threads = cores;
    // A core's worth of threads left for I/O: on 2 cores one search thread.
    if (options.ai_threads <= 0) options.ai_threads = std::max(1, cores - 1);
  }
  // The director goes before the lobby: the lobby must not tell it anything
  // from then on (a start that failed half way never ran stop()).
  ~Impl() {
    work_pool.reset();  // its jobs use the lobby and the store
    if (lobby) {
      lobby->stop();
      lobby->set_tournament_host(nullptr);
      lobby->set_training_feed(nullptr);
    }
  }

  ServerOptions options;
  // The hint tells Asio how many threads run it (as Beast's examples do): with
  // one, handlers posted from the I/O thread skip the shared queue and waking.
  net::io_context io{options.threads};
  IoMailbox mailbox{io};  // destroyed before io: what it still holds may own sockets
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work;
  std::optional<store::ServeLock> serve_lock;  // released after the store has closed
  std::unique_ptr<GameStore> store;
  std::shared_ptr<store::ModelLibrary> models;  // the AI's models, /api/models
  std::unique_ptr<Lobby> lobby;
  std::unique_ptr<Cluster> cluster;          // a server of several; after the lobby it feeds
  std::unique_ptr<Tournaments> tournaments;  // destroyed before the lobby it calls
  std::unique_ptr<TrainingFeed> training;    // the trainings as they run, for subscribers
  std::shared_ptr<ServerContext> context;
  // Slow requests (ServerContext::work), at a slightly lower priority than the
  // I/O threads: what they compute (a trace, a file read) must not delay moves.
  std::unique_ptr<WorkQueue> work_pool;
  std::shared_ptr<Listener> listener;
  std::vector<std::thread> threads;
  unsigned short port = 0;
  bool started = false, stopped = false;
};

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

Server::~Server() {
  stop();
}

unsigned short Server::port() const {
  return impl_->port;
}

Result<StartInfo> Server::start() {
  Impl& s = *impl_;
  set_logging(s.options.log);
  if (s.options.instance.empty()) s.options.instance = default_instance_name(s.options.port);
  bool several = false;
  if (!s.options.db_path.empty()) {
    auto url = store::parse_database_url(s.options.db_path);
    if (!url) return url.failure();
    several = url->backend == store::Backend::kPostgres;
    auto lock = store::ServeLock::acquire(s.options.db_path, s.options.instance);
    if (!lock) return lock.failure();
    s.serve_lock.emplace(std::move(lock).value());
    store::GameStoreOptions store_options;
    store_options.log = [](const std::string& line) { log_line(line); };
    auto opened = GameStore::open(s.options.db_path, std::move(store_options));
    if (!opened) return opened.failure();
    s.store = std::move(opened).value();
    auto models = store::ModelLibrary::open(s.options.db_path);
    if (!models) return models.failure();
    s.models = std::move(models).value();
  }
  LobbyOptions lobby_options;
  lobby_options.max_games_per_player = s.options.max_games_per_connection;
  lobby_options.ai.models = s.models;
  lobby_options.ai.search_movetime = s.options.ai_movetime;
  lobby_options.ai.endgame_dir = s.options.endgame_dir;
  lobby_options.ai.hash_mb = s.options.ai_hash_mb;
  lobby_options.ai.search_threads = s.options.ai_search_threads;
  lobby_options.ai.book = s.options.ai_book;
  lobby_options.disconnect_grace = s.options.disconnect_grace;
  lobby_options.ai_threads = s.options.ai_threads;
  lobby_options.ai_nice = s.options.ai_nice;
  s.lobby = std::make_unique<Lobby>(lobby_options, s.store.get());
  if (several) {
    ClusterOptions cluster_options;
    cluster_options.url = s.options.db_path;
    cluster_options.instance = s.options.instance;
    cluster_options.lease = std::chrono::milliseconds(
        static_cast<std::int64_t>(std::max(0.3, s.options.lease_seconds) * 1000));
    auto cluster = Cluster::open(cluster_options, *s.store);
    if (!cluster) return cluster.failure();
    s.cluster = std::move(cluster).value();
    s.lobby->set_cluster(s.cluster.get());
  }
  s.tournaments = std::make_unique<Tournaments>(*s.lobby, s.store.get());
  s.lobby->set_tournament_host(s.tournaments.get());
  s.training = std::make_unique<TrainingFeed>(s.models);
  s.lobby->set_training_feed(s.training.get());
  // The tournaments first: the games the lobby restores may end at once, and
  // their results must find their tournament. In a server of several the
  // director runs on the instance that holds its lock; another takes it over
  // (restores and resumes it then) when that one is gone.
  const bool director = !s.cluster || s.cluster->director();
  if (director) {
    auto running = s.tournaments->restore();
    if (!running) return make_error(running.error());
  }
  auto restored = s.lobby->restore();
  if (!restored) return make_error(restored.error());
  s.lobby->load_default_ais();
  if (director) s.tournaments->resume();
  if (s.cluster) {
    s.cluster->on_director([&s] {
      if (auto running = s.tournaments->restore(); !running) {
        log_line("tournament director: " + running.error());
        return;
      }
      s.tournaments->resume();
    });
    s.cluster->on_director_lost([&s] { s.tournaments->stop(); });
    s.cluster->start(*s.lobby);
  }

  s.context = std::make_shared<ServerContext>(s.options);
  s.context->lobby = s.lobby.get();
  s.context->cluster = s.cluster.get();
  s.context->instance = s.options.instance;
  if (s.cluster)
    s.context->holds_director = [cluster = s.cluster.get()] { return cluster->director(); };
  s.context->models = s.models;
  s.work_pool = std::make_unique<WorkQueue>(
      WorkQueue::Options{static_cast<unsigned>(std::max(1, s.options.work_threads)), kWorkNice,
                         static_cast<std::size_t>(std::max(1, s.options.work_queue))});
  s.context->work = s.work_pool.get();
  s.context->mailbox = &s.mailbox;
  s.mailbox.start();
  boost::system::error_code ec;
  const auto address = net::ip::make_address(s.options.host, ec);
  if (ec) return make_error("bad --host '" + s.options.host + "': " + ec.message());
  auto listener = Listener::bind(s.io, {address, s.options.port}, s.context);
  if (!listener) return make_error(listener.error());
  s.listener = std::move(listener).value();
  s.port = s.listener->port();
  s.listener->run();
  s.work.emplace(s.io.get_executor());
  for (int i = 0; i < s.options.threads; ++i) {
    s.threads.emplace_back([&s] {
      on_io_thread = true;
      ask_short_slices();
      s.io.run();
    });
  }
  s.started = true;
  log_line("serving on http://" + s.options.host + ":" + std::to_string(s.port) + "/ (" +
           std::to_string(*restored) + " unfinished games restored)");
  return StartInfo{s.port, *restored};
}

void Server::stop() {
  Impl& s = *impl_;
  if (!s.started || s.stopped) return;
  s.stopped = true;
  log_line("shutting down: closing connections");
  // No tournament game starts or is forfeited from here on: the bots are
  // being disconnected by the shutdown, not leaving.
  s.tournaments->stop();
  s.training->stop();
  s.lobby->stop();
  s.context->stopping = true;
  s.listener->stop();
  std::vector<std::shared_ptr<Closable>> sessions;
  {
    std::lock_guard lock(s.context->mutex);
    for (const auto& [key, weak] : s.context->sessions) {
      if (auto session = weak.lock()) sessions.push_back(std::move(session));
    }
  }
  for (const auto& session : sessions) session->shutdown();
  sessions.clear();
  {
    std::unique_lock lock(s.context->mutex);
    s.context->all_closed.wait_for(lock, std::chrono::duration<double>(s.options.shutdown_grace),
                                   [&] { return s.context->connections == 0; });
  }
  s.work.reset();
  s.mailbox.stop();
  s.io.stop();
  for (auto& thread : s.threads) thread.join();
  s.threads.clear();
  // No session runs now; a slow request being served ends first (its answer
  // is posted to an io_context that no longer runs), the waiting ones are dropped.
  s.context->work = nullptr;
  s.work_pool.reset();
  if (s.store) {
    s.store->flush();
    if (s.store->write_failures() > 0) log_line("some game records could not be written");
  }
  // Every record is written: the other instances may take this one's games.
  if (s.cluster) s.cluster->stop();
  // Every record is written: another server may have the database now.
  s.serve_lock.reset();
  log_line("stopped");
  flush_log();
}

void Server::run_until_signal() {
  std::promise<int> signalled;
  net::signal_set signals(impl_->io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code& ec, int number) {
    if (!ec) signalled.set_value(number);
  });
  const int number = signalled.get_future().get();
  log_line(std::string("received ") + (number == SIGINT ? "SIGINT" : "SIGTERM"));
  signals.cancel();
  stop();
}

}  // namespace tabula::server
