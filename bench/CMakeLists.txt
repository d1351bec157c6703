# Google Benchmark programs; figures go to docs/benchmarks.md.
add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE tabula_games benchmark::benchmark)
add_executable(checkers_bench checkers_bench.cc)
target_link_libraries(checkers_bench PRIVATE tabula_checkers benchmark::benchmark)
add_executable(learner_bench learner_bench.cc)
target_link_libraries(learner_bench PRIVATE tabula_games benchmark::benchmark)
# The game server's load generator (a Beast client; figures in docs/benchmarks.md, "Server").
if(TARGET tabula_server)
  add_executable(server_load server_load.cc)
  target_link_libraries(server_load PRIVATE tabula_server)
  add_dependencies(server_load tabula)
endif()
