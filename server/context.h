// What every connection of one server shares: the options, the lobby, the count
// of open connections and the live sessions that shutdown must close, the pool
// that answers slow requests, the HTTP rate limits and the cache of costly
// answers. Free of Beast; owned by Server::Impl, which outlives every session.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "server/lobby.h"
#include "server/lru_cache.h"
#include "server/rate_limit.h"
#include "server/server.h"
#include "server/work_queue.h"
#include "store/models.h"

namespace tabula::server {

class IoMailbox;
class Cluster;

// An HTTP answer worth keeping (server/http.cc): a static file, a grid-world trace.
struct CachedAnswer {
  int status = 200;
  std::string content_type;
  std::shared_ptr<const std::string> body;
  std::string etag;  // quoted, strong; "" for none
  // The body gzipped, for the clients that accept it (text that shrinks), and
  // its own ETag (a strong ETag names one representation); null if none.
  std::shared_ptr<const std::string> gzipped;
  std::string gzipped_etag;
};

// A connection that shutdown can close (posted to its own strand).
class Closable {
 public:
  virtual ~Closable() = default;
  virtual void shutdown() = 0;
};

struct ServerContext {
  explicit ServerContext(const ServerOptions& server_options)
      : options(server_options),
        http_limits(server_options.http_rate),
        answers(server_options.http_cache_bytes, [](const CachedAnswer& answer) {
          // A failure that may pass (a file that could not be read) is not kept.
          return answer.status >= 500 ? ComputedCache<CachedAnswer>::kDoNotKeep
                                      : (answer.body ? answer.body->size() : 0) +
                                            (answer.gzipped ? answer.gzipped->size() : 0) +
                                            answer.content_type.size() + 2 * answer.etag.size();
        }) {}

  ServerOptions options;
  Lobby* lobby = nullptr;
  // A server of several (server/cluster.h): null when alone. Its name either way.
  Cluster* cluster = nullptr;
  std::string instance;
  std::function<bool()> holds_director = [] { return true; };
  std::shared_ptr<const store::ModelLibrary> models;  // null: the server keeps no database
  std::atomic<bool> stopping{false};
  // The pool for requests too slow for an I/O thread (Server::Impl owns it and
  // stops it before the lobby goes): HTTP answers but /healthz, and the
  // WebSocket requests Lobby::needs_worker names.
  WorkQueue* work = nullptr;
  // How other threads hand work to the I/O threads (server/io_mailbox.h);
  // Server::Impl owns it. Beast-free here: only a pointer.
  IoMailbox* mailbox = nullptr;
  AddressLimiter http_limits;           // per client address, plain HTTP
  ComputedCache<CachedAnswer> answers;  // files and traces, bounded in bytes

  std::mutex mutex;
  std::condition_variable all_closed;
  int connections = 0;
  std::unordered_map<Closable*, std::weak_ptr<Closable>> sessions;

  void add_session(Closable* key, std::weak_ptr<Closable> session) {
    std::lock_guard lock(mutex);
    sessions[key] = std::move(session);
  }
  void remove_session(Closable* key) {
    std::lock_guard lock(mutex);
    sessions.erase(key);
  }
};

// Counts one open connection for as long as it lives (moved from the HTTP
// session to the WebSocket session on upgrade).
class ConnectionSlot {
 public:
  explicit ConnectionSlot(std::shared_ptr<ServerContext> context) : context_(std::move(context)) {
    std::lock_guard lock(context_->mutex);
    over_limit_ = ++context_->connections > context_->options.max_connections;
  }
  ~ConnectionSlot() {
    if (!context_) return;
    std::lock_guard lock(context_->mutex);
    if (--context_->connections == 0) context_->all_closed.notify_all();
  }
  ConnectionSlot(ConnectionSlot&& other) noexcept
      : context_(std::move(other.context_)), over_limit_(other.over_limit_) {}
  ConnectionSlot& operator=(ConnectionSlot&&) = delete;
  bool over_limit() const { return over_limit_; }
  ServerContext& context() const { return *context_; }
  const std::shared_ptr<ServerContext>& shared() const { return context_; }

 private:
  std::shared_ptr<ServerContext> context_;
  bool over_limit_ = false;
};

}  // namespace tabula::server
