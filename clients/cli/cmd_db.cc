// `tabula db copy FROM TO`, `tabula db check DB`, `tabula db upgrade DB`: a
// whole database between backends (store/copy.h), its integrity checks, and
// an older schema brought up to date in place.
#include <iomanip>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "store/copy.h"
#include "store/database.h"
#include "store/migrations.h"

namespace tabula::cli {
namespace {

nlohmann::json tables_json(const std::vector<store::TableSummary>& tables) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& t : tables) {
    out.push_back({{"table", t.table}, {"rows", t.rows}, {"checksum", t.checksum}});
  }
  return out;
}

void add_db_copy(CLI::App& db) {
  struct Options {
    std::string from, to;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  auto* command = db.add_subcommand(
      "copy", "Copy a whole database into an empty one (SQLite <-> PostgreSQL), then compare");
  command->add_option("FROM", options->from, "The database to copy (a --db URL; only read)")
      ->required();
  command
      ->add_option("TO", options->to,
                   "The database to fill: made if missing, and empty of Tabula's rows")
      ->required();
  command->add_flag("--json", options->json,
                    "Print {\"from\",\"to\",\"identical\",\"tables\":[{\"table\",\"rows\","
                    "\"checksum\"}]}");
  command->callback([options] {
    for (const std::string* url : {&options->from, &options->to}) {
      if (auto parsed = store::parse_database_url(*url); !parsed) throw UsageError(parsed.error());
    }
    auto report = store::copy_database(options->from, options->to);
    if (!report) throw RunError(report.error());
    if (options->json) {
      std::cout << nlohmann::json{{"from", report->from},
                                  {"to", report->to},
                                  {"identical", report->identical()},
                                  {"tables", tables_json(report->copied)}}
                       .dump()
                << "\n";
    } else {
      std::cout << std::left << std::setw(22) << "table" << std::right << std::setw(12) << "rows"
                << "  checksum (both sides)\n";
      for (std::size_t i = 0; i < report->copied.size(); ++i) {
        const auto& copied = report->copied[i];
        const auto& source = report->source[i];
        std::cout << std::left << std::setw(22) << copied.table << std::right << std::setw(12)
                  << copied.rows << "  " << copied.checksum
                  << (copied == source ? ""
                                       : "  DIFFERS from " + std::to_string(source.rows) +
                                             " rows " + source.checksum)
                  << "\n";
      }
    }
    if (!report->identical()) {
      throw RunError("db copy: " + report->to + " does not hold the same rows as " + report->from);
    }
    std::cerr << "copied " << report->from << " into " << report->to
              << ": every table's rows and checksum match\n";
  });
}

void add_db_check(CLI::App& db) {
  struct Options {
    std::string db;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  auto* command = db.add_subcommand("check", "Check a database's integrity (either backend)");
  command->add_option("DB", options->db, "The database (a --db URL; only read)")->required();
  command->add_flag("--json", options->json,
                    "Print {\"db\",\"backend\",\"schema_version\",\"ok\",\"problems\",\"notes\","
                    "\"tables\"}");
  command->callback([options] {
    if (auto parsed = store::parse_database_url(options->db); !parsed) {
      throw UsageError(parsed.error());
    }
    auto report = store::check_database(options->db);
    if (!report) throw RunError(report.error());
    if (options->json) {
      std::cout << nlohmann::json{{"db", report->where},
                                  {"backend", store::backend_name(report->backend)},
                                  {"schema_version", report->schema_version},
                                  {"ok", report->problems.empty()},
                                  {"problems", report->problems},
                                  {"notes", report->notes},
                                  {"tables", tables_json(report->tables)}}
                       .dump()
                << "\n";
    } else {
      std::cout << report->where << " (" << store::backend_name(report->backend)
                << ", schema version " << report->schema_version
                << "): " << (report->problems.empty() ? "ok" : "PROBLEMS") << "\n";
      for (const auto& problem : report->problems) std::cout << "  " << problem << "\n";
      for (const auto& note : report->notes) std::cout << "  note: " << note << "\n";
      for (const auto& t : report->tables) {
        std::cout << "  " << std::left << std::setw(22) << t.table << std::right << std::setw(12)
                  << t.rows << " rows\n";
      }
    }
    if (!report->problems.empty()) {
      throw RunError(report->where + ": " + std::to_string(report->problems.size()) +
                     " problems found");
    }
  });
}

void add_db_upgrade(CLI::App& db) {
  auto url = std::make_shared<std::string>();
  auto* command = db.add_subcommand(
      "upgrade", "Bring an older database's schema to this tabula's version, in place");
  command->add_option("DB", *url, "The database (a --db URL)")->required();
  command->callback([url] {
    if (auto parsed = store::parse_database_url(*url); !parsed) throw UsageError(parsed.error());
    auto before = store::connect(*store::parse_database_url(*url), store::Access::kRead);
    int from = 0;
    if (before) {
      if (auto version = (*before)->schema_version(); version) from = *version;
      (*before).reset();
    }
    auto opened = store::open_database(*url, store::Access::kWrite);
    if (!opened) throw RunError(opened.error());
    std::cout << (*opened)->where() << ": schema version " << store::kSchemaVersion
              << (from == store::kSchemaVersion ? " (already)"
                                                : " (was " + std::to_string(from) + ")")
              << "\n";
  });
}

void add_db_command(CLI::App& app) {
  auto* db = app.add_subcommand("db", "Databases: copy between backends, check, upgrade");
  db->require_subcommand(1);
  add_db_copy(*db);
  add_db_check(*db);
  add_db_upgrade(*db);
}

}  // namespace

TABULA_COMMAND(88, add_db_command);

}  // namespace tabula::cli
