// `tabula`: the one command-line program. Subcommands live in cmd_*.cc.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "engine/version.h"

namespace tabula::cli {
std::vector<CommandRegistration>& command_registry() {
  static std::vector<CommandRegistration> registry;
  return registry;
}
}  // namespace tabula::cli

int main(int argc, char** argv) {
  CLI::App app{"Tabula: board-game AI engine, self-play Q-learner and game server"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  app.set_version_flag("--version", tabula::kTabulaVersion);
  auto registrations = tabula::cli::command_registry();
  std::sort(registrations.begin(), registrations.end(),
            [](const auto& a, const auto& b) { return a.order < b.order; });
  for (const auto& registration : registrations) registration.add(app);
  // Runs once the arguments are read, before the subcommand's callback.
  app.parse_complete_callback([&app] { tabula::cli::make_default_folders(app); });

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tabula: " << e.what() << " (see tabula --help)\n";
    return 2;
  } catch (const tabula::cli::UsageError& e) {
    std::cerr << "tabula: " << e.what() << "\n";
    return 2;
  } catch (const tabula::cli::RunError& e) {
    std::cerr << "tabula: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "tabula: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
