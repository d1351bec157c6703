#include "server/session.h"

#include <atomic>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>
#include <optional>

#include "server/batching_stream.h"
#include "server/http.h"
#include "server/io_mailbox.h"
#include "server/log.h"
#include "server/protocol.h"
#include "server/rate_limit.h"

namespace tabula::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// Bytes queued for a client that does not read (written by the server, not yet
// taken by the socket): past this the client is dropped rather than let its
// queue grow without bound.
constexpr std::size_t kMaxPendingBytes = 4 * 1024 * 1024;
constexpr std::size_t kMaxHttpBody = 8 * 1024;

std::string number_text(double rate) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", rate);
  return text;
}

std::string peer_address(const tcp::socket& socket) {
  beast::error_code ec;
  const auto endpoint = socket.remote_endpoint(ec);
  return ec ? "?" : endpoint.address().to_string();
}

std::string peer_name(const tcp::socket& socket) {
  beast::error_code ec;
  const auto endpoint = socket.remote_endpoint(ec);
  if (ec) return "?";
  return endpoint.address().to_string() + ":" + std::to_string(endpoint.port());
}

// Runs `job` on the strand `executor`, from any thread, through the mailbox
// (server/io_mailbox.h): a thread that is not an I/O thread then never holds a
// lock an I/O thread waits for, and jobs reach the strand in the order they
// were handed in, whichever threads handed them.
template <class Executor, class Job>
void through_mailbox(ServerContext& context, const Executor& executor, Job job) {
  if (!context.mailbox) {
    net::post(executor, std::move(job));
    return;
  }
  context.mailbox->post(
      [executor, job = std::move(job)]() mutable { net::dispatch(executor, std::move(job)); });
}

class WebSocketSession;
// The session whose request this thread is serving (on that session's strand).
thread_local WebSocketSession* serving = nullptr;

class WebSocketSession final : public Client,
                               public Closable,
                               public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(tcp::socket&& socket, ConnectionSlot slot)
      : ws_(std::move(socket)),
        idle_timer_(ws_.get_executor()),
        slot_(std::move(slot)),
        context_(slot_.context()),
        limiter_(context_.options.max_messages_per_second),
        peer_(peer_name(beast::get_lowest_layer(ws_).socket())) {}

  ~WebSocketSession() override {
    context_.remove_session(this);
    log_line("connection " + peer_ + " closed" +
             (player_id.empty() ? "" : " (player " + player_id + ")"));
  }

  void run(HttpRequest request) {
    context_.add_session(this, weak_from_this());
    beast::get_lowest_layer(ws_).expires_never();  // the websocket has its own timeouts
    // Beast's handshake and close timeouts, but not its idle timeout: that one
    // re-arms a timer at every message read (a cancel, the aborted wait's
    // handler through the strand, a new wait: about a twentieth of the
    // server's CPU under load). watch_idle() does its work with one timer
    // firing twice per idle period.
    auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.idle_timeout = websocket::stream_base::none();
    ws_.set_option(timeouts);
    ws_.control_callback([this](websocket::frame_type, beast::string_view) { ++activity_; });
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& response) { response.set(http::field::server, "tabula"); }));
    // Beast's own limit is a backstop far above ours: ours is checked as the
    // message arrives, so the client gets a too_large error before the close.
    ws_.read_message_max(context_.options.max_frame_bytes * 16 + 4096);
    ws_.async_accept(request,
                     beast::bind_front_handler(&WebSocketSession::on_accept, shared_from_this()));
  }

  // The lobby answers most requests while serving them, on this session's own
  // strand: those frames are queued at once. Frames from elsewhere (another
  // player's move) are posted to the strand, and while any are on their way the
  // session's own frames are posted behind them, so a game's states never
  // overtake one another.
  void send(std::shared_ptr<const std::string> frame) override {
    if (serving == this && posted_frames_.load(std::memory_order_acquire) == 0) {
      queue(*frame);
      return;
    }
    // Every frame that does not go out at once takes the one road, the
    // mailbox, whichever thread sends it: from an I/O thread too, so that it
    // never overtakes a frame another thread has put in the mailbox before it.
    posted_frames_.fetch_add(1, std::memory_order_acq_rel);
    through_mailbox(context_, ws_.get_executor(),
                    [self = shared_from_this(), frame = std::move(frame)] {
                      self->posted_frames_.fetch_sub(1, std::memory_order_acq_rel);
                      self->queue(*frame);
                    });
  }

  void shutdown() override {
    net::post(ws_.get_executor(), [self = shared_from_this()] {
      self->close(websocket::close_code::service_restart, "service restart");
    });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return;
    log_line("connection " + peer_ + " opened");
    if (context_.stopping) {
      close(websocket::close_code::service_restart, "service restart");
      return;
    }
    watch_idle();
    read();
  }

  // A connection from which nothing has come (no message, no pong) for half
  // of the idle timeout is pinged, and closed when nothing comes for the
  // other half either: a silent spectator stays (browsers answer pings), a
  // peer that vanished without a FIN does not hold its slot for ever.
  void watch_idle() {
    idle_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(context_.options.idle_timeout / 2)));
    idle_timer_.async_wait([weak = weak_from_this()](beast::error_code ec) {
      auto self = weak.lock();
      if (ec || !self || self->closing_ || self->closed_) return;
      if (self->activity_ != self->activity_seen_ || self->deferred_) {  // or we are busy
        self->activity_seen_ = self->activity_;
        self->pinged_ = false;
      } else if (!self->pinged_) {
        self->pinged_ = true;
        self->ws_.async_ping({}, [](beast::error_code) {});
      } else {
        log_line("connection " + self->peer_ + ": silent for " +
                 number_text(self->context_.options.idle_timeout) + " s, closing");
        beast::error_code ignored;
        beast::get_lowest_layer(self->ws_).socket().close(ignored);  // the read ends, then gone()
        return;
      }
      self->watch_idle();
    });
  }

  void read() {
    // Never read more than one byte past the limit, so an oversized message
    // costs at most the limit in memory before the connection is closed.
    const std::size_t room = context_.options.max_frame_bytes + 1 - buffer_.size();
    ws_.async_read_some(buffer_, room,
                        beast::bind_front_handler(&WebSocketSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) {  // closed, timed out or reset: the session ends with its last handler
      closed_ = true;
      gone();
      return;
    }
    ++activity_;
    if (closing_) return;
    auto& stream = ws_.next_layer();
    stream.begin_turn();
    const bool read_on = take_message();
    stream.end_turn();  // the replies go out before the next read begins
    if (read_on && !deferred_) read();
  }

  // Handles what on_read brought; false once the connection is being closed.
  bool take_message() {
    if (buffer_.size() > context_.options.max_frame_bytes) {
      queue_error(protocol::ErrorCode::kTooLarge,
                  "frame over the size limit of " +
                      std::to_string(context_.options.max_frame_bytes) + " bytes");
      close(websocket::close_code::too_big, "frame too large");
      return false;
    }
    if (!ws_.is_message_done()) return true;
    // A flat_buffer is one piece: the message is read where it lies.
    const std::string_view text(static_cast<const char*>(buffer_.data().data()), buffer_.size());
    const bool binary = !ws_.got_text();
    switch (limiter_.check()) {
      case RateDecision::kServe:
        if (binary) {
          queue_error(protocol::ErrorCode::kBadMessage,
                      "binary frames are not part of protocol v1");
        } else {
          serve(text);
        }
        break;
      case RateDecision::kRefuse:
        queue_error(protocol::ErrorCode::kRateLimited,
                    "more than " + std::to_string(context_.options.max_messages_per_second) +
                        " messages per second; this one was dropped");
        break;
      case RateDecision::kClose:
        log_line("connection " + peer_ + ": flood, closing");
        close(websocket::close_code::policy_error, "rate limit exceeded");
        return false;
    }
    buffer_.consume(buffer_.size());
    return true;
  }

  // Parses a frame, hands the request to the lobby; replies come back via send().
  void serve(std::string_view text) {
    auto parsed = protocol::parse_request(text);
    if (auto* error = std::get_if<protocol::ErrorReply>(&parsed)) {
      queue(protocol::error(*error));
      return;
    }
    auto& request = std::get<protocol::Request>(parsed);
    // A server of several forwards a tournament request to the director's
    // instance as it came.
    if (context_.cluster && !std::holds_alternative<protocol::MoveRequest>(request.body)) {
      request.frame = text;
    }
    if (context_.work && context_.lobby->needs_worker(request)) {
      defer(std::move(request));
      return;
    }
    serving = this;
    context_.lobby->handle(shared_from_this(), request);
    serving = nullptr;
  }

  // A request that may wait (on the database, a model's loading, a search) is
  // served by the work pool. Until it has been, this connection reads nothing
  // more, so its requests are still answered in order; its replies reach the
  // strand as frames from elsewhere do, and the read resumes behind them.
  void defer(protocol::Request request) {
    auto shared = std::make_shared<protocol::Request>(std::move(request));
    deferred_ = true;
    const bool posted = context_.work->try_post([self = shared_from_this(), shared] {
      self->context_.lobby->handle(self, *shared);
      through_mailbox(self->context_, self->ws_.get_executor(), [self] { self->resume(); });
    });
    if (!posted) {
      deferred_ = false;
      queue(protocol::error(protocol::ErrorCode::kBusy,
                            "the server is busy with slow requests; try again shortly",
                            shared->id));
    }
  }

  void resume() {
    deferred_ = false;
    if (gone_wanted_) {
      gone();
      return;
    }
    if (closing_ || closed_) return;
    read();
  }

  void queue_error(protocol::ErrorCode code, const std::string& message) {
    queue(protocol::error(code, message, {}));
  }

  // Sends the close frame after every frame queued so far; nothing after it.
  void close(websocket::close_code code, const char* reason) {
    if (closing_ || closed_) return;
    closing_ = true;
    ws_.async_close(websocket::close_reason(code, reason),
                    [self = shared_from_this()](beast::error_code) {
                      self->closed_ = true;
                      self->gone();
                    });
  }

  // Tells the lobby once that this connection is over (a tournament bot's
  // grace period starts). On the strand, with no lobby lock held: never from
  // the destructor, which may run wherever the last reference is dropped.
  void gone() {
    if (gone_) return;
    if (deferred_) {  // the lobby is serving this connection's request: after it
      gone_wanted_ = true;
      return;
    }
    gone_ = true;
    context_.lobby->disconnected(shared_from_this());
  }

  // On the strand. The frame joins the stream's pending buffer (see
  // batching_stream.h), which goes out when this turn of the strand ends.
  void queue(std::string_view frame) {
    if (closing_ || closed_) return;
    if (ws_.next_layer().pending_bytes() > kMaxPendingBytes) {
      log_line("connection " + peer_ + ": not reading its frames, dropped");
      closed_ = true;
      // Posted: queue() may run inside the lobby, under a game's lock.
      net::post(ws_.get_executor(), [self = shared_from_this()] { self->gone(); });
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
      return;
    }
    ws_.next_layer().write_text(frame);
  }

  websocket::stream<BatchingStream<beast::tcp_stream>> ws_;
  net::steady_timer idle_timer_;
  std::uint64_t activity_ = 0, activity_seen_ = 0;  // messages and control frames read
  bool pinged_ = false;
  ConnectionSlot slot_;
  ServerContext& context_;
  RateLimiter limiter_;
  std::string peer_;
  beast::flat_buffer buffer_;
  std::atomic<int> posted_frames_{0};  // sent from other threads, not yet queued
  bool closing_ = false;               // a close frame is queued: serve nothing more
  bool closed_ = false;                // the stream is done: queue nothing more
  bool gone_ = false;                  // the lobby has been told the connection ended
  bool deferred_ = false;              // a request of this connection is with the work pool
  bool gone_wanted_ = false;           // the connection ended while it was
};

class HttpSession final : public Closable, public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ConnectionSlot slot)
      : stream_(std::move(socket)),
        slot_(std::move(slot)),
        context_(slot_.context()),
        address_(peer_address(stream_.socket())),
        held_(stream_.get_executor()) {}
  ~HttpSession() override { context_.remove_session(this); }

  void run() {
    context_.add_session(this, weak_from_this());
    net::dispatch(stream_.get_executor(),
                  beast::bind_front_handler(&HttpSession::read, shared_from_this()));
  }

  void shutdown() override {
    net::post(stream_.get_executor(), [self = shared_from_this()] {
      self->held_.cancel();
      beast::error_code ignored;
      self->stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
      self->stream_.close();
    });
  }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(kMaxHttpBody);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) {
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      return;
    }
    if (ec) return;
    HttpRequest request = parser_->release();
    if (slot_.over_limit()) {
      request.keep_alive(false);
      write(http_text(
          request, http::status::service_unavailable,
          "too many connections (limit " + std::to_string(context_.options.max_connections) + ")"));
      return;
    }
    if (websocket::is_upgrade(request)) {
      if (request.target() != "/ws") {
        request.keep_alive(false);
        write(http_text(request, http::status::not_found, "WebSocket endpoint is /ws"));
        return;
      }
      if (context_.stopping) {
        request.keep_alive(false);
        write(http_text(request, http::status::service_unavailable, "service restart"));
        return;
      }
      std::make_shared<WebSocketSession>(stream_.release_socket(), std::move(slot_))
          ->run(std::move(request));
      return;
    }
    // The answers that cost the server work count against the client's rate:
    // /api/ (every game visited, the database read, a trace computed). A file
    // from the cache costs what a refusal would, and a load balancer's
    // /healthz must never be refused.
    if (request.target().starts_with("/api/")) {
      const AddressLimiter::Decision limit = context_.http_limits.check(address_);
      if (limit.action != RateDecision::kServe) {
        refuse(std::move(request), limit);
        return;
      }
    }
    if (auto answer = answer_at_once(context_, request)) {
      write(std::move(*answer));
      return;
    }
    // Files, the database and traces are answered by the work pool, then
    // written here; this session reads nothing more meanwhile.
    auto shared = std::make_shared<HttpRequest>(std::move(request));
    const bool posted =
        context_.work && context_.work->try_post([self = shared_from_this(), shared] {
          auto answer = std::make_shared<http::message_generator>(
              answer_http(self->context_, std::move(*shared)));
          through_mailbox(self->context_, self->stream_.get_executor(),
                          [self, answer] { self->write(std::move(*answer)); });
        });
    if (!posted) {
      write(retry_later(*shared, http::status::service_unavailable, 1,
                        "the server is busy; retry later"));
    }
  }

  // 429 with Retry-After, held back for up to a second first: a client that
  // asks again at once, whatever Retry-After says, is then answered about once
  // a second per connection instead of as fast as it can send. A flood (as
  // many again refused within the burst) loses its connection after it.
  void refuse(HttpRequest request, const AddressLimiter::Decision& limit) {
    if (limit.action == RateDecision::kClose) request.keep_alive(false);
    auto answer = std::make_shared<http::message_generator>(
        retry_later(request, http::status::too_many_requests, limit.retry_after,
                    "more than " + number_text(context_.options.http_rate) +
                        " requests per second from " + address_ + "; retry later"));
    held_.expires_after(std::min<std::chrono::steady_clock::duration>(
        std::chrono::seconds(limit.retry_after), std::chrono::seconds(1)));
    held_.async_wait([self = shared_from_this(), answer](beast::error_code) {
      self->write(std::move(*answer));
    });
  }

  void write(http::message_generator message) {
    const bool keep_alive = message.keep_alive();
    beast::async_write(stream_, std::move(message),
                       [self = shared_from_this(), keep_alive](beast::error_code ec, std::size_t) {
                         if (ec) return;
                         if (!keep_alive || self->context_.stopping) {
                           beast::error_code ignored;
                           self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                           return;
                         }
                         self->read();
                       });
  }

  beast::tcp_stream stream_;
  ConnectionSlot slot_;
  ServerContext& context_;
  std::string address_;     // the client's, for its rate limit
  net::steady_timer held_;  // a refusal waiting to be written
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void start_session(tcp::socket socket, ConnectionSlot slot) {
  std::make_shared<HttpSession>(std::move(socket), std::move(slot))->run();
}

}  // namespace tabula::server
