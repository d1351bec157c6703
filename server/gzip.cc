#include "server/gzip.h"

#include <boost/beast/zlib/deflate_stream.hpp>
#include <boost/crc.hpp>
#include <cstdint>

namespace tabula::server {

namespace zlib = boost::beast::zlib;

namespace {

void append_le32(std::string& out, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((value >> (8 * i)) & 0xff);
}

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

}  // namespace

std::string gzip(std::string_view data) {
  // The header: magic, deflate, no flags, no time, no extra flags, OS unknown.
  std::string out("\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\xff", 10);
  zlib::deflate_stream deflate;
  deflate.reset(6, 15, 8, zlib::Strategy::normal);  // raw deflate, as gzip wraps it
  const std::size_t header = out.size();
  out.resize(header + deflate.upper_bound(data.size()));
  zlib::z_params stream{};
  stream.next_in = data.data();
  stream.avail_in = data.size();
  stream.next_out = out.data() + header;
  stream.avail_out = out.size() - header;
  boost::beast::error_code ec;
  // One step: the output has room for the bound, so this ends the stream
  // (zlib reports that as end_of_stream).
  deflate.write(stream, zlib::Flush::finish, ec);
  out.resize(header + stream.total_out);
  boost::crc_32_type crc;
  crc.process_bytes(data.data(), data.size());
  append_le32(out, crc.checksum());
  append_le32(out, static_cast<std::uint32_t>(data.size()));  // the size modulo 2^32
  return out;
}

bool accepts_gzip(std::string_view accept_encoding) {
  while (!accept_encoding.empty()) {
    const auto comma = accept_encoding.find(',');
    std::string_view item = accept_encoding.substr(0, comma);
    accept_encoding.remove_prefix(comma == std::string_view::npos ? accept_encoding.size()
                                                                  : comma + 1);
    const auto semicolon = item.find(';');
    const std::string_view coding = trimmed(item.substr(0, semicolon));
    if (coding != "gzip" && coding != "*") continue;
    if (semicolon == std::string_view::npos) return true;
    std::string_view parameter = trimmed(item.substr(semicolon + 1));
    if (!parameter.starts_with("q=")) return true;
    parameter.remove_prefix(2);
    // q=0, 0.0, 0.00, 0.000 refuse; any other weight accepts.
    return parameter.find_first_not_of("0.") != std::string_view::npos;
  }
  return false;
}

}  // namespace tabula::server
