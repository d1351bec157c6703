# Each subcommand is one cmd_*.cc that registers itself (commands.h).
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
# The shared progress display (progress.h), also used by its test and bench/.
add_library(tabula_progress STATIC progress.cc)
target_include_directories(tabula_progress PUBLIC ${PROJECT_SOURCE_DIR})
tabula_test(progress_test SOURCES progress_test.cc LIBS tabula_progress)

add_executable(tabula main.cc common.cc data_paths.cc live_report.cc remote_play.cc shipped_models.cc ws_url.cc
  ${command_sources})
target_link_libraries(tabula PRIVATE tabula_games tabula_store tabula_progress CLI11::CLI11)
# The shipped files when the program runs from its build tree (data_paths.h).
target_compile_definitions(tabula PRIVATE TABULA_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
if(TARGET tabula_server)
  target_link_libraries(tabula PRIVATE tabula_server tabula_ws_client)
  # Bots and tournaments over the protocol (tabula bot run, tabula tournament).
  target_sources(tabula PRIVATE bot_runner.cc tournament_export.cc tournament_run.cc
    tournament_view.cc)
endif()
set_target_properties(tabula PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
