# The Boost.Beast game server (issue 5). Beast is slow to compile: it is kept to
# listener.cc, session.cc, http.cc and server.cc; the rest (lobby, protocol,
# AI; the store is store/) builds and tests without it.
find_package(OpenSSL REQUIRED)  # libcrypto's SHA-256 for stored resume tokens

add_library(tabula_server_core STATIC
  accounts.cc
  ai.cc
  lobby.cc
  lobby_tournament.cc
  lobby_cluster.cc
  cluster.cc
  cluster_events.cc
  log.cc
  models_api.cc
  move_clock.cc
  protocol.cc
  protocol_tournaments.cc
  protocol_training.cc
  static_files.cc
  tokens.cc
  tournament_plan.cc
  tournaments.cc
  training_feed.cc
)
target_link_libraries(tabula_server_core PUBLIC tabula_games tabula_store
  nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto Boost::headers)
# The checkers three-move ballots (data/three-move-openings.txt), embedded like
# a raw string: tournaments draw their openings from them by default.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/data/three-move-openings.txt)
file(READ ${PROJECT_SOURCE_DIR}/data/three-move-openings.txt TABULA_BALLOTS_TXT)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/server/ballots_txt.h
  CONTENT "// Generated from data/three-move-openings.txt by server/CMakeLists.txt.\n#pragma once\nnamespace tabula::server {\ninline constexpr const char* kBallotsText = R\"tabula_ballots(@TABULA_BALLOTS_TXT@)tabula_ballots\";\n}\n"
  @ONLY)
target_include_directories(tabula_server_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_library(tabula_server STATIC
  gzip.cc
  http.cc
  listener.cc
  server.cc
  session.cc
)
target_link_libraries(tabula_server PUBLIC tabula_server_core Boost::headers Threads::Threads)
target_compile_definitions(tabula_server PRIVATE TABULA_WEB_ROOT="${PROJECT_SOURCE_DIR}/clients/web")
# PUBLIC: every translation unit of a program must see Asio the same way.
target_compile_definitions(tabula_server PUBLIC BOOST_ASIO_NO_DEPRECATED)

tabula_test(server_core_test SOURCES protocol_test.cc static_files_test.cc
  rate_limit_test.cc log_test.cc models_api_test.cc move_clock_test.cc work_queue_test.cc
  lru_cache_test.cc cluster_events_test.cc training_feed_test.cc
  LIBS tabula_server_core POSTGRES)

# The AI with the committed learned checkers model (issue 14).
tabula_test(ai_test SOURCES ai_test.cc LIBS tabula_server_core)
target_compile_definitions(ai_test PRIVATE TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

# End-to-end: the real server on loopback, driven by a Beast client.
add_library(tabula_ws_client STATIC ws_client.cc)
target_link_libraries(tabula_ws_client PUBLIC tabula_server)
tabula_test(server_test SOURCES server_test.cc LIBS tabula_ws_client POSTGRES)
# The I/O threads never wait on slow work (issue 24): pools, limits, caches.
tabula_test(server_io_test SOURCES server_io_test.cc LIBS tabula_ws_client)
tabula_test(tournament_test SOURCES tournament_test.cc LIBS tabula_ws_client POSTGRES)
# What a hostile client cannot do (docs/reliability.md, "Security").
tabula_test(security_test SOURCES security_test.cc LIBS tabula_ws_client)

# Independent clients: Python websockets (the example bot), headless Chromium, and
# the real `tabula serve` stopped by a signal.
tabula_test(external_clients_test SOURCES external_clients_test.cc LIBS tabula_ws_client POSTGRES)
target_compile_definitions(external_clients_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TABULA_BINARY="$<TARGET_FILE:tabula>" TABULA_SCREENSHOT_DIR="${PROJECT_BINARY_DIR}/browser-screenshots")
add_dependencies(external_clients_test tabula)
