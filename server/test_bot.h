// A bot for the tournament tests: a WebSocket client on its own thread that
// plays the first legal move of every position where it is to move (protocol
// v1, as an outside bot would), or misbehaves as told. It reconnects by
// itself when the server goes away, so it also plays through restarts.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/accounts.h"
#include "server/ws_client.h"
#include "store/database.h"

namespace tabula::server {

// Bot accounts and an admin token, made as `tabula bot add` and `tabula admin
// token` make them.
struct Accounts {
  std::map<std::string, std::string> bot_tokens;
  std::string admin_token;
};
inline Accounts make_accounts(const std::string& db, const std::vector<std::string>& bots) {
  auto connection = store::open_database(db, store::Access::kWrite);
  if (!connection) throw std::runtime_error(connection.error());
  store::AccountRepository repository(**connection);
  Accounts accounts;
  for (const auto& name : bots) {
    auto issued = add_bot(repository, name);
    if (!issued) throw std::runtime_error(issued.error());
    accounts.bot_tokens[name] = issued->token;
  }
  auto admin = add_admin(repository);
  if (!admin) throw std::runtime_error(admin.error());
  accounts.admin_token = admin->token;
  return accounts;
}

inline nlohmann::json hello_with(WsClient& client, const std::string& token) {
  return client.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
}

enum class Behaviour { kFirstMove, kSilent, kIllegal, kDesert, kReturn };

// A bot on its own connection and thread: plays the first legal move of every
// position where it is to move, or misbehaves as told.
class TestBot {
 public:
  // `think`: how long it waits before each move.
  TestBot(unsigned short port, std::string token, Behaviour behaviour = Behaviour::kFirstMove,
          std::chrono::milliseconds think = std::chrono::milliseconds(0))
      : port_(port), token_(std::move(token)), behaviour_(behaviour), think_(think) {
    thread_ = std::thread([this] { run(); });
  }
  ~TestBot() {
    stop_ = true;
    {
      std::lock_guard lock(client_mutex_);
      if (client_) client_->abort();
    }
    thread_.join();
  }
  int moves_sent() const { return moves_; }
  bool came_back() const { return came_back_; }

 private:
  // The client in use, for the destructor to abort (under client_mutex_).
  struct Registration {
    Registration(TestBot& bot, WsClient& client) : bot(bot) {
      std::lock_guard lock(bot.client_mutex_);
      bot.client_ = &client;
      if (bot.stop_) client.abort();
    }
    ~Registration() {
      std::lock_guard lock(bot.client_mutex_);
      bot.client_ = nullptr;
    }
    TestBot& bot;
  };

  void run() {
    bool deserted = false, returned = false;
    while (!stop_ && !(behaviour_ == Behaviour::kDesert && deserted)) {
      try {
        WsClient client(port_, 2);
        Registration registration(*this, client);
        const nlohmann::json welcome = hello_with(client, token_);
        if (welcome.value("code", "") == "unavailable") {  // the database is away: again
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          continue;
        }
        if (welcome["type"] != "welcome") return;
        if (returned) came_back_ = true;
        client.set_timeout(0);  // the destructor aborts a read that waits
        std::map<std::string, int> seats;
        while (!stop_) {
          const nlohmann::json message = client.receive();
          nlohmann::json state;
          if (message["type"] == "game_started") {
            seats[message["game_id"]] = message["you"];
            state = message["state"];
          } else if (message["type"] == "state") {
            state = message;
          } else {
            // An error (unavailable while a server of several replaces the
            // game's instance) is not answered by sending the move again: it
            // may have been applied all the same, and a tournament move sent
            // again after the opponent's is illegal. The new owner sends the
            // game's state, and the bot moves if it is still its turn.
            continue;
          }
          const auto seat = seats.find(state["game_id"]);
          if (seat == seats.end() || state["status"] != "ongoing" ||
              state["to_move"] != seat->second) {
            continue;
          }
          if (behaviour_ == Behaviour::kSilent) continue;
          if ((behaviour_ == Behaviour::kDesert && !deserted) ||
              (behaviour_ == Behaviour::kReturn && !returned && moves_ >= 3)) {
            deserted = returned = true;
            break;  // drop the connection: the deserter for good, the other comes back
          }
          if (think_.count() > 0) std::this_thread::sleep_for(think_);
          const std::string move = behaviour_ == Behaviour::kIllegal
                                       ? std::string("99-98")
                                       : state["legal_moves"][0].get<std::string>();
          client.send({{"type", "move"}, {"game_id", state["game_id"]}, {"move", move}, {"ms", 1}});
          ++moves_;
        }
      } catch (const std::runtime_error&) {
        // The server went away (a restart): try again.
      }
      if (!stop_) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }

  unsigned short port_;
  std::string token_;
  Behaviour behaviour_;
  std::chrono::milliseconds think_;
  std::atomic<bool> stop_{false};
  std::atomic<int> moves_{0};
  std::atomic<bool> came_back_{false};
  std::mutex client_mutex_;
  WsClient* client_ = nullptr;
  std::thread thread_;
};

}  // namespace tabula::server
