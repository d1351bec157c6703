// One instance of a server of several over one PostgreSQL (docs/deploy.md).
//
// Each instance keeps a heartbeat row fresh; each ongoing game has one owner,
// the instance that runs it (its clock, its AI, its moves' writes). The owner
// announces every change in the transaction that writes it (NOTIFY), and
// every instance mirrors the others' games for its own clients; a move, a
// resignation or a join on a mirror goes to the owner on its channel and the
// answer comes back the same way. An instance whose heartbeat is older than
// the lease is gone: one of the others takes its games (one UPDATE that only
// one can win) and runs them on from their last committed move.
//
// Three threads and three connections of its own, so that none waits on
// another: the listener (LISTEN, then the lobby), the sender (direct
// messages, at once rather than in the next group commit), the heartbeat
// (and the take-overs). The lease and the decisions are server/lease.h.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "server/lobby.h"
#include "store/backend.h"
#include "store/cluster.h"

namespace tabula::server {

struct ClusterOptions {
  std::string url;       // the database (PostgreSQL)
  std::string instance;  // this instance's name
  // An instance whose heartbeat is older than this is gone; heartbeats come
  // six times as often.
  std::chrono::milliseconds lease{3000};
  // A forwarded request unanswered for this long is answered unavailable
  // (0: twice the lease). Only a last resort: the owner may still apply it,
  // so what is forwarded to an owner known to be gone is answered at once.
  std::chrono::milliseconds forward_timeout{0};
};

struct ClusterHealth {
  std::string instance;
  int instances_alive = 0;  // this one included
  bool connected = false;
  std::int64_t events_heard = 0, forwarded = 0, adopted = 0;
};

class Cluster final : public ClusterLink {
 public:
  // Connects, says this instance is alive and takes the games of instances
  // already gone (and a single server's, which have no owner); then start().
  static Result<std::unique_ptr<Cluster>> open(ClusterOptions options, GameStore& store);
  ~Cluster() override;  // stop()

  // Starts listening and heartbeats for `lobby`, which must have restored.
  void start(Lobby& lobby);
  // A graceful stop: the heartbeat says this instance is gone, so the others
  // take its games at once rather than after the lease.
  void stop();
  ClusterHealth health() const;

  // --- ClusterLink ---
  const std::string& instance() const override { return options_.instance; }
  void publish(std::string event, bool soon) override;
  void interested(const std::string& owner, const std::string& game_id) override;
  bool forward(const std::string& owner, const std::shared_ptr<Client>& client,
               const std::string& player_name, const protocol::Request& request) override;
  std::shared_ptr<Client> local_client(std::uint64_t number) override;
  bool director() const override { return director_.load(); }
  int number() const override { return number_.load(); }
  bool lease_valid() const override;
  bool forward_to_director(const std::shared_ptr<Client>& client, const std::string& player_name,
                           bool admin, const protocol::Request& request) override;
  void bot_present(const std::string& player_id, const std::string& name, bool on) override;
  void client_gone(const Client& client) override;

  // Called on the heartbeat thread when this instance takes the director
  // over (the one that held it is gone); not when it holds it from the start.
  void on_director(std::function<void()> start) { on_director_ = std::move(start); }
  // Called when the director's lock is lost with its connection.
  void on_director_lost(std::function<void()> stop) { on_director_lost_ = std::move(stop); }

 private:
  class Proxy;
  Cluster(ClusterOptions options, GameStore& store, std::unique_ptr<store::Connection> heartbeat,
          std::unique_ptr<store::Connection> listener, std::unique_ptr<store::Connection> sender);
  void listen_loop();
  void send_loop();
  void heartbeat_loop();
  // One pass of the heartbeat: renews this instance's row, finds the gone.
  void beat();
  // Takes the games of the instances that have gone (by their serve lock, or
  // by the lease when `by_lease`); their ids.
  std::vector<std::string> take_over_gone(store::ClusterRepository& repository,
                                          const std::vector<store::InstanceRow>& rows,
                                          std::int64_t now, bool by_lease);
  // What the instances table says, for forward() and health().
  void remember(const std::vector<store::InstanceRow>& rows, std::int64_t now);
  void hear(const store::Notification& notification);
  void send(const std::string& channel, std::string payload);
  // Forwarded requests past their time (or, `gone` given, those sent to
  // that instance) are answered unavailable: the client sends them again.
  void expire_forwards(const std::string& gone = "");

  ClusterOptions options_;
  GameStore& store_;
  Lobby* lobby_ = nullptr;
  std::unique_ptr<store::Connection> heartbeat_db_, listener_db_, sender_db_;
  const std::int64_t started_ms_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::deque<std::pair<std::string, std::string>> outbox_;  // (channel, payload)
  // This instance's connections that forwarded a request, by number.
  std::uint64_t next_client_ = 0;
  std::unordered_map<const Client*, std::uint64_t> client_numbers_;
  std::unordered_map<std::uint64_t, std::weak_ptr<Client>> clients_;
  struct Pending {
    std::uint64_t client;
    protocol::RequestId id;
    std::chrono::steady_clock::time_point deadline;
    std::string owner;  // the instance it went to
  };
  std::vector<Pending> pending_;
  std::map<std::string, std::int64_t> alive_;  // instance -> heartbeat (database clock)
  std::int64_t db_now_ms_ = 0;
  // When the heartbeat's connection came back (the database's clock; -1: at
  // the next beat; 0: never lost). The heartbeat thread's own.
  std::int64_t back_at_ms_ = 0;
  bool connected_ = false;
  std::int64_t events_heard_ = 0, forwarded_ = 0, adopted_ = 0;
  // The director: held (the advisory lock on the heartbeat's connection), and
  // given up for good once that connection was lost while holding it.
  std::atomic<bool> director_{false};
  std::atomic<int> number_{0};
  // When the heartbeat last succeeded, and whether other instances were alive then.
  std::atomic<std::int64_t> last_beat_ns_{0};
  std::atomic<bool> others_alive_{false};
  bool director_given_up_ = false;
  bool director_unsure_ = false;  // the lock's connection was lost meanwhile
  std::function<void()> on_director_, on_director_lost_;
  std::set<std::string> directors_;    // instances whose row says they run it
  std::set<std::string> gone_seen_;    // the heartbeat thread's: gone instances handled
  std::vector<std::string> gone_now_;  // taken over in this beat (mutex_)
  // Persistent stand-ins for the clients of other instances whose tournament
  // requests this director serves (a subscription outlives its request).
  std::map<std::pair<std::string, std::uint64_t>, std::shared_ptr<Client>> proxies_;
  // Which instances each client of this one has sent tournament requests to.
  std::unordered_map<const Client*, std::string> director_of_client_;

  std::thread listener_, sender_, heartbeat_;
};

}  // namespace tabula::server
