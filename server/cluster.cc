#include "server/cluster.h"

#include <algorithm>
#include <limits>

#include <nlohmann/json.hpp>

#include "server/lease.h"
#include "server/log.h"
#include "store/cluster.h"
#include "store/database.h"
#include "store/game_store.h"

namespace tabula::server {

using SteadyClock = std::chrono::steady_clock;

namespace {

std::int64_t unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// LISTEN takes an identifier: quoted, so an instance's name may hold ':' and '.'.
std::string quoted(const std::string& name) {
  std::string text = "\"";
  for (const char c : name) text += c == '"' ? std::string("\"\"") : std::string(1, c);
  return text + "\"";
}

std::string listen_sql(const std::string& instance) {
  return "LISTEN " + quoted(cluster::kEventsChannel) + "; LISTEN " +
         quoted(cluster::kPresenceChannel) + "; LISTEN " +
         quoted(cluster::direct_channel(instance));
}

Result<std::unique_ptr<store::Connection>> connect(const std::string& url) {
  auto parsed = store::parse_database_url(url);
  if (!parsed) return parsed.failure();
  return store::connect(*parsed, store::Access::kWrite);
}

}  // namespace

// A client of another instance, for one request forwarded from there: what
// the lobby sends it goes back to that instance, for that connection.
class Cluster::Proxy final : public Client {
 public:
  Proxy(Cluster& cluster, cluster::Origin origin, protocol::RequestId answers)
      : cluster_(cluster), origin_(std::move(origin)), answers_(std::move(answers)) {}
  void send(std::shared_ptr<const std::string> frame) override {
    cluster_.send(
        cluster::direct_channel(origin_.instance),
        cluster::encode(cluster::Direct{cluster::Reply{origin_.client, *frame, answers_}}));
  }
  const cluster::Origin* origin() const override { return &origin_; }

 private:
  Cluster& cluster_;
  cluster::Origin origin_;
  protocol::RequestId answers_;
};

Result<std::unique_ptr<Cluster>> Cluster::open(ClusterOptions options, GameStore& store) {
  if (auto problem = cluster::instance_name_problem(options.instance); !problem.empty()) {
    return make_error(problem);
  }
  auto heartbeat = connect(options.url);
  if (!heartbeat) return heartbeat.failure();
  if ((*heartbeat)->backend() != store::Backend::kPostgres) {
    return make_error("several instances need PostgreSQL (--db postgresql://...), not " +
                      options.url);
  }
  auto listener = connect(options.url);
  if (!listener) return listener.failure();
  auto sender = connect(options.url);
  if (!sender) return sender.failure();
  std::unique_ptr<Cluster> cluster(
      new Cluster(std::move(options), store, std::move(heartbeat).value(),
                  std::move(listener).value(), std::move(sender).value()));
  store::ClusterRepository repository(*cluster->heartbeat_db_);
  auto director = repository.try_director_lock();
  if (!director) return director.failure();
  cluster->director_ = *director;
  auto number = repository.register_instance(cluster->instance(), cluster->started_ms_,
                                             static_cast<int>(Lobby::kIdStride));
  if (!number) return number.failure();
  cluster->number_ = *number;
  if (auto beat = repository.heartbeat(cluster->instance(), cluster->started_ms_, *director);
      !beat) {
    return beat.failure();
  }
  // A single server's games (from before it had company) have no owner.
  if (auto taken = repository.take_over("", cluster->instance(), 0); !taken) {
    return taken.failure();
  } else if (!taken->empty()) {
    log_line("cluster: " + std::to_string(taken->size()) + " games of a single server taken");
  }
  // Those of instances gone before this one started: judged at once (its
  // connection is new; the database has been there to beat on). They are
  // restored with the rest of this instance's games.
  std::int64_t now = 0;
  auto rows = repository.instances(&now);
  if (!rows) return rows.failure();
  (void)cluster->take_over_gone(repository, *rows, now, true);
  // What the first heartbeat would have found: who is alive, who directs.
  if (auto seen = repository.instances(&now); seen) cluster->remember(*seen, now);
  cluster->last_beat_ns_ =
      std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now().time_since_epoch())
          .count();
  return cluster;
}

Cluster::Cluster(ClusterOptions options, GameStore& store,
                 std::unique_ptr<store::Connection> heartbeat,
                 std::unique_ptr<store::Connection> listener,
                 std::unique_ptr<store::Connection> sender)
    : options_(std::move(options)),
      store_(store),
      heartbeat_db_(std::move(heartbeat)),
      listener_db_(std::move(listener)),
      sender_db_(std::move(sender)),
      started_ms_(unix_ms()) {
  if (options_.forward_timeout.count() <= 0) options_.forward_timeout = 2 * options_.lease;
}

Cluster::~Cluster() {
  stop();
}

void Cluster::start(Lobby& lobby) {
  lobby_ = &lobby;
  if (auto listening = listener_db_->exec(listen_sql(instance())); !listening) {
    log_line("cluster: cannot listen: " + listening.error());
  }
  // Which bots the others have (tournament seats), and ours to them.
  send(cluster::kPresenceChannel,
       cluster::encode(cluster::Presence{cluster::Presence::Kind::kWho, instance(), "", ""}));
  for (const auto& [id, name] : lobby.local_bots()) bot_present(id, name, true);
  {
    std::lock_guard lock(mutex_);
    connected_ = true;
  }
  listener_ = std::thread([this] { listen_loop(); });
  sender_ = std::thread([this] { send_loop(); });
  heartbeat_ = std::thread([this] { heartbeat_loop(); });
  log_line("cluster: instance " + instance() + " (lease " + std::to_string(options_.lease.count()) +
           " ms)");
}

void Cluster::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto* thread : {&listener_, &sender_, &heartbeat_}) {
    if (thread->joinable()) thread->join();
  }
  // The others take this instance's games at their next heartbeat. Its
  // records are written first (the server flushes its store before this).
  if (lobby_) {
    store::ClusterRepository repository(*heartbeat_db_);
    if (auto retired = repository.heartbeat(instance(), started_ms_, false); retired) {
      auto statement =
          heartbeat_db_->prepare("UPDATE instances SET heartbeat_ms = 0 WHERE name = ?");
      if (statement) {
        (*statement)->bind_text(1, instance());
        (void)(*statement)->run();
      }
    }
  }
}

bool Cluster::lease_valid() const {
  if (!others_alive_) return true;  // nobody who could have taken this one's games
  const auto since =
      SteadyClock::now().time_since_epoch() - std::chrono::nanoseconds(last_beat_ns_.load());
  return since < options_.lease * 2 / 3;
}

ClusterHealth Cluster::health() const {
  std::lock_guard lock(mutex_);
  ClusterHealth health;
  health.instance = options_.instance;
  for (const auto& [name, beat] : alive_) {
    health.instances_alive += beat >= db_now_ms_ - options_.lease.count();
  }
  health.connected = connected_;
  health.events_heard = events_heard_;
  health.forwarded = forwarded_;
  health.adopted = adopted_;
  return health;
}

void Cluster::publish(std::string event, bool soon) {
  // In the store's next transaction, after the writes of this change.
  store_.notify(cluster::kEventsChannel, std::move(event), soon);
}

void Cluster::interested(const std::string& owner, const std::string& game_id) {
  send(cluster::direct_channel(owner),
       cluster::encode(cluster::Direct{cluster::Interest{instance(), game_id}}));
}

bool Cluster::forward(const std::string& owner, const std::shared_ptr<Client>& client,
                      const std::string& player_name, const protocol::Request& request) {
  std::uint64_t number;
  {
    std::lock_guard lock(mutex_);
    // An owner that missed two heartbeats is taken for gone already: the
    // client hears so at once rather than after the forward's timeout.
    const auto it = alive_.find(owner);
    if (it == alive_.end() || it->second < db_now_ms_ - options_.lease.count() / 3) return false;
    auto [known, added] = client_numbers_.try_emplace(client.get(), next_client_ + 1);
    if (added) ++next_client_;
    number = known->second;
    clients_[number] = client;
    pending_.push_back({number, request.id, SteadyClock::now() + options_.forward_timeout, owner});
    ++forwarded_;
  }
  send(cluster::direct_channel(owner),
       cluster::encode(cluster::Direct{cluster::Forward{
           {instance(), number}, client->player_id, player_name, request, {}, false}}));
  return true;
}

bool Cluster::forward_to_director(const std::shared_ptr<Client>& client,
                                  const std::string& player_name, bool admin,
                                  const protocol::Request& request) {
  std::string director;
  std::uint64_t number;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [name, beat] : alive_) {
      if (directors_.contains(name) && beat >= db_now_ms_ - options_.lease.count() / 3) {
        director = name;
      }
    }
    if (director.empty() || request.frame.empty()) return false;
    auto [known, added] = client_numbers_.try_emplace(client.get(), next_client_ + 1);
    if (added) ++next_client_;
    number = known->second;
    clients_[number] = client;
    director_of_client_[client.get()] = director;
    pending_.push_back(
        {number, request.id, SteadyClock::now() + options_.forward_timeout, director});
    ++forwarded_;
  }
  cluster::Forward forward{
      {instance(), number}, client->player_id, player_name, {}, request.frame, admin};
  forward.request.id = request.id;
  send(cluster::direct_channel(director), cluster::encode(cluster::Direct{forward}));
  return true;
}

void Cluster::bot_present(const std::string& player_id, const std::string& name, bool on) {
  using Kind = cluster::Presence::Kind;
  send(cluster::kPresenceChannel, cluster::encode(cluster::Presence{on ? Kind::kOn : Kind::kOff,
                                                                    instance(), player_id, name}));
}

void Cluster::client_gone(const Client& client) {
  std::string director;
  std::uint64_t number = 0;
  {
    std::lock_guard lock(mutex_);
    const auto it = director_of_client_.find(&client);
    if (it == director_of_client_.end()) return;
    director = it->second;
    director_of_client_.erase(it);
    if (const auto known = client_numbers_.find(&client); known != client_numbers_.end()) {
      number = known->second;
    }
  }
  send(cluster::direct_channel(director),
       cluster::encode(cluster::Direct{cluster::Goodbye{{instance(), number}}}));
}

std::shared_ptr<Client> Cluster::local_client(std::uint64_t number) {
  std::lock_guard lock(mutex_);
  const auto it = clients_.find(number);
  return it == clients_.end() ? nullptr : it->second.lock();
}

void Cluster::send(const std::string& channel, std::string payload) {
  {
    std::lock_guard lock(mutex_);
    outbox_.emplace_back(channel, std::move(payload));
  }
  wake_.notify_all();
}

void Cluster::send_loop() {
  std::deque<std::pair<std::string, std::string>> batch;
  while (true) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !outbox_.empty(); });
      if (stopping_ && outbox_.empty()) return;
      batch.swap(outbox_);
    }
    // One round trip for what has gathered: a transaction of NOTIFYs.
    store::ClusterRepository repository(*sender_db_);
    Result<Unit> sent = sender_db_->begin();
    for (const auto& [channel, payload] : batch) {
      if (!sent) break;
      sent = repository.notify(channel, payload);
    }
    if (sent) sent = sender_db_->commit();
    if (!sent) {
      sender_db_->rollback();
      log_line("cluster: cannot send " + std::to_string(batch.size()) +
               " messages: " + sent.error());
      if (store::fault_of(sent) == store::Fault::kConnectionLost) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        (void)sender_db_->reconnect();
      }
    }
    batch.clear();
  }
}

void Cluster::listen_loop() {
  bool lost = false;
  while (true) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
    }
    if (lost) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      if (!listener_db_->reconnect().ok()) continue;
      if (!listener_db_->exec(listen_sql(instance())).ok()) {
        continue;
      }
      lost = false;
      log_line("cluster: listening again; catching up from the database");
      lobby_->catch_up();
    }
    auto heard = listener_db_->wait_notifications(100);
    if (!heard) {
      if (store::fault_of(heard) == store::Fault::kConnectionLost) {
        log_line("cluster: lost the listening connection: " + heard.error());
        lost = true;
      }
      continue;
    }
    for (const auto& notification : *heard) hear(notification);
    expire_forwards();
  }
}

void Cluster::hear(const store::Notification& notification) {
  if (notification.channel == cluster::kEventsChannel) {
    auto events = cluster::decode_events(notification.payload);
    if (!events) {
      log_line("cluster: " + events.error());
      return;
    }
    {
      std::lock_guard lock(mutex_);
      events_heard_ += static_cast<std::int64_t>(events->size());
    }
    for (const auto& event : *events) lobby_->apply_event(event);
    return;
  }
  if (notification.channel == cluster::kPresenceChannel) {
    auto presence = cluster::decode_presence(notification.payload);
    if (!presence) {
      log_line("cluster: " + presence.error());
      return;
    }
    // Every instance says "who" when it starts: this one is not alone from
    // then on, though its heartbeat may not have seen the other's row yet.
    if (presence->instance != instance()) others_alive_ = true;
    lobby_->presence(*presence);
    return;
  }
  auto message = cluster::decode_direct(notification.payload);
  if (!message) {
    log_line("cluster: " + message.error());
    return;
  }
  if (auto* forward = std::get_if<cluster::Forward>(&*message)) {
    lobby_->know_player(forward->player_id, forward->player_name,
                        forward->admin ? Role::kAdmin : Role::kPlayer);
    if (!forward->frame.empty()) {  // for the director: kept, for what follows
      auto parsed = protocol::parse_request(forward->frame);
      std::shared_ptr<Client> proxy;
      {
        std::lock_guard lock(mutex_);
        auto& kept = proxies_[{forward->from.instance, forward->from.client}];
        if (!kept) kept = std::make_shared<Proxy>(*this, forward->from, "");
        proxy = kept;
      }
      proxy->player_id = forward->player_id;
      if (auto* request = std::get_if<protocol::Request>(&parsed)) {
        lobby_->handle(proxy, *request);
      } else {
        proxy->send(std::make_shared<const std::string>(
            protocol::error(std::get<protocol::ErrorReply>(parsed))));
      }
      return;
    }
    auto proxy = std::make_shared<Proxy>(*this, forward->from, forward->request.id);
    proxy->player_id = forward->player_id;
    lobby_->handle(proxy, forward->request);
  } else if (auto* interest = std::get_if<cluster::Interest>(&*message)) {
    lobby_->interest(interest->instance, interest->game_id);
  } else if (auto* goodbye = std::get_if<cluster::Goodbye>(&*message)) {
    std::shared_ptr<Client> proxy;
    {
      std::lock_guard lock(mutex_);
      const auto it = proxies_.find({goodbye->from.instance, goodbye->from.client});
      if (it == proxies_.end()) return;
      proxy = std::move(it->second);
      proxies_.erase(it);
    }
    lobby_->disconnected(proxy);
  } else if (auto* reply = std::get_if<cluster::Reply>(&*message)) {
    if (reply->answers.empty()) {
      // From the director's stand-in, which serves many requests: the id is
      // the frame's own.
      const auto frame = nlohmann::json::parse(reply->frame, nullptr, false);
      if (frame.is_object() && frame.contains("id")) reply->answers = frame["id"].dump();
    }
    std::shared_ptr<Client> client;
    {
      std::lock_guard lock(mutex_);
      std::erase_if(pending_, [&](const Pending& pending) {
        return pending.client == reply->client && pending.id == reply->answers;
      });
      if (const auto it = clients_.find(reply->client); it != clients_.end()) {
        client = it->second.lock();
      }
    }
    if (client) client->send(std::make_shared<const std::string>(std::move(reply->frame)));
  }
}

void Cluster::expire_forwards(const std::string& gone) {
  std::vector<std::pair<std::shared_ptr<Client>, protocol::RequestId>> late;
  {
    std::lock_guard lock(mutex_);
    const auto now = SteadyClock::now();
    std::erase_if(pending_, [&](const Pending& pending) {
      // Sent to an instance that has gone, or that has no row any more (another
      // instance took it over): it will not answer.
      const bool unanswerable = pending.owner == gone || !alive_.contains(pending.owner);
      if (pending.deadline > now && !unanswerable) return false;
      if (const auto it = clients_.find(pending.client); it != clients_.end()) {
        if (auto client = it->second.lock()) late.emplace_back(std::move(client), pending.id);
      }
      return true;
    });
    // Connections gone, and no longer waited on: forgotten.
    for (auto it = clients_.begin(); it != clients_.end();) {
      if (it->second.expired()) {
        it = clients_.erase(it);
      } else {
        ++it;
      }
    }
    std::erase_if(client_numbers_,
                  [&](const auto& entry) { return !clients_.contains(entry.second); });
  }
  for (const auto& [client, id] : late) {
    client->send(std::make_shared<const std::string>(protocol::error(
        protocol::ErrorCode::kUnavailable,
        "the instance that runs this game did not answer; another takes it over within "
        "seconds: try again shortly",
        id)));
  }
}

void Cluster::heartbeat_loop() {
  const auto interval = options_.lease / 6;
  while (true) {
    {
      std::unique_lock lock(mutex_);
      if (wake_.wait_for(lock, interval, [&] { return stopping_; })) return;
    }
    beat();
  }
}

void Cluster::beat() {
  store::ClusterRepository repository(*heartbeat_db_);
  if (director_unsure_) {
    auto locked = repository.try_director_lock();
    if (!locked) return;  // the database is still away
    director_unsure_ = false;
    if (!*locked) {
      // Another instance took the director while this one could not reach
      // the database: this one's stops, for good (docs/deploy.md).
      director_ = false;
      director_given_up_ = true;
      log_line("cluster: another instance runs the tournament director now: it stops here");
      if (on_director_lost_) on_director_lost_();
    }
  }
  // The lease runs from when the heartbeat was sent: a process stopped
  // after it (a pause, a swap storm) must not count the time from its answer.
  const auto sent = SteadyClock::now();
  auto beat = repository.heartbeat(instance(), started_ms_, director_);
  if (!beat && store::fault_of(beat) != store::Fault::kConnectionLost) {
    // Taken for gone (its row deleted with its games taken): this instance
    // registers again; its games are mirrors now (the announcements of their
    // new owners say so).
    log_line("cluster: " + beat.error() + "; registering again");
    if (auto number = repository.register_instance(instance(), started_ms_,
                                                   static_cast<int>(Lobby::kIdStride));
        number) {
      number_ = *number;
      // The games it ran may be another's now: those become mirrors first.
      if (auto owned = repository.owned_games(instance()); owned) lobby_->keep_only(*owned);
      beat = repository.heartbeat(instance(), started_ms_, director_);
    }
  }
  std::int64_t now = 0;
  auto rows =
      beat ? repository.instances(&now) : Result<std::vector<store::InstanceRow>>(beat.failure());
  if (!rows) {
    bool was_connected;
    {
      std::lock_guard lock(mutex_);
      was_connected = connected_;
      connected_ = false;
    }
    if (was_connected) log_line("cluster: heartbeat failed: " + rows.error());
    if (store::fault_of(rows) == store::Fault::kConnectionLost) {
      // The director's lock went with the connection: it is taken again at
      // the next beat, unless another instance has it by then.
      if (director_) director_unsure_ = true;
      if (heartbeat_db_->reconnect().ok()) back_at_ms_ = -1;  // set at the next beat
    }
    return;
  }
  if (back_at_ms_ == -1) back_at_ms_ = now;
  remember(*rows, now);
  last_beat_ns_ =
      std::chrono::duration_cast<std::chrono::nanoseconds>(sent.time_since_epoch()).count();
  others_alive_ = std::any_of(rows->begin(), rows->end(), [&](const store::InstanceRow& row) {
    return row.name != instance() && row.heartbeat_ms >= now - options_.lease.count();
  });
  for (const auto& row : *rows) {
    if (row.heartbeat_ms >= now - options_.lease.count()) gone_seen_.erase(row.name);
  }
  const auto taken =
      take_over_gone(repository, *rows, now, may_judge(back_at_ms_, now, options_.lease.count()));
  if (!taken.empty()) {
    {
      std::lock_guard lock(mutex_);
      adopted_ += static_cast<std::int64_t>(taken.size());
    }
    lobby_->adopt(taken);
  }
  // What was forwarded to the gone will not be answered: the clients hear
  // so now (and send again, to the new owner), not after the timeout.
  std::vector<std::string> gone;
  {
    std::lock_guard lock(mutex_);
    gone.swap(gone_now_);
  }
  for (const auto& name : gone) expire_forwards(name);
  // The director, when the instance that ran it has gone: after the games
  // above are adopted, and with every other game in the database known here
  // (a game its former director started may not have been announced yet),
  // so that the director finds each slot's game where it is.
  if (!director_ && !director_given_up_) {
    if (auto locked = repository.try_director_lock(); locked && *locked) {
      director_ = true;
      log_line("cluster: instance " + instance() + " runs the tournament director now");
      lobby_->catch_up();
      if (on_director_) on_director_();
    }
  }
}

void Cluster::remember(const std::vector<store::InstanceRow>& rows, std::int64_t now) {
  std::lock_guard lock(mutex_);
  connected_ = true;
  db_now_ms_ = now;
  alive_.clear();
  directors_.clear();
  for (const auto& row : rows) {
    alive_[row.name] = row.heartbeat_ms;
    if (row.director) directors_.insert(row.name);
  }
}

std::vector<std::string> Cluster::take_over_gone(store::ClusterRepository& repository,
                                                 const std::vector<store::InstanceRow>& rows,
                                                 std::int64_t now, bool by_lease) {
  const auto lease = options_.lease.count();
  const auto stale = gone_instances(rows, instance(), now, lease);
  std::vector<std::string> ids;
  for (const auto& row : rows) {
    if (row.name == instance()) continue;
    // A process that has gone has let its serve lock go: its games are
    // taken at once. One that hangs, or whose machine or network is lost,
    // keeps it (for a while) but stops beating: taken after the lease.
    auto exited = repository.instance_has_gone(row.name);
    if (!exited) {
      log_line("cluster: " + exited.error());
      return ids;
    }
    const bool late = by_lease && std::find(stale.begin(), stale.end(), row.name) != stale.end();
    if (!*exited && !late) continue;
    auto taken = repository.take_over(
        row.name, instance(), *exited ? std::numeric_limits<std::int64_t>::max() : now - lease);
    if (*exited) (void)repository.release_instance(row.name);
    if (!taken) {
      log_line("cluster: taking over instance " + row.name + ": " + taken.error());
      continue;
    }
    log_line("cluster: instance " + row.name + " is gone (" +
             (*exited ? std::string("its process has exited") : "no heartbeat for a lease") +
             "): " + std::to_string(taken->size()) + " of its games are this instance's");
    if (lobby_ && !gone_seen_.contains(row.name)) {
      gone_seen_.insert(row.name);
      lobby_->instance_gone(row.name);  // its bots are away until they come back elsewhere
      std::lock_guard lock(mutex_);
      std::erase_if(proxies_, [&](const auto& entry) { return entry.first.first == row.name; });
    }
    ids.insert(ids.end(), taken->begin(), taken->end());
    std::lock_guard lock(mutex_);
    alive_.erase(row.name);  // nothing more is forwarded to it
    gone_now_.push_back(row.name);
  }
  return ids;
}

}  // namespace tabula::server
