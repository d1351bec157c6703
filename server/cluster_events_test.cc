// The messages between instances (server/cluster_events.h) and the lease
// rules (server/lease.h): pure functions, checked against values written out
// here by hand.
#include "server/cluster_events.h"

#include <gtest/gtest.h>

#include "server/lease.h"

namespace tabula::server {
namespace {

using cluster::decode_direct;
using cluster::decode_event;
using cluster::decode_presence;
using cluster::encode;

TEST(ClusterEvents, AGameEventSurvivesTheTripWithEveryField) {
  cluster::GameEvent event;
  event.game_id = "g0000000000000001";
  event.game = "checkers";
  event.owner = "host-a:8080";
  event.seats = {"p1", "@ai"};
  event.names = {"alice", "AI"};
  event.model = "checkers@5000";
  event.start = "W:W21-32:B1-12";
  event.tournament = "spring";
  event.slot = store::TournamentSlot{7, 2, 3, 1};
  event.clock = {100, 0, 0};
  event.moves = {"11-15", "23-19"};
  event.move_ms = {40, 55};
  event.bot_ms = {std::optional<std::int64_t>(30), std::nullopt};
  event.position = "B:W19,21-22,24-32:B1-10,12,15";
  event.status = store::GameStatus::kWin;
  event.winner = 1;
  event.reason = "timeout";
  event.clock_view = protocol::ClockView{12, std::array<std::int64_t, 2>{900, 800}};
  event.ai = protocol::AiInfo{"learned", "checkers@5000"};
  event.requester = cluster::Origin{"host-b:8080", 42};
  event.created = true;
  auto back = decode_event(encode(event));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->game_id, event.game_id);
  EXPECT_EQ(back->owner, event.owner);
  EXPECT_EQ(back->seats, event.seats);
  EXPECT_EQ(back->names, event.names);
  EXPECT_EQ(back->model, event.model);
  EXPECT_EQ(back->start, event.start);
  EXPECT_EQ(back->tournament, "spring");
  EXPECT_EQ(back->slot, event.slot);
  EXPECT_EQ(back->clock.move_ms, 100);
  EXPECT_EQ(back->moves, event.moves);
  EXPECT_EQ(back->move_ms, event.move_ms);
  EXPECT_EQ(back->bot_ms, event.bot_ms);
  EXPECT_EQ(back->position, event.position);
  EXPECT_EQ(back->status, store::GameStatus::kWin);
  EXPECT_EQ(back->winner, 1);
  EXPECT_EQ(back->reason, "timeout");
  ASSERT_TRUE(back->clock_view.has_value());
  EXPECT_EQ(back->clock_view->move_ms, 12);
  EXPECT_EQ(back->clock_view->left_ms, event.clock_view->left_ms);
  ASSERT_TRUE(back->ai.has_value());
  EXPECT_EQ(back->ai->source, "learned");
  EXPECT_EQ(back->requester, event.requester);
  EXPECT_TRUE(back->created);
}

TEST(ClusterEvents, AnOpenGameWithoutClockOrTournamentHasNulls) {
  cluster::GameEvent event;
  event.game_id = "g1";
  event.game = "tictactoe";
  event.owner = "a";
  event.seats = {"p1", ""};
  event.position = ".../.../...";
  auto back = decode_event(encode(event));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_FALSE(back->slot);
  EXPECT_FALSE(back->clock_view);
  EXPECT_FALSE(back->ai);
  EXPECT_FALSE(back->requester);
  EXPECT_EQ(back->seats[1], "");
}

TEST(ClusterEvents, ForwardedRequestsRepliesAndGoodbyesSurviveTheTrip) {
  cluster::Forward move;
  move.from = {"b", 3};
  move.player_id = "p9";
  move.player_name = "bob";
  move.request.id = "17";
  move.request.body = protocol::MoveRequest{"g5", "22-18", 41};
  auto back = decode_direct(encode(cluster::Direct{move}));
  ASSERT_TRUE(back.ok()) << back.error();
  const auto& forward = std::get<cluster::Forward>(*back);
  EXPECT_EQ(forward.from, (cluster::Origin{"b", 3}));
  EXPECT_EQ(forward.player_id, "p9");
  EXPECT_EQ(forward.request.id, "17");
  const auto& body = std::get<protocol::MoveRequest>(forward.request.body);
  EXPECT_EQ(body.game_id, "g5");
  EXPECT_EQ(body.move, "22-18");
  EXPECT_EQ(body.ms, 41);

  cluster::Forward tournament;
  tournament.from = {"c", 1};
  tournament.player_id = "p1";
  tournament.frame = R"({"type":"list_tournaments"})";
  tournament.admin = true;
  back = decode_direct(encode(cluster::Direct{tournament}));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(std::get<cluster::Forward>(*back).frame, tournament.frame);
  EXPECT_TRUE(std::get<cluster::Forward>(*back).admin);

  back = decode_direct(encode(cluster::Direct{cluster::Reply{3, R"({"type":"ok","id":5})", "5"}}));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(std::get<cluster::Reply>(*back).client, 3u);
  EXPECT_EQ(std::get<cluster::Reply>(*back).answers, "5");

  back = decode_direct(encode(cluster::Direct{cluster::Goodbye{{"b", 8}}}));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(std::get<cluster::Goodbye>(*back).from, (cluster::Origin{"b", 8}));
}

TEST(ClusterEvents, PresenceSurvivesTheTripAndBadTextIsAnError) {
  const cluster::Presence on{cluster::Presence::Kind::kOn, "a", "p2", "ann"};
  auto back = decode_presence(encode(on));
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->kind, cluster::Presence::Kind::kOn);
  EXPECT_EQ(back->player_name, "ann");
  for (const char* bad : {"", "{", R"({"k":"maybe","i":"a","p":"","n":""})", "[1,2]"}) {
    EXPECT_FALSE(decode_presence(bad).ok()) << bad;
    EXPECT_FALSE(decode_event(bad).ok()) << bad;
    EXPECT_FALSE(decode_direct(bad).ok()) << bad;
  }
  const auto error = decode_event("{}");
  ASSERT_FALSE(error.ok());
  EXPECT_NE(error.error().find("bad game event from another instance"), std::string::npos);
}

TEST(ClusterEvents, InstanceNamesFitAChannelName) {
  EXPECT_EQ(cluster::instance_name_problem("host-1.example:8080"), "");
  EXPECT_NE(cluster::instance_name_problem(""), "");
  EXPECT_NE(cluster::instance_name_problem("a b"), "");
  EXPECT_NE(cluster::instance_name_problem("quote\"d"), "");
  EXPECT_NE(cluster::instance_name_problem(std::string(49, 'x')), "");
  EXPECT_EQ(cluster::instance_name_problem(std::string(48, 'x')), "");
  // PostgreSQL's identifiers hold 63 bytes: the longest name's channel fits.
  EXPECT_LE(cluster::direct_channel(std::string(48, 'x')).size(), 63u);
}

TEST(Lease, AnInstanceIsGoneWhenItsHeartbeatIsOlderThanTheLease) {
  const std::vector<store::InstanceRow> rows = {{"me", 1000, 0, false},
                                                {"fresh", 9000, 0, false},
                                                {"edge", 7000, 0, true},
                                                {"late", 6999, 0, false},
                                                {"retired", 0, 0, false}};
  // now 10,000 ms, lease 3,000 ms: older than 7,000 is gone; never this one.
  EXPECT_EQ(gone_instances(rows, "me", 10'000, 3'000),
            (std::vector<std::string>{"late", "retired"}));
  // Early in the database's clock (5,000 ms) with a long lease: none yet.
  EXPECT_TRUE(gone_instances(rows, "me", 5'000, 10'000).empty());
}

TEST(Lease, NoJudgingForALeaseAfterTheConnectionCameBack) {
  EXPECT_TRUE(may_judge(0, 50'000, 3'000));  // never lost
  EXPECT_FALSE(may_judge(48'000, 50'000, 3'000));
  EXPECT_TRUE(may_judge(47'000, 50'000, 3'000));
}

}  // namespace
}  // namespace tabula::server
