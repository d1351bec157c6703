# Each subcommand is one cmd_*.cc that registers itself (commands.h).
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
add_executable(tabula main.cc common.cc remote_play.cc ${command_sources})
target_link_libraries(tabula PRIVATE tabula_games CLI11::CLI11)
if(TARGET tabula_server)
  target_link_libraries(tabula PRIVATE tabula_server tabula_ws_client)
endif()
set_target_properties(tabula PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
