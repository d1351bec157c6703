// What every connection of one server shares: the options, the lobby, the count
// of open connections and the live sessions that shutdown must close. Free of
// Beast; owned by Server::Impl, which outlives every session.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <unordered_map>

#include "server/lobby.h"
#include "server/server.h"
#include "store/models.h"

namespace tabula::server {

// A connection that shutdown can close (posted to its own strand).
class Closable {
 public:
  virtual ~Closable() = default;
  virtual void shutdown() = 0;
};

struct ServerContext {
  ServerOptions options;
  Lobby* lobby = nullptr;
  std::shared_ptr<const store::ModelLibrary> models;  // null: the server keeps no database
  std::atomic<bool> stopping{false};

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
