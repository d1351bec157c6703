# The engine: game interface, algorithms and learners; no Boost, no SQL (the
# store, store/, implements the interfaces of engine/model_source.h).
add_library(tabula_engine STATIC
  agent.cc
  registry.cc
  qtable.cc
  training.cc
  model.cc
  evaluate.cc
  model_io.cc
  ratings.cc
  matching.cc
  pairing.cc
  standings.cc
  ntuple.cc
  model_source.cc
  value_training.cc
  opening_match.cc
)
target_include_directories(tabula_engine PUBLIC ${PROJECT_SOURCE_DIR})

target_link_libraries(tabula_engine PUBLIC Threads::Threads nlohmann_json::nlohmann_json)

tabula_test(value_iteration_test SOURCES value_iteration_test.cc LIBS tabula_engine)

tabula_test(qlearner_test SOURCES qlearner_test.cc LIBS tabula_engine)
# Through the registry (tic-tac-toe), so engine/ still names no concrete game;
# into a real database (the store implements engine/model_source.h).
tabula_test(training_test SOURCES training_test.cc LIBS tabula_games tabula_store POSTGRES)
tabula_test(checkpoint_test SOURCES checkpoint_test.cc LIBS tabula_games tabula_store)

# Alpha-beta (search.h) on a game solved in closed form, defined in the test.
tabula_test(search_test SOURCES search_test.cc LIBS tabula_engine)

# Tournament ratings (pure): cutechess match stats, Bradley-Terry, Glicko-2.
tabula_test(ratings_test SOURCES ratings_test.cc LIBS tabula_engine)
# Tournament schedules and Swiss pairing; the blossom matching they rely on.
tabula_test(matching_test SOURCES matching_test.cc LIBS tabula_engine)
tabula_test(pairing_test SOURCES pairing_test.cc LIBS tabula_engine)
tabula_test(standings_test SOURCES standings_test.cc LIBS tabula_engine)
# The n-tuple value function and its TD(lambda) learner on a game defined in the test.
tabula_test(ntuple_test SOURCES ntuple_test.cc LIBS tabula_engine)
