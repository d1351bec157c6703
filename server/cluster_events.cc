#include "server/cluster_events.h"

#include <nlohmann/json.hpp>

namespace tabula::server::cluster {

using nlohmann::json;

std::string direct_channel(std::string_view instance) {
  return "tabula_to_" + std::string(instance);
}

std::string instance_name_problem(std::string_view name) {
  if (name.empty()) return "an instance needs a name";
  if (name.size() > kMaxInstanceName) {
    return "instance name '" + std::string(name) + "' is longer than " +
           std::to_string(kMaxInstanceName) + " characters";
  }
  for (const char c : name) {
    const bool fine = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == ':' || c == '-';
    if (!fine) {
      return "instance name '" + std::string(name) + "' may hold only letters, digits and . _ : -";
    }
  }
  return "";
}

namespace {

json origin_json(const Origin& origin) {
  return json::array({origin.instance, origin.client});
}
Origin origin_of(const json& value) {
  return {value.at(0).get<std::string>(), value.at(1).get<std::uint64_t>()};
}

template <class T>
Result<T> parsed(std::string_view text, const char* what, T (*read)(const json&)) {
  try {
    return read(json::parse(text));
  } catch (const std::exception& error) {
    return make_error(std::string("bad ") + what + " from another instance: " + error.what());
  }
}

GameEvent read_event(const json& j) {
  GameEvent event;
  event.game_id = j.at("g").get<std::string>();
  event.game = j.at("game").get<std::string>();
  event.owner = j.at("owner").get<std::string>();
  event.seats = j.at("seats").get<std::array<std::string, 2>>();
  event.names = j.at("names").get<std::array<std::string, 2>>();
  event.model = j.at("model").get<std::string>();
  event.start = j.at("start").get<std::string>();
  event.tournament = j.at("t").get<std::string>();
  if (const auto& slot = j.at("slot"); !slot.is_null()) {
    event.slot = store::TournamentSlot{slot.at(0).get<std::int64_t>(), slot.at(1).get<int>(),
                                       slot.at(2).get<int>(), slot.at(3).get<int>()};
  }
  const auto& clock = j.at("clock");
  event.clock = {clock.at(0).get<std::int64_t>(), clock.at(1).get<std::int64_t>(),
                 clock.at(2).get<std::int64_t>()};
  event.moves = j.at("moves").get<std::vector<std::string>>();
  event.move_ms = j.at("ms").get<std::vector<std::int64_t>>();
  for (const auto& ms : j.at("bot_ms")) {
    event.bot_ms.push_back(ms.is_null() ? std::nullopt : std::optional(ms.get<std::int64_t>()));
  }
  event.position = j.at("pos").get<std::string>();
  const auto status = store::parse_game_status(j.at("status").get<std::string>());
  if (!status) throw std::runtime_error("unknown status");
  event.status = *status;
  event.winner = j.at("winner").get<int>();
  event.reason = j.at("reason").get<std::string>();
  if (const auto& view = j.at("left"); !view.is_null()) {
    protocol::ClockView clock_view;
    clock_view.move_ms = view.at(0).get<std::int64_t>();
    if (!view.at(1).is_null()) clock_view.left_ms = view.at(1).get<std::array<std::int64_t, 2>>();
    event.clock_view = clock_view;
  }
  if (const auto& ai = j.at("ai"); !ai.is_null()) {
    event.ai = protocol::AiInfo{ai.at(0).get<std::string>(), ai.at(1).get<std::string>()};
  }
  if (const auto& requester = j.at("rq"); !requester.is_null()) {
    event.requester = origin_of(requester);
  }
  event.created = j.at("new").get<bool>();
  event.partial = j.value("partial", false);
  return event;
}

Direct read_direct(const json& j) {
  const std::string kind = j.at("k").get<std::string>();
  if (kind == "fwd") {
    Forward forward{origin_of(j.at("from")),
                    j.at("p").get<std::string>(),
                    j.at("n").get<std::string>(),
                    {},
                    {},
                    j.at("admin").get<bool>()};
    forward.request.id = j.at("id").get<std::string>();
    const std::string type = j.at("type").get<std::string>();
    if (type == "frame") {
      forward.frame = j.at("f").get<std::string>();
      return forward;
    }
    const std::string game_id = j.at("g").get<std::string>();
    if (type == "move") {
      protocol::MoveRequest move{game_id, j.at("m").get<std::string>(), std::nullopt};
      if (!j.at("ms").is_null()) move.ms = j.at("ms").get<std::int64_t>();
      forward.request.body = std::move(move);
    } else if (type == "resign") {
      forward.request.body = protocol::Resign{game_id};
    } else if (type == "join") {
      forward.request.body = protocol::Join{game_id};
    } else {
      throw std::runtime_error("a " + type + " is not forwarded");
    }
    return forward;
  }
  if (kind == "re") {
    return Reply{j.at("c").get<std::uint64_t>(), j.at("f").get<std::string>(),
                 j.at("rid").get<std::string>()};
  }
  if (kind == "bye") return Goodbye{origin_of(j.at("from"))};
  if (kind == "interest")
    return Interest{j.at("i").get<std::string>(), j.at("g").get<std::string>()};
  throw std::runtime_error("unknown kind '" + kind + "'");
}

}  // namespace

std::string encode(const GameEvent& event) {
  json j;
  j["g"] = event.game_id;
  j["game"] = event.game;
  j["owner"] = event.owner;
  j["seats"] = event.seats;
  j["names"] = event.names;
  j["model"] = event.model;
  j["start"] = event.start;
  j["t"] = event.tournament;
  j["slot"] = event.slot ? json::array({event.slot->tournament, event.slot->round,
                                        event.slot->pairing, event.slot->index})
                         : json();
  j["clock"] = json::array({event.clock.move_ms, event.clock.base_ms, event.clock.increment_ms});
  j["moves"] = event.moves;
  j["ms"] = event.move_ms;
  json bot_ms = json::array();
  for (const auto& ms : event.bot_ms) bot_ms.push_back(ms ? json(*ms) : json());
  j["bot_ms"] = std::move(bot_ms);
  j["pos"] = event.position;
  j["status"] = std::string(store::name_of(event.status));
  j["winner"] = event.winner;
  j["reason"] = event.reason;
  j["left"] =
      event.clock_view
          ? json::array({event.clock_view->move_ms,
                         event.clock_view->left_ms ? json(*event.clock_view->left_ms) : json()})
          : json();
  j["ai"] = event.ai ? json::array({event.ai->source, event.ai->agent}) : json();
  j["rq"] = event.requester ? origin_json(*event.requester) : json();
  j["new"] = event.created;
  if (event.partial) j["partial"] = true;
  return j.dump();
}

std::string encode(const Direct& message) {
  json j;
  if (const auto* forward = std::get_if<Forward>(&message)) {
    j = {{"k", "fwd"},
         {"from", origin_json(forward->from)},
         {"p", forward->player_id},
         {"n", forward->player_name},
         {"admin", forward->admin},
         {"id", forward->request.id}};
    const auto& body = forward->request.body;
    if (!forward->frame.empty()) {
      j["type"] = "frame";
      j["f"] = forward->frame;
    } else if (const auto* move = std::get_if<protocol::MoveRequest>(&body)) {
      j["type"] = "move";
      j["g"] = move->game_id;
      j["m"] = move->move;
      j["ms"] = move->ms ? json(*move->ms) : json();
    } else if (const auto* resign = std::get_if<protocol::Resign>(&body)) {
      j["type"] = "resign";
      j["g"] = resign->game_id;
    } else if (const auto* join = std::get_if<protocol::Join>(&body)) {
      j["type"] = "join";
      j["g"] = join->game_id;
    } else {
      j["type"] = "unknown";
      j["g"] = "";
    }
  } else if (const auto* reply = std::get_if<Reply>(&message)) {
    j = {{"k", "re"}, {"c", reply->client}, {"f", reply->frame}, {"rid", reply->answers}};
  } else if (const auto* goodbye = std::get_if<Goodbye>(&message)) {
    j = {{"k", "bye"}, {"from", origin_json(goodbye->from)}};
  } else {
    const auto& interest = std::get<Interest>(message);
    j = {{"k", "interest"}, {"i", interest.instance}, {"g", interest.game_id}};
  }
  return j.dump();
}

namespace {
Presence read_presence(const json& j) {
  const std::string kind = j.at("k").get<std::string>();
  Presence presence;
  presence.kind = kind == "on"    ? Presence::Kind::kOn
                  : kind == "off" ? Presence::Kind::kOff
                  : kind == "who" ? Presence::Kind::kWho
                                  : throw std::runtime_error("unknown kind '" + kind + "'");
  presence.instance = j.at("i").get<std::string>();
  presence.player_id = j.at("p").get<std::string>();
  presence.player_name = j.at("n").get<std::string>();
  return presence;
}
}  // namespace

std::string encode(const Presence& presence) {
  using Kind = Presence::Kind;
  return json{{"k", presence.kind == Kind::kOn    ? "on"
                    : presence.kind == Kind::kOff ? "off"
                                                  : "who"},
              {"i", presence.instance},
              {"p", presence.player_id},
              {"n", presence.player_name}}
      .dump();
}

Result<Presence> decode_presence(std::string_view text) {
  return parsed<Presence>(text, "presence", read_presence);
}

Result<std::vector<GameEvent>> decode_events(std::string_view text) {
  try {
    const json j = json::parse(text);
    std::vector<GameEvent> events;
    if (j.is_array()) {
      for (const json& one : j) events.push_back(read_event(one));
    } else {
      events.push_back(read_event(j));
    }
    return events;
  } catch (const std::exception& error) {
    return make_error(std::string("bad game events from another instance: ") + error.what());
  }
}

Result<GameEvent> decode_event(std::string_view text) {
  return parsed<GameEvent>(text, "game event", read_event);
}

Result<Direct> decode_direct(std::string_view text) {
  return parsed<Direct>(text, "message", read_direct);
}

}  // namespace tabula::server::cluster
