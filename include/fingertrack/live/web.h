// HTTP and WebSocket server for the browser hand (Boost.Beast): static files of web/, a JSON
// status endpoint, and a WebSocket that pushes the latest frame to every viewer.
#pragma once
#include <functional>
#include <memory>
#include <string>

namespace ft::live {

struct WebConfig {
  std::string bind = "127.0.0.1";
  uint16_t port = 8080;  ///< 0: any free port (see WebServer::port())
  std::string root;      ///< directory served at / (web/ of the source tree)
  std::string solved;    ///< JSON served at /solved (a solved take for the scrubber); empty: 404
};

class WebServer {
 public:
  /// status() is called on the server's thread for GET /status; hello is the first
  /// WebSocket message of every viewer (topology, hands).
  WebServer(WebConfig cfg, std::function<std::string()> status, std::string hello);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;
  /// Binds (throws with the address when that fails) and starts serving.
  void start();
  void stop();
  uint16_t port() const;
  /// Sends text to every WebSocket viewer; a viewer still busy with the previous message
  /// gets only the newest one (slow browsers never hold up the tracker).
  void publish(std::string text);
  size_t viewers() const;

  struct Impl;  ///< internal (named by the sessions in web.cpp)

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace ft::live
