# Robot football grid world: see games/gridworld/gridworld.h (issue 6).
add_library(tabula_gridworld STATIC gridworld.cc)
target_link_libraries(tabula_gridworld PUBLIC tabula_engine)

tabula_test(gridworld_test SOURCES gridworld_test.cc LIBS tabula_gridworld)
