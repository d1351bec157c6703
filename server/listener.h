// Accepts connections and starts a session for each, after Beast's example
// listener: every socket gets its own strand, and an accept error is logged and
// accepting goes on after a short pause (only closing the acceptor stops it).
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <memory>

#include "engine/result.h"
#include "server/context.h"

namespace tabula::server {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  // Binds `endpoint`; an error names the address.
  static Result<std::shared_ptr<Listener>> bind(boost::asio::io_context& io,
                                                boost::asio::ip::tcp::endpoint endpoint,
                                                std::shared_ptr<ServerContext> context);
  void run();
  void stop();  // closes the acceptor (posted to its strand)
  unsigned short port() const { return port_; }

 private:
  Listener(boost::asio::io_context& io, std::shared_ptr<ServerContext> context);
  void accept();

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer retry_;  // pause after an accept error
  std::shared_ptr<ServerContext> context_;
  unsigned short port_ = 0;
};

}  // namespace tabula::server
