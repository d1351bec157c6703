// Connections after Beast's example servers (advanced-server, chat-multi): an
// HTTP session per accepted socket answers plain requests and, on a WebSocket
// upgrade of /ws, hands the socket to a WebSocket session. Each runs on its own
// strand; the WebSocket session has one outgoing queue with a single write in
// flight, the frame size limit and the per-connection rate limit.
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <memory>

#include "server/context.h"

namespace tabula::server {

// Serves one accepted connection (its socket's executor is a strand).
void start_session(boost::asio::ip::tcp::socket socket, ConnectionSlot slot);

}  // namespace tabula::server
