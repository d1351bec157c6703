# The engine: game interface, algorithms, learner and store. No Boost here.
add_library(tabula_engine STATIC
  agent.cc
  registry.cc
)
target_include_directories(tabula_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tabula_engine PUBLIC Threads::Threads SQLite::SQLite3 nlohmann_json::nlohmann_json)

tabula_test(value_iteration_test SOURCES value_iteration_test.cc LIBS tabula_engine)
