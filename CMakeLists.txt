cmake_minimum_required(VERSION 3.25)
project(tabula LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Release keeps asserts off; RelWithDebInfo is the profiling build.
add_compile_options(-Wall -Wextra -Wpedantic)

option(TABULA_BUILD_SERVER "Build the Boost.Beast server" ON)
option(TABULA_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TABULA_FUZZ "Build tests/fuzz as libFuzzer programs (clang; scripts/fuzz)" OFF)

find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)  # libpq (Debian libpq-dev): the store's PostgreSQL backend
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
if(TABULA_BUILD_SERVER)
  find_package(Boost 1.81 REQUIRED)
endif()
if(TABULA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(GoogleTest)
enable_testing()

# tabula_test(NAME SOURCES... LIBS lib... [POSTGRES]): one GoogleTest binary, its
# tests registered with ctest. Tests labelled "slow" are left out of the default
# run. POSTGRES: some of its tests run on PostgreSQL too (tests/test_database.h):
# they share the server the ctest fixture "postgres" starts
# (tests/postgres_server.h).
function(tabula_test name)
  cmake_parse_arguments(ARG "POSTGRES" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  set(properties TIMEOUT 120)
  if(ARG_LABELS)
    set(properties TIMEOUT 300 LABELS "${ARG_LABELS}")
  endif()
  if(ARG_POSTGRES)
    target_link_libraries(${name} PRIVATE tabula_test_database)
    list(APPEND properties FIXTURES_REQUIRED postgres)
  endif()
  # TIMEOUT: a test that hangs (a socket read that never returns) fails in bounded
  # time instead of stalling the run; the slowest default test takes seconds.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

add_subdirectory(engine)
add_subdirectory(games)
add_subdirectory(store)
if(TABULA_BUILD_SERVER)
  add_subdirectory(server)
endif()
add_subdirectory(clients)
add_subdirectory(tests)
if(TABULA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
