add_subdirectory(tictactoe)
add_subdirectory(checkers)
add_subdirectory(gridworld)

# The one place games are registered (registry.cc).
add_library(tabula_games STATIC registry.cc)
target_link_libraries(tabula_games PUBLIC tabula_engine tabula_tictactoe)
foreach(game checkers gridworld)
  if(TARGET tabula_${game})
    target_link_libraries(tabula_games PUBLIC tabula_${game})
  endif()
endforeach()
