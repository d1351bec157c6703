// A blocking WebSocket client of protocol v1 (Beast): connect, send JSON, read
// JSON, each step with a deadline. The terminal client (`tabula play --server`)
// and the server's end-to-end tests use it. Failures throw std::runtime_error
// with the reason, so a test that does not get the frame it expects fails
// saying why.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace tabula::server {

struct CloseInfo {
  int code = 0;
  std::string reason;
};

class WsClient {
 public:
  // Connects and upgrades to ws://127.0.0.1:port/ws; throws on failure (the
  // message includes the HTTP status of a refused upgrade).
  explicit WsClient(unsigned short port, double timeout_seconds = 10);
  // The same for ws://host:port/path (host: a name or an address).
  WsClient(const std::string& host, unsigned short port, const std::string& path,
           double timeout_seconds = 10);
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  void send(const nlohmann::json& message);
  void send_text(const std::string& text);
  // The next frame, parsed; throws on timeout or close.
  nlohmann::json receive();
  // The same; `waited` says whether it had to wait for the frame (false: the
  // frame had already arrived, e.g. while the caller was busy). A bot under a
  // clock uses it to tell how long a frame may have been waiting.
  nlohmann::json receive(bool& waited);
  // Reads frames until one has type `type` (others are skipped and counted).
  nlohmann::json receive_type(const std::string& type);
  // Sends `message` with an id and reads frames until the reply with that id.
  nlohmann::json request(nlohmann::json message);
  // The deadline of each later operation; 0 waits without one (for a human).
  void set_timeout(double seconds);
  // Shrinks the socket's receive buffer (SO_RCVBUF), to play a client that
  // reads slowly or not at all without the kernel absorbing megabytes.
  void set_receive_buffer(int bytes);
  // Reads until the server closes; returns its close frame.
  CloseInfo wait_close();
  void close();
  // Shuts the socket down from any thread: a receive() blocked in another
  // thread fails at once (a bot thread told to stop). Nothing else is safe to
  // call concurrently with the client's own thread.
  void abort();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int next_id_ = 1;
};

// GET `target` from 127.0.0.1:port with `headers`: status, content type,
// body and every header (names in lower case).
struct HttpReply {
  int status = 0;
  std::string content_type;
  std::string body;
  std::map<std::string, std::string> headers;
};
HttpReply http_get(unsigned short port, const std::string& target,
                   const std::vector<std::pair<std::string, std::string>>& headers = {});

}  // namespace tabula::server
