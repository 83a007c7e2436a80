// HTTP and WebSocket server for the browser hand (Boost.Beast): static files of web/, a JSON
// status endpoint, and a WebSocket that pushes the latest frame to every viewer.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace ft::live {

// What it serves and to whom, as a service on a lab network should:
//   - files: only the built viewer (index.html and dist/*) under the root, after checking the
//     path character by character (no encodings, no '..', no dotfiles, no absolute forms) and
//     that it resolves inside the root (no symbolic link out); streamed from disk in 4 KiB
//     steps, so a download costs no memory and never holds up /status;
//   - Host: an IP literal, localhost, this machine's name or an allowed origin's host, so that
//     a page on another domain that rebinds its name to this address reads nothing;
//   - WebSocket: only from pages of this server (Origin equal to http://<Host>) or an allowed
//     origin; clients that send no Origin are not browsers and may connect; messages from
//     viewers up to 4 KiB; connections and viewers limited.
struct WebConfig {
  std::string bind = "127.0.0.1";
  uint16_t port = 8080;  ///< 0: any free port (see WebServer::port())
  std::string root;      ///< directory served at / (web/ of the source tree)
  std::string solved;    ///< JSON served at /solved (a solved take for the scrubber); empty: 404
  std::vector<std::string> allow_origins;  ///< further origins whose pages may connect, e.g. http://lab-pc:3000
  size_t max_connections = 64;             ///< HTTP and WebSocket together; more are closed at once
  size_t max_viewers = 16;                 ///< WebSocket viewers
  size_t max_message = 4096;               ///< bytes of one message from a viewer
};

/// Counters of the web server (for /status).
struct WebStats {
  uint64_t requests = 0, refused_connections = 0, refused_requests = 0, refused_origins = 0, oversized_messages = 0;
  size_t connections = 0, viewers = 0;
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
  WebStats stats() const;

  struct Impl;  ///< internal (named by the sessions in web.cpp)

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace ft::live
