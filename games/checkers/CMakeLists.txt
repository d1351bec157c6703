# English draughts: see games/checkers/checkers.h (issue 4).
add_library(tabula_checkers STATIC checkers.cc movegen.cc notation.cc pdn.cc
  endgame_index.cc endgame_build.cc endgame_blocks.cc endgame_db.cc endgame_eval.cc features.cc)
target_link_libraries(tabula_checkers PUBLIC tabula_engine PRIVATE zstd::libzstd_shared)

tabula_test(checkers_movegen_test SOURCES movegen_test.cc LIBS tabula_checkers)
tabula_test(checkers_test SOURCES checkers_test.cc LIBS tabula_checkers GTest::gmock)
tabula_test(checkers_notation_test SOURCES notation_test.cc LIBS tabula_checkers GTest::gmock)
tabula_test(checkers_perft_slow_test SOURCES perft_slow_test.cc LIBS tabula_checkers LABELS slow)
tabula_test(checkers_search_test SOURCES search_test.cc LIBS tabula_checkers)
tabula_test(checkers_pvs_test SOURCES pvs_test.cc LIBS tabula_checkers)
tabula_test(checkers_pdn_test SOURCES pdn_test.cc LIBS tabula_checkers GTest::gmock)
target_compile_definitions(checkers_pdn_test PRIVATE
  TABULA_CHECKERS_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
# Drives the real `tabula` binary (tests/process.h).
tabula_test(checkers_cli_test SOURCES cli_test.cc LIBS tabula_test_process nlohmann_json::nlohmann_json)
add_dependencies(checkers_cli_test tabula)
target_compile_definitions(checkers_cli_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Endgame databases (issue 13): the index against Schaeffer et al.'s counts, the
# values against an independent forward search.
tabula_test(checkers_endgame_test SOURCES endgame_test.cc LIBS tabula_checkers)
tabula_test(checkers_endgame_slow_test SOURCES endgame_slow_test.cc LIBS tabula_checkers LABELS slow)
# The 6-piece file, when one is built (TABULA_ENDGAME6 or the data folder).
tabula_test(checkers_endgame6_slow_test SOURCES endgame6_slow_test.cc LIBS tabula_checkers LABELS slow)
# The Q-learner from endgame starts against the database (through the registry).
tabula_test(checkers_endgame_learning_test SOURCES endgame_learning_test.cc LIBS tabula_games tabula_store)
tabula_test(checkers_endgame_learning_slow_test SOURCES endgame_learning_slow_test.cc
  LIBS tabula_games tabula_store LABELS slow)
# The n-tuple value learner on checkers (issue 14), through the registry.
tabula_test(checkers_value_learning_test SOURCES value_learning_test.cc LIBS tabula_games tabula_store)
target_compile_definitions(checkers_value_learning_test PRIVATE
  TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# Agents and value models say when the endgame database decided their move.
tabula_test(checkers_agent_oracle_test SOURCES agent_oracle_test.cc LIBS tabula_games tabula_store)
target_compile_definitions(checkers_agent_oracle_test PRIVATE
  TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# The committed opening book (issue 27): reachable from the ballots, legal moves.
tabula_test(checkers_book_test SOURCES book_test.cc LIBS tabula_checkers)
target_compile_definitions(checkers_book_test PRIVATE TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# The incremental n-tuple evaluation (issue 27) against the from-scratch one.
tabula_test(checkers_incremental_eval_test SOURCES incremental_eval_test.cc LIBS tabula_checkers)
target_compile_definitions(checkers_incremental_eval_test PRIVATE
  TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# The MLP's incremental evaluation (issue 27) against the from-scratch one.
tabula_test(checkers_mlp_eval_test SOURCES mlp_eval_test.cc LIBS tabula_checkers)
target_compile_definitions(checkers_mlp_eval_test PRIVATE TABULA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
