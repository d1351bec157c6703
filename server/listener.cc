#include "server/listener.h"

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>

#include "server/log.h"
#include "server/session.h"

namespace tabula::server {

namespace net = boost::asio;
using tcp = net::ip::tcp;

Listener::Listener(net::io_context& io, std::shared_ptr<ServerContext> context)
    : io_(io),
      acceptor_(net::make_strand(io)),
      retry_(acceptor_.get_executor()),
      context_(std::move(context)) {}

Result<std::shared_ptr<Listener>> Listener::bind(net::io_context& io, tcp::endpoint endpoint,
                                                 std::shared_ptr<ServerContext> context) {
  std::shared_ptr<Listener> listener(new Listener(io, std::move(context)));
  boost::system::error_code ec;
  const std::string address =
      endpoint.address().to_string() + ":" + std::to_string(endpoint.port());
  auto& acceptor = listener->acceptor_;
  if (acceptor.open(endpoint.protocol(), ec); ec) {
    return make_error("cannot open a socket for " + address + ": " + ec.message());
  }
  acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (acceptor.bind(endpoint, ec); ec) {
    return make_error("cannot bind " + address + ": " + ec.message());
  }
  if (acceptor.listen(net::socket_base::max_listen_connections, ec); ec) {
    return make_error("cannot listen on " + address + ": " + ec.message());
  }
  listener->port_ = acceptor.local_endpoint().port();
  return listener;
}

void Listener::run() {
  net::post(acceptor_.get_executor(), [self = shared_from_this()] { self->accept(); });
}

void Listener::stop() {
  net::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ignored;
    self->acceptor_.close(ignored);
  });
}

void Listener::accept() {
  acceptor_.async_accept(
      net::make_strand(io_),
      [self = shared_from_this()](boost::system::error_code ec, tcp::socket socket) {
        if (!self->acceptor_.is_open() || self->context_->stopping) return;
        if (ec) {
          // Out of file descriptors, a connection reset before accept: keep
          // accepting, after a pause so that a persistent error does not spin.
          log_line(std::string("accept: ") + ec.message());
          self->retry_.expires_after(std::chrono::milliseconds(50));
          self->retry_.async_wait([self](boost::system::error_code) { self->accept(); });
          return;
        }
        socket.set_option(tcp::no_delay(true), ec);
        start_session(std::move(socket), ConnectionSlot(self->context_));
        self->accept();
      });
}

}  // namespace tabula::server
