#include "server/test_client.h"

#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <stdexcept>

namespace tabula::server::testing {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

namespace {

// Blocking reads with a deadline: SO_RCVTIMEO makes a stalled read fail
// instead of hanging the test.
void set_timeout(tcp::socket& socket, double seconds) {
  timeval tv{};
  tv.tv_sec = static_cast<long>(seconds);
  tv.tv_usec = static_cast<long>((seconds - static_cast<double>(tv.tv_sec)) * 1e6);
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
}

}  // namespace

struct TestClient::Impl {
  net::io_context io;
  websocket::stream<tcp::socket> ws{io};
  beast::flat_buffer buffer;
};

TestClient::TestClient(unsigned short port, double timeout_seconds)
    : impl_(std::make_unique<Impl>()) {
  auto& socket = impl_->ws.next_layer();
  socket.connect({net::ip::make_address("127.0.0.1"), port});
  set_timeout(socket, timeout_seconds);
  websocket::response_type response;
  beast::error_code ec;
  impl_->ws.handshake(response, "127.0.0.1:" + std::to_string(port), "/ws", ec);
  if (ec) {
    throw std::runtime_error("websocket handshake failed: " + ec.message() + " (HTTP " +
                             std::to_string(response.result_int()) + ")");
  }
  impl_->ws.read_message_max(0);
}

TestClient::~TestClient() {
  beast::error_code ignored;
  impl_->ws.next_layer().close(ignored);
}

void TestClient::send(const json& message) {
  send_text(message.dump());
}

void TestClient::send_text(const std::string& text) {
  impl_->ws.text(true);
  impl_->ws.write(net::buffer(text));
}

json TestClient::receive() {
  impl_->buffer.clear();
  beast::error_code ec;
  impl_->ws.read(impl_->buffer, ec);
  if (ec) throw std::runtime_error("receive: " + ec.message());
  return json::parse(beast::buffers_to_string(impl_->buffer.data()));
}

json TestClient::receive_type(const std::string& type) {
  for (int skipped = 0; skipped < 1000; ++skipped) {
    json message = receive();
    if (message.value("type", "") == type) return message;
  }
  throw std::runtime_error("no " + type + " message in 1000 frames");
}

json TestClient::request(json message) {
  const int id = next_id_++;
  message["id"] = id;
  send(message);
  for (int skipped = 0; skipped < 1000; ++skipped) {
    json reply = receive();
    if (reply.contains("id") && reply["id"] == id) return reply;
  }
  throw std::runtime_error("no reply to " + message.dump());
}

CloseInfo TestClient::wait_close() {
  for (int frames = 0; frames < 100000; ++frames) {
    impl_->buffer.clear();
    beast::error_code ec;
    impl_->ws.read(impl_->buffer, ec);
    if (ec == websocket::error::closed) {
      // Let go of the TCP connection at once, as a browser does, so the
      // server's teardown does not wait for this client's destructor.
      beast::error_code ignored;
      impl_->ws.next_layer().shutdown(tcp::socket::shutdown_both, ignored);
      impl_->ws.next_layer().close(ignored);
      return {static_cast<int>(impl_->ws.reason().code),
              std::string(impl_->ws.reason().reason.data(), impl_->ws.reason().reason.size())};
    }
    if (ec) throw std::runtime_error("wait_close: " + ec.message());
  }
  throw std::runtime_error("wait_close: the server kept sending");
}

void TestClient::close() {
  beast::error_code ignored;
  impl_->ws.close(websocket::close_code::normal, ignored);
}

HttpReply http_get(unsigned short port, const std::string& target) {
  net::io_context io;
  tcp::socket socket(io);
  socket.connect({net::ip::make_address("127.0.0.1"), port});
  set_timeout(socket, 10);
  http::request<http::empty_body> request{http::verb::get, target, 11};
  request.set(http::field::host, "127.0.0.1");
  request.keep_alive(false);
  http::write(socket, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(socket, buffer, response);
  return {static_cast<int>(response.result_int()), std::string(response[http::field::content_type]),
          response.body()};
}

}  // namespace tabula::server::testing
