#include "server/ws_client.h"

#include <cctype>

#include <sys/socket.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <stdexcept>

namespace tabula::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

namespace {

using Duration = std::chrono::steady_clock::duration;

// Runs one asynchronous operation on `io` until it completes or `timeout`
// passes (zero: no deadline); then the stream closes and the operation fails with beast's timeout
// error. (SO_RCVTIMEO cannot give a deadline here: Asio's synchronous reads
// poll again when the socket reports EAGAIN, so a stalled read would hang.)
// `waited`, when given, says whether the operation had to wait: false when it
// completed on what had already arrived (io.poll() runs only ready handlers).
template <class Op>
beast::error_code run_with_deadline(net::io_context& io, beast::tcp_stream& stream,
                                    Duration timeout, Op&& op, bool* waited = nullptr) {
  beast::error_code result;
  bool done = false;
  if (timeout == Duration::zero()) {
    stream.expires_never();
  } else {
    stream.expires_after(timeout);
  }
  op([&](beast::error_code ec, auto&&...) {
    result = ec;
    done = true;
  });
  io.restart();
  if (waited) {
    io.poll();
    *waited = !done;
    io.restart();
  }
  while (!done && io.run_one() > 0) {
  }
  return result;
}

Duration to_duration(double seconds) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(seconds));
}

}  // namespace

struct WsClient::Impl {
  net::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  beast::flat_buffer buffer;
  Duration timeout;

  template <class Op>
  beast::error_code run(Op&& op, bool* waited = nullptr) {
    return run_with_deadline(io, ws.next_layer(), timeout, std::forward<Op>(op), waited);
  }
};

WsClient::WsClient(unsigned short port, double timeout_seconds)
    : WsClient("127.0.0.1", port, "/ws", timeout_seconds) {}

WsClient::WsClient(const std::string& host, unsigned short port, const std::string& path,
                   double timeout_seconds)
    : impl_(std::make_unique<Impl>()) {
  impl_->timeout = to_duration(timeout_seconds);
  const std::string where = host + ":" + std::to_string(port);
  tcp::resolver resolver(impl_->io);
  beast::error_code ec;
  const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
  if (ec) throw std::runtime_error("cannot resolve " + host + ": " + ec.message());
  ec = impl_->run([&](auto handler) { impl_->ws.next_layer().async_connect(endpoints, handler); });
  if (ec) throw std::runtime_error("connect to " + where + ": " + ec.message());
  // A bot's move is one small frame: send it at once (no Nagle delay).
  impl_->ws.next_layer().socket().set_option(tcp::no_delay(true), ec);
  websocket::response_type response;
  ec = impl_->run([&](auto handler) { impl_->ws.async_handshake(response, where, path, handler); });
  if (ec) {
    throw std::runtime_error("websocket handshake with " + where + path +
                             " failed: " + ec.message() + " (HTTP " +
                             std::to_string(response.result_int()) + ")");
  }
  impl_->ws.read_message_max(0);
}

void WsClient::set_timeout(double seconds) {
  impl_->timeout = to_duration(seconds);
}

WsClient::~WsClient() {
  impl_->ws.next_layer().close();
}

void WsClient::send(const json& message) {
  send_text(message.dump());
}

void WsClient::send_text(const std::string& text) {
  impl_->ws.text(true);
  const auto ec =
      impl_->run([&](auto handler) { impl_->ws.async_write(net::buffer(text), handler); });
  if (ec) throw std::runtime_error("send: " + ec.message());
}

void WsClient::abort() {
  // A shutdown(2) on the descriptor touches no Asio state: the blocked
  // operation sees the end of the stream and fails.
  ::shutdown(beast::get_lowest_layer(impl_->ws).socket().native_handle(), SHUT_RDWR);
}

json WsClient::receive() {
  bool waited = false;
  return receive(waited);
}

json WsClient::receive(bool& waited) {
  impl_->buffer.clear();
  const auto ec =
      impl_->run([&](auto handler) { impl_->ws.async_read(impl_->buffer, handler); }, &waited);
  if (ec) throw std::runtime_error("receive: " + ec.message());
  return json::parse(beast::buffers_to_string(impl_->buffer.data()));
}

json WsClient::receive_type(const std::string& type) {
  for (int skipped = 0; skipped < 1000; ++skipped) {
    json message = receive();
    if (message.value("type", "") == type) return message;
  }
  throw std::runtime_error("no " + type + " message in 1000 frames");
}

json WsClient::request(json message) {
  const int id = next_id_++;
  message["id"] = id;
  send(message);
  for (int skipped = 0; skipped < 1000; ++skipped) {
    json reply = receive();
    if (reply.contains("id") && reply["id"] == id) return reply;
  }
  throw std::runtime_error("no reply to " + message.dump());
}

void WsClient::set_receive_buffer(int bytes) {
  impl_->ws.next_layer().socket().set_option(net::socket_base::receive_buffer_size(bytes));
}

CloseInfo WsClient::wait_close() {
  for (int frames = 0; frames < 100000; ++frames) {
    impl_->buffer.clear();
    const auto ec = impl_->run([&](auto handler) { impl_->ws.async_read(impl_->buffer, handler); });
    if (ec == websocket::error::closed) {
      // Let go of the TCP connection at once, as a browser does, so the
      // server's teardown does not wait for this client's destructor.
      beast::error_code ignored;
      impl_->ws.next_layer().socket().shutdown(tcp::socket::shutdown_both, ignored);
      impl_->ws.next_layer().close();
      return {static_cast<int>(impl_->ws.reason().code),
              std::string(impl_->ws.reason().reason.data(), impl_->ws.reason().reason.size())};
    }
    if (ec) throw std::runtime_error("wait_close: " + ec.message());
  }
  throw std::runtime_error("wait_close: the server kept sending");
}

void WsClient::close() {
  impl_->run([&](auto handler) { impl_->ws.async_close(websocket::close_code::normal, handler); });
}

HttpReply http_get(unsigned short port, const std::string& target,
                   const std::vector<std::pair<std::string, std::string>>& headers) {
  net::io_context io;
  beast::tcp_stream stream(io);
  const auto timeout = to_duration(10);
  const tcp::endpoint endpoint{net::ip::make_address("127.0.0.1"), port};
  auto ec = run_with_deadline(io, stream, timeout,
                              [&](auto handler) { stream.async_connect(endpoint, handler); });
  if (ec) throw std::runtime_error("GET " + target + ": connect: " + ec.message());
  http::request<http::empty_body> request{http::verb::get, target, 11};
  request.set(http::field::host, "127.0.0.1");
  for (const auto& [name, value] : headers) request.set(name, value);
  request.keep_alive(false);
  ec = run_with_deadline(io, stream, timeout,
                         [&](auto handler) { http::async_write(stream, request, handler); });
  if (ec) throw std::runtime_error("GET " + target + ": " + ec.message());
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  ec = run_with_deadline(io, stream, timeout, [&](auto handler) {
    http::async_read(stream, buffer, response, handler);
  });
  if (ec) throw std::runtime_error("GET " + target + ": " + ec.message());
  HttpReply reply{static_cast<int>(response.result_int()),
                  std::string(response[http::field::content_type]),
                  response.body(),
                  {}};
  for (const auto& field : response) {
    std::string name(field.name_string());
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    reply.headers[name] = std::string(field.value());
  }
  return reply;
}

}  // namespace tabula::server
