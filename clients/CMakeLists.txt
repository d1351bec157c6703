add_subdirectory(cli)

# The example C++ bot (clients/bots/example_bot.cc): Boost.Beast, on its own,
# as an outside bot would be built.
if(TABULA_BUILD_SERVER)
  add_executable(example_bot bots/example_bot.cc)
  target_link_libraries(example_bot PRIVATE Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
  target_compile_definitions(example_bot PRIVATE BOOST_ASIO_NO_DEPRECATED)
  set_target_properties(example_bot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
