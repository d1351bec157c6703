add_executable(tabula
  main.cc
  common.cc
  cmd_games.cc
  cmd_solve.cc
  cmd_play.cc
  cmd_perft.cc
)
target_link_libraries(tabula PRIVATE tabula_games CLI11::CLI11)
set_target_properties(tabula PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
