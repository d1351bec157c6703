// Static files for the web client: which file a request target names under the
// web root (never outside it), and its MIME type. Free of Beast so the path
// rules are unit-tested on their own.
#pragma once

#include <string>
#include <string_view>

#include "engine/result.h"

namespace tabula::server {

// The file under `web_root` that `target` (the request target, "/js/app.js?v=2")
// names: "/" and folders map to index.html. Refused (an error saying why): a
// target not starting with '/', any ".." or "." segment, hidden names (".git"),
// backslashes or NUL bytes, and anything whose real path (symlinks resolved)
// leaves the root. A missing file is an error too; the caller answers 404.
Result<std::string> resolve_static_file(const std::string& web_root, std::string_view target);

// Content-Type for a file name by its extension (application/octet-stream if unknown).
std::string_view mime_type(std::string_view path);

}  // namespace tabula::server
