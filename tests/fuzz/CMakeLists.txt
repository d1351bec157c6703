# One fuzz target per untrusted input (docs/reliability.md, "Fuzzing").
# With -DTABULA_FUZZ=ON (scripts/fuzz's own clang build, every library compiled
# with -fsanitize=fuzzer-no-link,address,undefined) each is a libFuzzer program.
# In every other build each is a replay program, and a default test replays the
# seed corpus and every saved crash through it.
set(TABULA_FUZZ_TARGETS game_text_fuzz checkers_pdn_fuzz model_file_fuzz endgame_file_fuzz)
set(game_text_fuzz_LIBS tabula_games)
set(checkers_pdn_fuzz_LIBS tabula_checkers)
set(model_file_fuzz_LIBS tabula_engine)
set(endgame_file_fuzz_LIBS tabula_checkers)
if(TARGET tabula_server_core)
  list(APPEND TABULA_FUZZ_TARGETS database_fuzz protocol_fuzz)
  set(database_fuzz_LIBS tabula_server_core)
  set(protocol_fuzz_LIBS tabula_server_core)
endif()

add_custom_target(fuzzers)
foreach(name IN LISTS TABULA_FUZZ_TARGETS)
  if(TABULA_FUZZ)
    add_executable(${name} ${name}.cc)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${name}.cc replay_main.cc)
    add_test(NAME Fuzz.${name}.ReplaysTheCorpusAndEveryCrash
      COMMAND ${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
              ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
    set_tests_properties(Fuzz.${name}.ReplaysTheCorpusAndEveryCrash PROPERTIES TIMEOUT 120)
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${${name}_LIBS})
  add_dependencies(fuzzers ${name})
endforeach()
