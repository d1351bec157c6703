// A stream layer between a WebSocket and its TCP stream that sends everything
// a session writes during one turn of its strand in one write to the socket.
// Against the AI a move is answered by two `state` frames (the move, then the
// AI's reply); written one by one they cost two sendmsg calls, two TCP segments
// and two wake-ups of the client, and under load the socket writes were the
// largest cost of a move.
//
// Two kinds of writes share the pending buffer, in the order they are made:
// - write_text(): a whole text frame the session encodes itself (RFC 6455: a
//   server's frames are unmasked, so a frame is a 2-10 byte header and the
//   payload). This skips Beast's per-message write operation, which cost more
//   than the framing, and needs no queue of messages waiting for it.
// - async_write_some(): what Beast writes itself (the handshake response, pongs,
//   pings, the close frame). It is reported done as soon as it is buffered.
// Either schedules a flush, posted to the strand so that every frame of the
// current turn joins it (or made by end_turn(), see there); one write is in
// flight at a time, and what piles up meanwhile goes out when it ends. A failed
// write fails every later one, so the WebSocket sees the broken connection.
// Teardown (after the close handshake) waits until everything pending is on the
// wire.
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
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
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

  // Bytes accepted but not yet handed to the socket.
  std::size_t pending_bytes() const { return state_->pending.size(); }

  // Appends one unfragmented text frame carrying `payload`.
  void write_text(std::string_view payload) {
    if (state_->failed) return;
    std::string& out = state_->pending;
    out += static_cast<char>(0x81);  // FIN, opcode 1 (text)
    const std::uint64_t size = payload.size();
    if (size < 126) {
      out += static_cast<char>(size);
    } else if (size <= 0xFFFF) {
      out += static_cast<char>(126);
      for (int shift = 8; shift >= 0; shift -= 8) out += static_cast<char>((size >> shift) & 0xFF);
    } else {
      out += static_cast<char>(127);
      for (int shift = 56; shift >= 0; shift -= 8) out += static_cast<char>((size >> shift) & 0xFF);
    }
    out += payload;
    schedule_flush();
  }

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
            schedule_flush();
          }
          // Never complete inside the initiating call.
          boost::asio::post(get_executor(),
                            boost::beast::bind_front_handler(std::move(handler), state_->error,
                                                             state_->failed ? 0 : size));
        },
        token, buffers);
  }

  // A session that serves a message it has read brackets the work with these:
  // what it writes meanwhile only gathers, and end_turn() flushes it, so the
  // common reply needs no posted flush (a trip through the strand per request).
  void begin_turn() { state_->in_turn = true; }
  void end_turn() {
    state_->in_turn = false;
    if (!state_->flush_posted) flush();
  }

  // Calls `done` once nothing is pending or in flight (at once if so now).
  void when_drained(std::function<void()> done) {
    if (drained()) {
      boost::asio::post(get_executor(), std::move(done));
      return;
    }
    state_->on_drained = std::move(done);
  }

 private:
  // Shared with the posted flush and the write in flight, which may run after
  // the stream is gone (then owner is null).
  struct State {
    BatchingStream* owner = nullptr;
    std::string pending, in_flight;
    bool writing = false, flush_posted = false, failed = false, in_turn = false;
    boost::beast::error_code error;
    std::function<void()> on_drained;
  };

  static constexpr std::size_t kKeptCapacity = 16 * 1024;

  bool drained() const { return state_->failed || (!state_->writing && state_->pending.empty()); }

  void schedule_flush() {
    State& state = *state_;
    // A write in flight takes it next; a turn in progress, when it ends.
    if (state.writing || state.flush_posted || state.in_turn) return;
    state.flush_posted = true;
    boost::asio::post(get_executor(), [keep = state_] {
      keep->flush_posted = false;
      if (keep->owner) keep->owner->flush();
    });
  }

  void flush() {
    State& state = *state_;
    if (state.writing || state.failed || state.pending.empty()) return notify_drained();
    state.writing = true;
    state.in_flight.swap(state.pending);
    boost::asio::async_write(next_, boost::asio::buffer(state.in_flight),
                             [keep = state_](boost::beast::error_code ec, std::size_t) {
                               keep->writing = false;
                               keep->in_flight.clear();
                               // A rare big write (a long game list) should not
                               // pin its buffer to an idle connection.
                               if (keep->in_flight.capacity() > kKeptCapacity) {
                                 std::string().swap(keep->in_flight);
                               }
                               if (ec) {
                                 keep->failed = true;
                                 keep->error = ec;
                                 keep->pending.clear();
                               }
                               if (keep->owner) keep->owner->flush();
                             });
  }

  void notify_drained() {
    if (!drained() || !state_->on_drained) return;
    auto done = std::move(state_->on_drained);
    state_->on_drained = nullptr;
    done();
  }

  NextLayer next_;
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

// The WebSocket's close handshake ends by tearing down the TCP stream beneath;
// what is still pending (the close frame itself, often) goes out first.
template <class NextLayer>
void teardown(boost::beast::role_type role, BatchingStream<NextLayer>& stream,
              boost::beast::error_code& ec) {
  using boost::beast::websocket::teardown;
  teardown(role, stream.next_layer(), ec);
}

template <class NextLayer, class Handler>
void async_teardown(boost::beast::role_type role, BatchingStream<NextLayer>& stream,
                    Handler&& handler) {
  // std::function needs a copyable callable; the handler is move-only.
  auto shared = std::make_shared<std::decay_t<Handler>>(std::forward<Handler>(handler));
  stream.when_drained([role, &stream, shared] {
    using boost::beast::websocket::async_teardown;
    async_teardown(role, stream.next_layer(), std::move(*shared));
  });
}

}  // namespace tabula::server
