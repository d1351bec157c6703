# The engine: game interface, algorithms, learner and store. No Boost here.
add_library(tabula_engine STATIC
  agent.cc
  registry.cc
  qtable.cc
  store.cc
  training.cc
  model.cc
  evaluate.cc
  model_io.cc
  ratings.cc
  matching.cc
  pairing.cc
  standings.cc
  ntuple.cc
  value_store.cc
  value_training.cc
  opening_match.cc
  opening_book.cc
)
target_include_directories(tabula_engine PUBLIC ${PROJECT_SOURCE_DIR})

# data/schema.sql embedded as a raw string (engine/schema_sql.h) for the store.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/schema.sql)
file(READ ${PROJECT_SOURCE_DIR}/data/schema.sql TABULA_SCHEMA_SQL)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/engine/schema_sql.h
  CONTENT "// Generated from data/schema.sql by engine/CMakeLists.txt.\n#pragma once\nnamespace tabula {\ninline constexpr const char* kSchemaSql = R\"tabula_schema(@TABULA_SCHEMA_SQL@)tabula_schema\";\n}\n"
  @ONLY)
target_include_directories(tabula_engine PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(tabula_engine PUBLIC Threads::Threads SQLite::SQLite3 nlohmann_json::nlohmann_json)

tabula_test(value_iteration_test SOURCES value_iteration_test.cc LIBS tabula_engine)

tabula_test(qlearner_test SOURCES qlearner_test.cc LIBS tabula_engine)
# Through the registry (tic-tac-toe), so engine/ still names no concrete game.
tabula_test(training_test SOURCES training_test.cc LIBS tabula_games)
tabula_test(checkpoint_test SOURCES checkpoint_test.cc LIBS tabula_games)
# Drives the real `tabula` binary (tests/process.h): kills, signals, bad files.
tabula_test(store_test SOURCES store_test.cc LIBS tabula_engine tabula_test_process)
add_dependencies(store_test tabula)

# Alpha-beta (search.h) on a game solved in closed form, defined in the test.
tabula_test(search_test SOURCES search_test.cc LIBS tabula_engine)
tabula_test(pvs_test SOURCES pvs_test.cc LIBS tabula_engine)
tabula_test(opening_book_test SOURCES opening_book_test.cc LIBS tabula_games)

# Tournament ratings (pure): cutechess match stats, Bradley-Terry, Glicko-2.
tabula_test(ratings_test SOURCES ratings_test.cc LIBS tabula_engine)
# Tournament schedules and Swiss pairing; the blossom matching they rely on.
tabula_test(matching_test SOURCES matching_test.cc LIBS tabula_engine)
tabula_test(pairing_test SOURCES pairing_test.cc LIBS tabula_engine)
tabula_test(standings_test SOURCES standings_test.cc LIBS tabula_engine)
# The n-tuple value function and its TD(lambda) learner on a game defined in the test.
tabula_test(ntuple_test SOURCES ntuple_test.cc LIBS tabula_engine)
