// A stream layer between a WebSocket and its TCP stream that lets a session
// send several frames with one write to the socket. Against the AI a move is
// answered by two `state` frames (the move, then the AI's reply); written one
// by one they cost two sendmsg calls, two TCP segments and two wake-ups of the
// client. Under load the write to the socket was the largest cost of a move.
//
// While the session holds the stream (hold(true): it has more frames queued),
// writes are copied into a pending buffer and reported done at once; release
// (hold(false)) writes everything pending as one. Writes made while not held,
// such as the pongs and the close frame Beast sends itself, go out as soon as no
// other write is on the wire. One write is in flight at a time; a failed write
// fails every later one, so the WebSocket sees the broken connection.
//
// Everything runs on the stream's executor (the session's strand).
#pragma once

#include <boost/asio/async_result.hpp>
#include <boost/asio/buffer.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/error.hpp>
#include <boost/beast/core/role.hpp>
#include <boost/beast/websocket/teardown.hpp>
#include <memory>
#include <string>
#include <utility>

namespace tabula::server {

template <class NextLayer>
class BatchingStream {
 public:
  using executor_type = typename NextLayer::executor_type;
  using next_layer_type = NextLayer;

  template <class... Args>
  explicit BatchingStream(Args&&... args) : next_(std::forward<Args>(args)...) {
    state_->owner = this;
  }
  ~BatchingStream() { state_->owner = nullptr; }
  BatchingStream(const BatchingStream&) = delete;
  BatchingStream& operator=(const BatchingStream&) = delete;

  executor_type get_executor() noexcept { return next_.get_executor(); }
  NextLayer& next_layer() noexcept { return next_; }
  const NextLayer& next_layer() const noexcept { return next_; }

  // While held, writes wait in the pending buffer; releasing writes them.
  void hold(bool on) {
    held_ = on;
    flush_if_due();
  }
  // Bytes accepted but not yet handed to the socket.
  std::size_t pending_bytes() const { return state_->pending.size(); }

  template <class MutableBuffers, class Token>
  auto async_read_some(const MutableBuffers& buffers, Token&& token) {
    return next_.async_read_some(buffers, std::forward<Token>(token));
  }

  template <class ConstBuffers, class Token>
  auto async_write_some(const ConstBuffers& buffers, Token&& token) {
    return boost::asio::async_initiate<Token, void(boost::beast::error_code, std::size_t)>(
        [this](auto handler, const ConstBuffers& data) {
          std::size_t size = 0;
          if (!state_->failed) {
            for (auto it = boost::asio::buffer_sequence_begin(data);
                 it != boost::asio::buffer_sequence_end(data); ++it) {
              const boost::asio::const_buffer part = *it;
              state_->pending.append(static_cast<const char*>(part.data()), part.size());
              size += part.size();
            }
            flush_if_due();
          }
          // Never complete inside the initiating call.
          boost::asio::post(get_executor(),
                            boost::beast::bind_front_handler(std::move(handler), state_->error,
                                                             state_->failed ? 0 : size));
        },
        token, buffers);
  }

 private:
  // Shared with the write in flight, which may finish after the stream is gone
  // (then owner is null).
  struct State {
    BatchingStream* owner = nullptr;
    std::string pending, in_flight;
    bool writing = false, failed = false;
    boost::beast::error_code error;
  };

  // A held stream still writes once this much is pending, so a session that
  // always has frames queued (a busy spectator) does not buffer without end.
  static constexpr std::size_t kFlushBytes = 64 * 1024;

  void flush_if_due() {
    if (!held_ || state_->pending.size() >= kFlushBytes) flush();
  }

  void flush() {
    State& state = *state_;
    if (state.writing || state.failed || state.pending.empty()) return;
    state.writing = true;
    state.in_flight.swap(state.pending);
    boost::asio::async_write(next_, boost::asio::buffer(state.in_flight),
                             [keep = state_](boost::beast::error_code ec, std::size_t) {
                               keep->writing = false;
                               keep->in_flight.clear();
                               if (ec) {
                                 keep->failed = true;
                                 keep->error = ec;
                                 keep->pending.clear();
                                 return;
                               }
                               if (keep->owner) keep->owner->flush_if_due();
                             });
  }

  NextLayer next_;
  std::shared_ptr<State> state_ = std::make_shared<State>();
  bool held_ = false;
};

// The WebSocket's close handshake ends by tearing down the TCP stream beneath.
template <class NextLayer>
void teardown(boost::beast::role_type role, BatchingStream<NextLayer>& stream,
              boost::beast::error_code& ec) {
  using boost::beast::websocket::teardown;
  teardown(role, stream.next_layer(), ec);
}

template <class NextLayer, class Handler>
void async_teardown(boost::beast::role_type role, BatchingStream<NextLayer>& stream,
                    Handler&& handler) {
  using boost::beast::websocket::async_teardown;
  async_teardown(role, stream.next_layer(), std::forward<Handler>(handler));
}

}  // namespace tabula::server
