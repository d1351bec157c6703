// A bare Boost.Beast WebSocket server of the same shape as `tabula serve` under
// the load generator, so that anyone can measure how far the game server is
// from what Beast alone costs (docs/benchmarks.md, "Against a bare Beast echo"):
// one port, I/O threads running one io_context, a strand per connection
// (Beast's advanced-server example), TCP_NODELAY, permessage-deflate off, and
// for every message read two text frames written back, as the game server
// answers a move with its `state` and the AI's reply `state`. Each reply is
// the request followed by spaces up to --reply-bytes (default 420, about a
// tic-tac-toe `state` frame), written with Beast's own async_write, one frame
// after the other; then the next read. Nothing else: no parsing, no game, no
// lock, no allocation per message once the buffers have grown. Its timeouts
// are Beast's suggested ones for a server, as in Beast's examples; with
// --no-idle-timeout the idle timeout is off (Beast then re-arms no timer per
// message read, which tabula serve avoids by a timer of its own).
//
//   build/bench/ws_echo [--port 0] [--threads 1] [--reply-bytes 420] [--no-idle-timeout]
//
// It prints "serving on http://127.0.0.1:PORT/" (the line the load generator
// waits for, as `tabula serve` prints it) and runs until SIGINT or SIGTERM.
// `server_load --echo build/bench/ws_echo` measures it;
// `server_load --compare-echo build/bench/ws_echo` measures both in one run.
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

std::size_t reply_bytes = 420;
bool idle_timeout = true;

class EchoSession : public std::enable_shared_from_this<EchoSession> {
 public:
  explicit EchoSession(tcp::socket&& socket) : ws_(std::move(socket)) {}

  void run() {
    net::dispatch(ws_.get_executor(), [self = shared_from_this()] {
      self->ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
      self->ws_.async_accept(
          beast::bind_front_handler(&EchoSession::on_accept, self->shared_from_this()));
    });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (!ec) read();
  }

  void read() {
    buffer_.consume(buffer_.size());
    ws_.async_read(buffer_, beast::bind_front_handler(&EchoSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return;
    const auto data = buffer_.cdata();
    reply_.assign(static_cast<const char*>(data.data()), data.size());
    if (reply_.size() < reply_bytes) reply_.resize(reply_bytes, ' ');
    ws_.text(true);
    ws_.async_write(net::buffer(reply_), [self = shared_from_this()](beast::error_code ec,
                                                                     std::size_t) {
      if (ec) return;
      self->ws_.async_write(net::buffer(self->reply_), [self](beast::error_code ec, std::size_t) {
        if (!ec) self->read();
      });
    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::string reply_;
};

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(net::io_context& io, tcp::endpoint endpoint) : io_(io), acceptor_(net::make_strand(io)) {
    acceptor_.open(endpoint.protocol());
    acceptor_.set_option(net::socket_base::reuse_address(true));
    acceptor_.bind(endpoint);
    acceptor_.listen(net::socket_base::max_listen_connections);
  }
  unsigned short port() const { return acceptor_.local_endpoint().port(); }
  void accept() {
    acceptor_.async_accept(net::make_strand(io_),
                           [self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
                             if (!ec) {
                               socket.set_option(tcp::no_delay(true), ec);
                               std::make_shared<EchoSession>(std::move(socket))->run();
                             }
                             self->accept();
                           });
  }

 private:
  net::io_context& io_;
  tcp::acceptor acceptor_;
};

}  // namespace

int main(int argc, char** argv) {
  unsigned short port = 0;
  int threads = 1;
  const auto usage = [] {
    std::fprintf(stderr,
                 "usage: ws_echo [--port P] [--threads N] [--reply-bytes B] [--no-idle-timeout]\n");
    return 2;
  };
  for (int i = 1; i < argc; i += 2) {
    const std::string_view flag = argv[i];
    if (flag == "--no-idle-timeout") {
      idle_timeout = false;
      --i;
      continue;
    }
    if (i + 1 >= argc) return usage();
    if (flag == "--port") {
      port = static_cast<unsigned short>(std::atoi(argv[i + 1]));
    } else if (flag == "--threads") {
      threads = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--reply-bytes") {
      reply_bytes = static_cast<std::size_t>(std::atol(argv[i + 1]));
    } else {
      return usage();
    }
  }
  net::io_context io(threads);
  auto listener =
      std::make_shared<Listener>(io, tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  listener->accept();
  std::printf("serving on http://127.0.0.1:%u/\n", listener->port());
  std::fflush(stdout);
  net::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](beast::error_code, int) { io.stop(); });
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back([&] { io.run(); });
  io.run();
  for (auto& thread : pool) thread.join();
  return 0;
}
