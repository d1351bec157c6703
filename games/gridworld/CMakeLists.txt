# Robot football grid world: see games/gridworld/gridworld.h (issue 6).
# report.cc (Q tables, eval vs value iteration) and trace.cc (the recorded run for
# the browser page) sit with the game they draw.
add_library(tabula_gridworld STATIC gridworld.cc report.cc trace.cc)
target_link_libraries(tabula_gridworld PUBLIC tabula_engine)

tabula_test(gridworld_test SOURCES gridworld_test.cc LIBS tabula_gridworld)
tabula_test(gridworld_learning_test SOURCES gridworld_learning_test.cc LIBS tabula_games tabula_store)
tabula_test(gridworld_trace_test SOURCES trace_test.cc LIBS tabula_gridworld)
tabula_test(gridworld_report_test SOURCES report_test.cc LIBS tabula_gridworld)
