// A blocking WebSocket client for the server's end-to-end tests (Beast): connect
// to a loopback port, send JSON, read JSON with a timeout. Failures throw, so a
// test that does not get the frame it expects fails with the reason.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace tabula::server::testing {

struct CloseInfo {
  int code = 0;
  std::string reason;
};

class TestClient {
 public:
  // Connects and upgrades to ws://127.0.0.1:port/ws; throws on failure (the
  // message includes the HTTP status of a refused upgrade).
  explicit TestClient(unsigned short port, double timeout_seconds = 10);
  ~TestClient();
  TestClient(const TestClient&) = delete;
  TestClient& operator=(const TestClient&) = delete;

  void send(const nlohmann::json& message);
  void send_text(const std::string& text);
  // The next frame, parsed; throws on timeout or close.
  nlohmann::json receive();
  // Reads frames until one has type `type` (others are skipped and counted).
  nlohmann::json receive_type(const std::string& type);
  // Sends `message` with an id and reads frames until the reply with that id.
  nlohmann::json request(nlohmann::json message);
  // Shrinks the socket's receive buffer (SO_RCVBUF), to play a client that
  // reads slowly or not at all without the kernel absorbing megabytes.
  void set_receive_buffer(int bytes);
  // Reads until the server closes; returns its close frame.
  CloseInfo wait_close();
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int next_id_ = 1;
};

// GET `target` from 127.0.0.1:port: status, content type and body.
struct HttpReply {
  int status = 0;
  std::string content_type;
  std::string body;
};
HttpReply http_get(unsigned short port, const std::string& target);

}  // namespace tabula::server::testing
