# Cross-module tests: the conformance suite over every registered game.
tabula_test(conformance_test SOURCES conformance_test.cc LIBS tabula_games)

# Tests that drive the real `tabula` binary.
add_library(tabula_test_process STATIC process.cc)
target_include_directories(tabula_test_process PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(tabula_test_process PRIVATE TABULA_BINARY="$<TARGET_FILE:tabula>")

# Tests on both backends (tabula_test ... POSTGRES): a database of the test's own,
# a SQLite file or a database on the PostgreSQL server one ctest run shares,
# started and stopped by the fixture "postgres".
set(TABULA_TEST_POSTGRES_INFO ${PROJECT_BINARY_DIR}/test-postgres.info)
add_library(tabula_test_database STATIC test_database.cc postgres_server.cc)
target_link_libraries(tabula_test_database PUBLIC tabula_store tabula_test_process GTest::gtest
  PRIVATE SQLite::SQLite3)
target_compile_definitions(tabula_test_database PRIVATE
  TABULA_TEST_POSTGRES_INFO="${TABULA_TEST_POSTGRES_INFO}")
add_executable(postgres_fixture postgres_fixture.cc postgres_server.cc)
target_include_directories(postgres_fixture PRIVATE ${PROJECT_SOURCE_DIR})
add_test(NAME PostgresServer.Start COMMAND postgres_fixture start ${TABULA_TEST_POSTGRES_INFO})
set_tests_properties(PostgresServer.Start PROPERTIES FIXTURES_SETUP postgres TIMEOUT 120)
add_test(NAME PostgresServer.Stop COMMAND postgres_fixture stop ${TABULA_TEST_POSTGRES_INFO})
set_tests_properties(PostgresServer.Stop PROPERTIES FIXTURES_CLEANUP postgres TIMEOUT 120)
tabula_test(cli_test SOURCES cli_test.cc LIBS tabula_test_process nlohmann_json::nlohmann_json)
add_dependencies(cli_test tabula)
tabula_test(gridworld_cli_test SOURCES gridworld_cli_test.cc LIBS tabula_test_process nlohmann_json::nlohmann_json)
# The shipped default model, found by every command in a fresh data folder.
tabula_test(shipped_model_test SOURCES shipped_model_test.cc
  LIBS tabula_test_process nlohmann_json::nlohmann_json)
target_compile_definitions(shipped_model_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(shipped_model_test tabula)
add_dependencies(gridworld_cli_test tabula)
# The progress display through the real binary, on a pseudo-terminal (forkpty: -lutil).
tabula_test(progress_cli_test SOURCES progress_cli_test.cc
  LIBS tabula_test_process nlohmann_json::nlohmann_json util)
add_dependencies(progress_cli_test tabula)
if(TARGET tabula_server)
  # Bot tournaments through `tabula tournament run`: bot processes on real sockets.
  tabula_test(tournament_bots_test SOURCES tournament_bots_test.cc
    LIBS tabula_test_process nlohmann_json::nlohmann_json)
  target_compile_definitions(tournament_bots_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EXAMPLE_BOT="$<TARGET_FILE:example_bot>")
  add_dependencies(tournament_bots_test tabula example_bot)
  # Every built-in bot kind within 50 and 100 ms a move: alone on the cores.
  tabula_test(tournament_time_test SERIAL SOURCES tournament_time_test.cc
    LIBS tabula_test_process nlohmann_json::nlohmann_json)
  add_dependencies(tournament_time_test tabula)
  # cmake --install into a prefix, moved, and its tabula serve run from elsewhere.
  tabula_test(install_test SOURCES install_test.cc
    LIBS tabula_ws_client tabula_test_process nlohmann_json::nlohmann_json)
  target_compile_definitions(install_test PRIVATE CMAKE_COMMAND="${CMAKE_COMMAND}"
    TABULA_BUILD_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(install_test tabula)
  # The Debian package cpack makes from this build (scripts/package).
  tabula_test(package_test SOURCES package_test.cc LIBS tabula_test_process)
  target_compile_definitions(package_test PRIVATE CPACK_COMMAND="${CMAKE_CPACK_COMMAND}"
    TABULA_BUILD_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(package_test tabula)
  # Three `tabula serve` instances over one PostgreSQL behind haproxy (issue 26).
  tabula_test(cluster_test SOURCES cluster_test.cc
    LIBS tabula_ws_client tabula_test_process nlohmann_json::nlohmann_json POSTGRES)
  add_dependencies(cluster_test tabula)
  # The training page's feed: tabula train processes (a distributed run on
  # PostgreSQL, one process on SQLite) followed by WebSocket subscribers.
  tabula_test(training_live_test SOURCES training_live_test.cc
    LIBS tabula_ws_client tabula_test_process nlohmann_json::nlohmann_json POSTGRES)
  add_dependencies(training_live_test tabula)
  # tabula tournament create|start|status|standings|export against a running server.
  tabula_test(tournament_cli_test SOURCES tournament_cli_test.cc
    LIBS tabula_ws_client tabula_checkers tabula_test_process nlohmann_json::nlohmann_json)
  add_dependencies(tournament_cli_test tabula)
  tabula_test(gridworld_browser_test SOURCES gridworld_browser_test.cc
    LIBS tabula_server tabula_test_process)
  target_compile_definitions(gridworld_browser_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TABULA_SCREENSHOT_DIR="${PROJECT_BINARY_DIR}/browser-screenshots")
  # The web client in Chromium against `tabula serve` (tests/browser/*.mjs).
  tabula_test(web_client_browser_test SOURCES web_client_browser_test.cc
    LIBS tabula_checkers tabula_test_process)
  target_compile_definitions(web_client_browser_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TABULA_SCREENSHOT_DIR="${PROJECT_BINARY_DIR}/browser-screenshots")
  add_dependencies(web_client_browser_test tabula)
endif()
# Fuzz targets; in this build, replays of their corpus (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)
# Distributed training through the real binary on PostgreSQL: learner and
# workers killed and started again, staleness, a server restart.
tabula_test(distributed_training_cli_test SOURCES distributed_training_test.cc
  LIBS tabula_store tabula_games tabula_test_process nlohmann_json::nlohmann_json
    PostgreSQL::PostgreSQL POSTGRES)
add_dependencies(distributed_training_cli_test tabula)
