// gzip (RFC 1952) for HTTP answers that are text: a grid-world trace is a few
// megabytes of JSON that shrink about sixfold, and every byte saved is one the
// I/O thread does not copy into a socket. The deflate is Beast's own port of
// zlib's (boost/beast/zlib) and the CRC Boost's, so nothing new is needed.
#pragma once

#include <string>
#include <string_view>

namespace tabula::server {

// `data` in the gzip format, compressed at zlib's default level (6).
std::string gzip(std::string_view data);

// Whether an Accept-Encoding header value accepts gzip ("gzip" or "*", not
// with q=0).
bool accepts_gzip(std::string_view accept_encoding);

}  // namespace tabula::server
