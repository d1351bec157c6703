# Google Benchmark programs; figures go to docs/benchmarks.md.
add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE tabula_games benchmark::benchmark)
add_executable(checkers_bench checkers_bench.cc)
target_link_libraries(checkers_bench PRIVATE tabula_checkers benchmark::benchmark)
target_compile_definitions(checkers_bench PRIVATE TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
add_executable(endgame_bench endgame_bench.cc)
target_link_libraries(endgame_bench PRIVATE tabula_checkers benchmark::benchmark)
add_executable(learner_bench learner_bench.cc)
target_link_libraries(learner_bench PRIVATE tabula_games tabula_store benchmark::benchmark)
add_executable(protocol_bench protocol_bench.cc)
target_link_libraries(protocol_bench PRIVATE tabula_server_core benchmark::benchmark)
# The game server's load generator (a Beast client; figures in docs/benchmarks.md, "Server")
# and its soak mode (bench/soak.h; figures in docs/reliability.md, "Soak").
if(TARGET tabula_server)
  add_executable(server_load server_load.cc load_client.cc soak.cc)
  target_include_directories(server_load PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(server_load PRIVATE tabula_server tabula_ws_client)
  add_dependencies(server_load tabula ws_echo)
  # Two instances over one PostgreSQL: a move across instances, failover (issue 26).
  add_executable(cluster_bench cluster_bench.cc load_client.cc)
  target_include_directories(cluster_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(cluster_bench PRIVATE tabula_server tabula_ws_client)
  add_dependencies(cluster_bench tabula)
  # The bare Beast echo server of the same shape, to compare against (bench/ws_echo.cc).
  add_executable(ws_echo ws_echo.cc)
  target_link_libraries(ws_echo PRIVATE Boost::headers Threads::Threads)
  target_compile_definitions(ws_echo PRIVATE BOOST_ASIO_NO_DEPRECATED)
  # A short soak, so that `ctest -L slow` runs its code path (the real one is
  # `scripts/test --soak`: 1,000 connections for 10 minutes).
  add_test(NAME Soak.ShortSoakKeepsEveryGameAndAnswersEveryError
    COMMAND server_load --soak --tabula $<TARGET_FILE:tabula> --connections 100 --seconds 20
      --rate 4 --disconnect-every 5)
  set_tests_properties(Soak.ShortSoakKeepsEveryGameAndAnswersEveryError PROPERTIES
    LABELS slow TIMEOUT 300)
endif()
add_executable(progress_bench progress_bench.cc)
target_link_libraries(progress_bench PRIVATE tabula_progress benchmark::benchmark)
