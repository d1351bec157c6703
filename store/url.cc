#include "store/url.h"

#include <algorithm>

namespace tabula::store {
namespace {

bool starts_with(const std::string& text, std::string_view prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// "key=value" pairs separated by spaces, as libpq's keyword strings are
// (values may be quoted); only the keys matter here.
bool names_keyword(const std::string& conninfo, std::string_view key) {
  std::size_t at = 0;
  while (at < conninfo.size()) {
    while (at < conninfo.size() && conninfo[at] == ' ') ++at;
    const std::size_t equals = conninfo.find('=', at);
    if (equals == std::string::npos) return false;
    std::string name = conninfo.substr(at, equals - at);
    while (!name.empty() && name.back() == ' ') name.pop_back();
    if (name == key) return true;
    at = equals + 1;
    while (at < conninfo.size() && conninfo[at] == ' ') ++at;
    if (at < conninfo.size() && conninfo[at] == '\'') {
      for (++at; at < conninfo.size() && conninfo[at] != '\''; ++at) {
        if (conninfo[at] == '\\') ++at;
      }
      ++at;
    } else {
      while (at < conninfo.size() && conninfo[at] != ' ') ++at;
    }
  }
  return false;
}

constexpr const char* kNoPassword =
    ": a password on the command line shows in `ps`; give it in PGPASSWORD or ~/.pgpass";

}  // namespace

Result<DatabaseUrl> parse_database_url(const std::string& text) {
  DatabaseUrl url;
  url.text = text;
  if (starts_with(text, "postgresql://") || starts_with(text, "postgres://")) {
    url.backend = Backend::kPostgres;
    // postgresql://[user[:password]@]host[:port][/dbname][?options]
    const std::size_t authority = text.find("//") + 2;
    const std::size_t end = std::min(text.find_first_of("/?", authority), text.size());
    const std::string userinfo_host = text.substr(authority, end - authority);
    const std::size_t at = userinfo_host.rfind('@');
    if (at != std::string::npos && userinfo_host.substr(0, at).find(':') != std::string::npos) {
      return make_error("--db " + text.substr(0, authority) + "...: the URL has a password" +
                        kNoPassword);
    }
    if (text.find("password=", end) != std::string::npos) {
      return make_error("--db: the URL has a password option" + std::string(kNoPassword));
    }
    url.conninfo = text;
    return url;
  }
  if (starts_with(text, "sqlite:")) {
    url.path = text.substr(7);
    if (starts_with(url.path, "//")) url.path = url.path.substr(2);  // sqlite://FILE
    if (url.path.empty()) return make_error("--db sqlite: names no file (sqlite:FILE)");
    return url;
  }
  if (text.find('=') != std::string::npos && text.find('/') == std::string::npos) {
    url.backend = Backend::kPostgres;
    if (names_keyword(text, "password")) {
      return make_error("--db: the keyword string has a password" + std::string(kNoPassword));
    }
    url.conninfo = text;
    return url;
  }
  if (text.find("://") != std::string::npos) {
    return make_error("--db " + text +
                      ": not a database URL Tabula knows (a file, sqlite:FILE, "
                      "postgresql://user@host:port/dbname)");
  }
  url.path = text;
  return url;
}

}  // namespace tabula::store
