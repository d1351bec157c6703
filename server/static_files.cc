#include "server/static_files.h"

#include <filesystem>
#include <system_error>

namespace tabula::server {

Result<std::string> resolve_static_file(const std::string& web_root, std::string_view target) {
  namespace fs = std::filesystem;
  const auto end = target.find_first_of("?#");
  std::string path(target.substr(0, end));
  if (path.empty() || path[0] != '/') return make_error("bad target: must start with '/'");
  if (path.find('\\') != std::string::npos || path.find('\0') != std::string::npos) {
    return make_error("bad target: backslash or NUL");
  }
  if (path.back() == '/') path += "index.html";
  std::string relative;
  for (std::size_t start = 1; start <= path.size();) {
    std::size_t slash = path.find('/', start);
    if (slash == std::string::npos) slash = path.size();
    const std::string_view segment = std::string_view(path).substr(start, slash - start);
    if (segment.empty()) return make_error("bad target: empty path segment");
    if (segment[0] == '.') return make_error("bad target: '.', '..' and hidden names are refused");
    if (!relative.empty()) relative += '/';
    relative.append(segment);
    start = slash + 1;
  }
  std::error_code error;
  const fs::path root = fs::canonical(web_root, error);
  if (error) return make_error("web root '" + web_root + "' does not exist");
  fs::path file = fs::canonical(root / relative, error);
  if (error) return make_error("not found: " + relative);
  if (fs::is_directory(file)) file = fs::canonical(file / "index.html", error);
  if (error) return make_error("not found: " + relative);
  // A symlink inside the root may point outside it: compare real paths.
  const auto [root_end, file_it] =
      std::mismatch(root.begin(), root.end(), file.begin(), file.end());
  if (root_end != root.end()) return make_error("bad target: leaves the web root");
  if (!fs::is_regular_file(file)) return make_error("not found: " + relative);
  return file.string();
}

std::string_view mime_type(std::string_view path) {
  const auto dot = path.rfind('.');
  const std::string_view ext = dot == std::string_view::npos ? "" : path.substr(dot + 1);
  if (ext == "html" || ext == "htm") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json") return "application/json";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "png") return "image/png";
  if (ext == "ico") return "image/x-icon";
  if (ext == "txt" || ext == "md") return "text/plain; charset=utf-8";
  if (ext == "wasm") return "application/wasm";
  return "application/octet-stream";
}

}  // namespace tabula::server
