// Boost.Beast HTTP + WebSocket server on one io thread.
#include "fingertrack/live/web.h"

#include <utility>  // Boost 1.74 Asio uses std::exchange without including it (C++20)
#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace ft::live {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

std::string mime(const std::filesystem::path& p) {
  const auto e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json") return "application/json";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".map") return "application/json";
  return "application/octet-stream";
}

class WsSession;

}  // namespace

struct WebServer::Impl : std::enable_shared_from_this<WebServer::Impl> {
  WebConfig cfg;
  std::function<std::string()> status;
  std::string hello;
  asio::io_context io;
  tcp::acceptor acceptor{io};
  std::thread thread;
  mutable std::mutex mu;
  std::set<std::shared_ptr<WsSession>> sessions;
  uint16_t bound_port = 0;

  void accept();
};

namespace {

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket s, std::weak_ptr<WebServer::Impl> server) : ws_(std::move(s)), server_(std::move(server)) {}

  void run(http::request<http::string_body> req, std::string hello) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.async_accept(req, [self = shared_from_this(), hello = std::move(hello)](beast::error_code ec) {
      if (ec) return self->close();
      if (auto s = self->server_.lock()) {
        std::lock_guard lk(s->mu);
        s->sessions.insert(self);
      }
      self->send(std::make_shared<const std::string>(hello));
      self->read();
    });
  }
  // On the io thread.
  void send(std::shared_ptr<const std::string> msg) {
    if (writing_) {
      next_ = std::move(msg);  // keep only the newest
      return;
    }
    writing_ = true;
    current_ = std::move(msg);
    ws_.text(true);
    ws_.async_write(asio::buffer(*current_), [self = shared_from_this()](beast::error_code ec, size_t) {
      self->writing_ = false;
      if (ec) return self->close();
      if (self->next_) self->send(std::move(self->next_));
    });
  }

 private:
  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return self->close();
      self->in_.consume(self->in_.size());  // viewers have nothing to say yet
      self->read();
    });
  }
  void close() {
    if (auto s = server_.lock()) {
      std::lock_guard lk(s->mu);
      s->sessions.erase(shared_from_this());
    }
  }
  websocket::stream<beast::tcp_stream> ws_;
  std::weak_ptr<WebServer::Impl> server_;
  beast::flat_buffer in_;
  bool writing_ = false;
  std::shared_ptr<const std::string> current_, next_;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  // A weak reference: pending handlers live in the server's io_context, and a strong one from
  // them back to the server would be a cycle that is never freed.
  HttpSession(tcp::socket s, std::weak_ptr<WebServer::Impl> server) : stream_(std::move(s)), server_(std::move(server)) {}
  void run() { read(); }

 private:
  void read() {
    req_ = {};
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buf_, req_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return;
      self->handle();
    });
  }
  template <class Body>
  void reply(http::response<Body>&& res) {
    auto sp = std::make_shared<http::response<Body>>(std::move(res));
    sp->set(http::field::server, "fingertrack");
    sp->set(http::field::cache_control, "no-store");
    sp->keep_alive(req_.keep_alive());
    sp->prepare_payload();
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, size_t) {
      if (ec || !sp->keep_alive()) {
        beast::error_code e;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, e);
        return;
      }
      self->read();
    });
  }
  void text(http::status st, const std::string& body, const std::string& type) {
    http::response<http::string_body> res{st, req_.version()};
    res.set(http::field::content_type, type);
    res.body() = body;
    reply(std::move(res));
  }
  void handle() {
    const auto sp = server_.lock();
    if (!sp) return;
    auto& s = *sp;
    std::string target(req_.target());
    if (const auto q = target.find('?'); q != std::string::npos) target.resize(q);
    if (websocket::is_upgrade(req_)) {
      if (target != "/ws") return text(http::status::not_found, "WebSocket endpoint is /ws\n", "text/plain");
      std::make_shared<WsSession>(stream_.release_socket(), server_)->run(std::move(req_), s.hello);
      return;
    }
    if (req_.method() != http::verb::get && req_.method() != http::verb::head)
      return text(http::status::method_not_allowed, "only GET\n", "text/plain");
    if (target == "/status") return text(http::status::ok, s.status(), "application/json");
    if (target == "/hello") return text(http::status::ok, s.hello, "application/json");
    if (target == "/solved") {
      if (s.cfg.solved.empty()) return text(http::status::not_found, "no solved take (serve --solved FILE)\n", "text/plain");
      return text(http::status::ok, s.cfg.solved, "application/json");
    }
    if (target == "/") target = "/index.html";
    if (target.find("..") != std::string::npos) return text(http::status::bad_request, "bad path\n", "text/plain");
    const std::filesystem::path p = std::filesystem::path(s.cfg.root) / target.substr(1);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec)) return text(http::status::not_found, "not found: " + target + "\n", "text/plain");
    std::ifstream in(p, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    text(http::status::ok, body.str(), mime(p));
  }

  beast::tcp_stream stream_;
  std::weak_ptr<WebServer::Impl> server_;
  beast::flat_buffer buf_;
  http::request<http::string_body> req_;
};

}  // namespace

void WebServer::Impl::accept() {
  // `this`, not a shared_ptr: the handler lives in this->io and dies with it, never after.
  acceptor.async_accept([this](beast::error_code ec, tcp::socket sock) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;  // closed by stop()
    if (!ec) std::make_shared<HttpSession>(std::move(sock), weak_from_this())->run();
    accept();
  });
}

WebServer::WebServer(WebConfig cfg, std::function<std::string()> status, std::string hello) : impl_(std::make_shared<Impl>()) {
  impl_->cfg = std::move(cfg);
  impl_->status = std::move(status);
  impl_->hello = std::move(hello);
}
WebServer::~WebServer() { stop(); }

void WebServer::start() {
  auto& m = *impl_;
  beast::error_code ec;
  const auto addr = asio::ip::make_address(m.cfg.bind, ec);
  if (ec) throw std::invalid_argument("HTTP bind address '" + m.cfg.bind + "' is not an IP address");
  const tcp::endpoint ep(addr, m.cfg.port);
  m.acceptor.open(ep.protocol());
  m.acceptor.set_option(asio::socket_base::reuse_address(true));
  m.acceptor.bind(ep, ec);
  if (ec) throw std::runtime_error("cannot listen on http://" + m.cfg.bind + ":" + std::to_string(m.cfg.port) + ": " + ec.message());
  m.acceptor.listen();
  m.bound_port = m.acceptor.local_endpoint().port();
  m.accept();
  m.thread = std::thread([self = impl_] { self->io.run(); });
}

void WebServer::stop() {
  auto& m = *impl_;
  if (!m.thread.joinable()) return;
  asio::post(m.io, [&m] {
    beast::error_code ec;
    m.acceptor.close(ec);
    m.io.stop();
  });
  m.thread.join();
  std::lock_guard lk(m.mu);
  m.sessions.clear();
}

uint16_t WebServer::port() const { return impl_->bound_port; }

void WebServer::publish(std::string text) {
  auto msg = std::make_shared<const std::string>(std::move(text));
  // The raw pointer: a handler still queued at stop() dies with the io_context inside Impl.
  asio::post(impl_->io, [self = impl_.get(), msg] {
    std::vector<std::shared_ptr<WsSession>> s;
    {
      std::lock_guard lk(self->mu);
      s.assign(self->sessions.begin(), self->sessions.end());
    }
    for (auto& x : s) x->send(msg);
  });
}

size_t WebServer::viewers() const {
  std::lock_guard lk(impl_->mu);
  return impl_->sessions.size();
}

}  // namespace ft::live
