// Boost.Beast HTTP + WebSocket server on one io thread. What it refuses, and why, is listed
// in web.h; every request is answered on this thread without blocking it (files are streamed).
#include "fingertrack/live/web.h"

#include <utility>  // Boost 1.74 Asio uses std::exchange without including it (C++20)
#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <type_traits>
#include <unistd.h>

namespace ft::live {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace fs = std::filesystem;
using tcp = asio::ip::tcp;

namespace {

std::string mime(const fs::path& p) {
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

std::string lower(std::string_view s) {
  std::string o(s);
  for (auto& c : o) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

// The host of a Host header or of an origin's authority: "[::1]:8080" -> "::1", "a:80" -> "a".
std::string host_part(std::string_view h) {
  if (!h.empty() && h.front() == '[') {
    const auto e = h.find(']');
    return e == std::string_view::npos ? std::string() : std::string(h.substr(1, e - 1));
  }
  const auto c = h.rfind(':');
  return lower(c == std::string_view::npos ? h : h.substr(0, c));
}

bool is_ip_literal(const std::string& host) {
  boost::system::error_code ec;
  asio::ip::make_address(host, ec);
  return !ec;
}

// "http://Host:Port/" -> "http://host:port": origins compare without case and trailing slash.
std::string normal_origin(std::string_view o) {
  std::string s = lower(o);
  while (!s.empty() && s.back() == '/') s.pop_back();
  return s;
}

std::string machine_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "";
  return lower(buf);
}

// Counters shared by the server and its sessions, which may outlive it by a few handlers.
struct Counters {
  std::atomic<uint64_t> requests{0}, refused_connections{0}, refused_requests{0}, refused_origins{0}, oversized{0};
  std::atomic<size_t> connections{0};
};

// One accepted connection, counted for as long as a session holds it.
struct Slot {
  std::shared_ptr<Counters> c;
  explicit Slot(std::shared_ptr<Counters> k) : c(std::move(k)) { ++c->connections; }
  ~Slot() { --c->connections; }
  Slot(const Slot&) = delete;
  Slot& operator=(const Slot&) = delete;
};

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
  std::shared_ptr<Counters> counters = std::make_shared<Counters>();
  fs::path root;  // canonical; empty when the directory does not exist
  std::vector<std::string> origins, origin_hosts;
  std::string machine = machine_name();

  void accept();

  bool host_allowed(std::string_view header) const {
    if (header.empty()) return true;  // HTTP/1.0 without Host: not a browser, so no rebinding
    const std::string host = host_part(header);
    if (host.empty()) return false;
    if (is_ip_literal(host)) return true;  // the browser's origin is this address itself
    if (host == "localhost" || host.ends_with(".localhost")) return true;
    if (!machine.empty() && (host == machine || host.starts_with(machine + "."))) return true;
    for (const auto& h : origin_hosts)
      if (host == h) return true;
    return false;
  }

  bool origin_allowed(std::string_view origin, std::string_view host) const {
    if (origin.empty()) return true;  // browsers always send Origin with a WebSocket handshake
    const std::string o = normal_origin(origin);
    for (const auto& a : origins)
      if (o == a) return true;
    return !host.empty() && o == "http://" + lower(host);
  }

  // The file for a request path, or the status and reason to refuse it. Only "/",
  // "/index.html" and "/dist/<name>", made of [A-Za-z0-9._-] with no segment starting with a
  // dot, resolved inside the root.
  std::optional<fs::path> resolve(std::string_view target, http::status& st, std::string& why) const {
    if (target.empty() || target.front() != '/') {
      st = http::status::bad_request, why = "expected a path starting with '/'";
      return std::nullopt;
    }
    std::string rel(target == "/" ? "index.html" : target.substr(1));
    for (const char c : rel)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '/')) {
        st = http::status::bad_request, why = "the path may only hold letters, digits and . _ - /";
        return std::nullopt;
      }
    std::vector<std::string> seg;
    for (size_t a = 0;;) {
      const size_t b = rel.find('/', a);
      seg.push_back(rel.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) break;
      a = b + 1;
    }
    for (const auto& s : seg)
      if (s.empty() || s.front() == '.') {
        st = http::status::bad_request, why = "empty, '.' and '..' path segments and dotfiles are refused";
        return std::nullopt;
      }
    const bool viewer = (seg.size() == 1 && seg[0] == "index.html") || (seg.size() == 2 && seg[0] == "dist");
    st = http::status::not_found;
    if (!viewer || root.empty()) {
      why = "not part of the viewer";
      return std::nullopt;
    }
    std::error_code ec;
    const fs::path p = fs::canonical(root / rel, ec);
    if (ec || !fs::is_regular_file(p, ec)) {
      why = "no such file";
      return std::nullopt;
    }
    // A symbolic link inside the root that points out of it.
    auto r = root.begin(), q = p.begin();
    for (; r != root.end(); ++r, ++q)
      if (q == p.end() || *q != *r) {
        why = "outside the viewer's directory";
        return std::nullopt;
      }
    return p;
  }
};

namespace {

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket s, std::weak_ptr<WebServer::Impl> server, std::shared_ptr<Slot> slot, std::shared_ptr<Counters> counters,
            size_t max_message)
      : ws_(std::move(s)), server_(std::move(server)), slot_(std::move(slot)), counters_(std::move(counters)) {
    ws_.read_message_max(max_message);  // checked on each frame header, before its payload is read
  }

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
      if (ec) {
        // Beast has sent the close frame (1009) itself.
        if (ec == websocket::error::message_too_big) ++self->counters_->oversized;
        return self->close();
      }
      self->in_.consume(self->in_.size());  // viewers have nothing to say yet
      self->in_.shrink_to_fit();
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
  std::shared_ptr<Slot> slot_;
  std::shared_ptr<Counters> counters_;
  beast::flat_buffer in_;
  bool writing_ = false;
  std::shared_ptr<const std::string> current_, next_;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  // A weak reference: pending handlers live in the server's io_context, and a strong one from
  // them back to the server would be a cycle that is never freed.
  HttpSession(tcp::socket s, std::weak_ptr<WebServer::Impl> server, std::shared_ptr<Slot> slot)
      : stream_(std::move(s)), server_(std::move(server)), slot_(std::move(slot)) {}
  void run() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(16 * 1024);
    parser_->body_limit(4096);  // GET and HEAD only: nobody needs to send us a body
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buf_, *parser_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec == http::error::body_limit) return self->refuse(http::status::payload_too_large, "request bodies are not accepted\n");
      if (ec == http::error::header_limit) return self->refuse(http::status::request_header_fields_too_large, "headers over 16 KiB\n");
      if (ec) return;
      self->handle();
    });
  }
  // An answer after which the connection closes.
  void refuse(http::status st, const std::string& why) {
    http::response<http::string_body> res{st, 11};
    res.set(http::field::content_type, "text/plain");
    res.body() = why;
    res.keep_alive(false);
    send(std::move(res));
  }
  template <class Body>
  void reply(http::response<Body>&& res) {
    res.keep_alive(parser_->get().keep_alive());
    send(std::move(res));
  }
  template <class Body>
  void send(http::response<Body>&& res) {
    auto sp = std::make_shared<http::response<Body>>(std::move(res));
    sp->set(http::field::server, "fingertrack");
    sp->set(http::field::cache_control, "no-store");
    sp->set("X-Content-Type-Options", "nosniff");
    if constexpr (!std::is_same_v<Body, http::empty_body>) sp->prepare_payload();  // HEAD keeps the file's length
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
    http::response<http::string_body> res{st, parser_->get().version()};
    res.set(http::field::content_type, type);
    res.body() = body;
    reply(std::move(res));
  }
  void handle() {
    const auto sp = server_.lock();
    if (!sp) return;
    ++sp->counters->requests;
    try {
      route(*sp);
    } catch (const std::exception& e) {
      text(http::status::internal_server_error, std::string("internal error: ") + e.what() + "\n", "text/plain");
    }
  }
  void route(WebServer::Impl& s) {
    auto& req = parser_->get();
    const auto hv = req[http::field::host];
    const std::string_view host(hv.data(), hv.size());
    if (!s.host_allowed(host)) {
      ++s.counters->refused_requests;
      return text(http::status::misdirected_request,
                  "Host '" + std::string(host) + "' is not this server: open it by its address (e.g. http://127.0.0.1:" +
                      std::to_string(s.bound_port) + "/) or start serve with --allow-origin http://" + std::string(host) + "\n",
                  "text/plain");
    }
    std::string target(req.target());
    if (const auto q = target.find_first_of("?#"); q != std::string::npos) target.resize(q);
    if (websocket::is_upgrade(req)) {
      if (target != "/ws") return text(http::status::not_found, "WebSocket endpoint is /ws\n", "text/plain");
      const auto ov = req[http::field::origin];
      const std::string_view origin(ov.data(), ov.size());
      if (!s.origin_allowed(origin, host)) {
        ++s.counters->refused_origins;
        return text(http::status::forbidden,
                    "WebSocket from origin '" + std::string(origin) + "' refused: open the viewer from this server, or start serve with --allow-origin " +
                        std::string(origin) + "\n",
                    "text/plain");
      }
      size_t viewers;
      {
        std::lock_guard lk(s.mu);
        viewers = s.sessions.size();
      }
      if (viewers >= s.cfg.max_viewers)
        return text(http::status::service_unavailable, "too many viewers (" + std::to_string(s.cfg.max_viewers) + ")\n", "text/plain");
      std::make_shared<WsSession>(stream_.release_socket(), server_, slot_, s.counters, s.cfg.max_message)->run(parser_->release(), s.hello);
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return text(http::status::method_not_allowed, "only GET and HEAD\n", "text/plain");
    if (target == "/status") return text(http::status::ok, s.status(), "application/json");
    if (target == "/hello") return text(http::status::ok, s.hello, "application/json");
    if (target == "/solved") {
      if (s.cfg.solved.empty()) return text(http::status::not_found, "no solved take (serve --solved FILE)\n", "text/plain");
      return text(http::status::ok, s.cfg.solved, "application/json");
    }
    http::status st;
    std::string why;
    const auto path = s.resolve(target, st, why);
    if (!path) {
      if (st == http::status::bad_request) ++s.counters->refused_requests;
      return text(st, (st == http::status::bad_request ? "bad path: " : "not found: ") + why + "\n", "text/plain");
    }
    http::file_body::value_type body;
    beast::error_code ec;
    body.open(path->c_str(), beast::file_mode::scan, ec);
    if (ec) return text(http::status::not_found, "not found: cannot open\n", "text/plain");
    if (req.method() == http::verb::head) {
      http::response<http::empty_body> res{http::status::ok, req.version()};
      res.set(http::field::content_type, mime(*path));
      res.content_length(body.size());
      return reply(std::move(res));
    }
    // Streamed: Beast reads the file in 4 KiB steps as the socket takes them.
    http::response<http::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)), std::make_tuple(http::status::ok, req.version())};
    res.set(http::field::content_type, mime(*path));
    reply(std::move(res));
  }

  beast::tcp_stream stream_;
  std::weak_ptr<WebServer::Impl> server_;
  std::shared_ptr<Slot> slot_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void WebServer::Impl::accept() {
  // `this`, not a shared_ptr: the handler lives in this->io and dies with it, never after.
  acceptor.async_accept([this](beast::error_code ec, tcp::socket sock) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;  // closed by stop()
    if (!ec) {
      if (counters->connections.load() >= cfg.max_connections) {
        ++counters->refused_connections;
        beast::error_code e;
        sock.close(e);
      } else {
        std::make_shared<HttpSession>(std::move(sock), weak_from_this(), std::make_shared<Slot>(counters))->run();
      }
    }
    accept();
  });
}

WebServer::WebServer(WebConfig cfg, std::function<std::string()> status, std::string hello) : impl_(std::make_shared<Impl>()) {
  impl_->cfg = std::move(cfg);
  impl_->status = std::move(status);
  impl_->hello = std::move(hello);
  for (const auto& o : impl_->cfg.allow_origins) {
    const std::string n = normal_origin(o);
    const size_t scheme = n.starts_with("http://") ? 7 : n.starts_with("https://") ? 8 : 0;
    if (!scheme || n.size() == scheme || n.find('/', scheme) != std::string::npos)
      throw std::invalid_argument("allowed origin '" + o + "': expected http://HOST[:PORT] or https://HOST[:PORT]");
    impl_->origins.push_back(n);
    impl_->origin_hosts.push_back(host_part(std::string_view(n).substr(scheme)));
  }
}
WebServer::~WebServer() { stop(); }

void WebServer::start() {
  auto& m = *impl_;
  beast::error_code ec;
  const auto addr = asio::ip::make_address(m.cfg.bind, ec);
  if (ec) throw std::invalid_argument("HTTP bind address '" + m.cfg.bind + "' is not an IP address");
  std::error_code fec;
  if (!m.cfg.root.empty()) m.root = fs::canonical(m.cfg.root, fec);
  if (fec) m.root.clear();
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

WebStats WebServer::stats() const {
  const auto& c = *impl_->counters;
  WebStats s;
  s.requests = c.requests;
  s.refused_connections = c.refused_connections;
  s.refused_requests = c.refused_requests;
  s.refused_origins = c.refused_origins;
  s.oversized_messages = c.oversized;
  s.connections = c.connections;
  s.viewers = viewers();
  return s;
}

}  // namespace ft::live
