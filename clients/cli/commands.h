// Subcommands register themselves: each cmd_*.cc defines one `add_*` function and
// a TABULA_COMMAND line, so adding a command touches no shared file. `order`
// fixes where the command appears in `tabula --help`.
#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

namespace tabula::cli {

struct CommandRegistration {
  int order;
  void (*add)(CLI::App& app);
};

std::vector<CommandRegistration>& command_registry();

struct CommandRegistrar {
  CommandRegistrar(int order, void (*add)(CLI::App&)) {
    command_registry().push_back({order, add});
  }
};

}  // namespace tabula::cli

#define TABULA_COMMAND_CONCAT2(a, b) a##b
#define TABULA_COMMAND_CONCAT(a, b) TABULA_COMMAND_CONCAT2(a, b)
#define TABULA_COMMAND(order, add_function)                           \
  static const ::tabula::cli::CommandRegistrar TABULA_COMMAND_CONCAT( \
      tabula_command_registrar_, __LINE__)(order, add_function)
