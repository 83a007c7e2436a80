#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "commands.h"
#include "progress.h"
#include "take_setup.h"
#include "fingertrack/runtime/fit_frame.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/live/service.h"

namespace ft::cli {

namespace {
struct ServeArgs {
  std::string natnet, model, osc, osc_frame = "motive", osc_points = "centres", http = "8080", bind = "127.0.0.1", hands = "right", bodies, local,
                      transport = "auto", group = live::natnet::kMulticastGroup, calibration, report, web, version = "4.1", solved;
  std::vector<std::string> replay, allow_origins;
  uint16_t command_port = live::natnet::kCommandPort, data_port = live::natnet::kDataPort;
  double scale = 0, duration = 0, rate = 0, warm_period = 100, wake_ahead = live::natnet::ClientConfig{}.wake_ahead_us;
  bool smooth = false, quiet = false, realtime = false, spin = false;
  double smooth_min_cutoff = TrackerConfig{}.oe_min_cutoff, smooth_beta = TrackerConfig{}.oe_beta;
  double label_lag_ms = 0, adapt_after = 0;
  std::string adapt_dir, adapt_args, kinematic_fit = "auto";
  int cpu = -1, osc_every = 1, labeller_orders = TrackerConfig{}.labeller_orders;
  size_t osc_max_bytes = 1472;
};
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string x; std::getline(in, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

// The binary that runs, to start `fingertrack adapt` with the same build.
std::string self_exe() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("fingertrack") : p.string();
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Runs args as a process of its own (stdin /dev/null, stdout and stderr to log_path, at nice 10
// so that the frame thread keeps its core); throws when it cannot start, fails or is cancelled.
void run_process(const std::vector<std::string>& args, const std::string& log_path, const std::function<bool()>& cancelled) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // serve's threads may block signals: the child starts with none blocked and the default handlers.
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigmask(&at, &none);
  posix_spawnattr_setsigdefault(&at, &defaults);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> argv;
  for (const auto& x : args) argv.push_back(const_cast<char*>(x.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0].c_str(), &fa, &at, argv.data(), ::environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  setpriority(PRIO_PROCESS, static_cast<id_t>(pid), 10);
  int status = 0;
  for (;;) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw std::runtime_error(std::string("waiting for adapt: ") + std::strerror(errno));
    if (cancelled()) {
      kill(pid, SIGTERM);
      waitpid(pid, &status, 0);
      throw std::runtime_error("cancelled: serve stops");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(std::string("adapt ") + (WIFEXITED(status) ? "exited with " + std::to_string(WEXITSTATUS(status)) : "was killed by signal " + std::to_string(WTERMSIG(status))) +
                             ": " + last_line(log_path) + " (all of it in " + log_path + ")");
}

// Words of an option string as a POSIX shell splits them, without expanding anything: blanks
// separate words, '...' keeps everything, "..." keeps everything but \" and \\, a backslash
// outside quotes keeps the next character ("--hand 'my hand.json'" is two words).
std::vector<std::string> split_words(const std::string& s, const std::string& option) {
  std::vector<std::string> out;
  std::string w;
  bool in_word = false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) out.push_back(std::move(w)), w.clear(), in_word = false;
      continue;
    }
    in_word = true;
    if (c == '\'') {
      const size_t e = s.find('\'', i + 1);
      if (e == std::string::npos) throw std::invalid_argument(option + ": the ' at character " + std::to_string(i + 1) + " is not closed");
      w.append(s, i + 1, e - i - 1);
      i = e;
    } else if (c == '"') {
      size_t j = i + 1;
      for (; j < s.size() && s[j] != '"'; ++j) {
        if (s[j] == '\\' && j + 1 < s.size() && (s[j + 1] == '"' || s[j + 1] == '\\')) ++j;
        w += s[j];
      }
      if (j >= s.size()) throw std::invalid_argument(option + ": the \" at character " + std::to_string(i + 1) + " is not closed");
      i = j;
    } else if (c == '\\') {
      if (i + 1 >= s.size()) throw std::invalid_argument(option + ": ends in a lone backslash");
      w += s[++i];
    } else {
      w += c;
    }
  }
  if (in_word) out.push_back(std::move(w));
  return out;
}

// A word as a shell would take it back (split_words' inverse): as is when plain, else in '...'.
std::string shell_quote(const std::string& w) {
  if (!w.empty() && w.find_first_of(" \t\n'\"\\$`") == std::string::npos) return w;
  std::string q = "'";
  for (const char ch : w) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}
// An adapted model's joints fitted onto its person's hand, frame by frame, as solve does.
class HandRefiner final : public live::JointRefiner {
 public:
  HandRefiner(const sim::HandParams& hand, const Pose& hand_T_body) : fit_(hand), body_T_hand_(hand_T_body.inverse()) {}
  void refine(const Pose& world_T_body, FrameOutput& out) noexcept override { fit_frame(fit_, world_T_body * body_T_hand_, out); }
  void reset() noexcept override { fit_.reset(); }

 private:
  sim::KinematicFit fit_;
  Pose body_T_hand_;
};
}  // namespace

void add_serve(CLI::App& app, Runner& run) {
  auto a = std::make_shared<ServeArgs>();
  auto* c = app.add_subcommand("serve", "Track live: NatNet frames in (Motive, or a take replayed in-process), one tracker per hand, "
                                        "OSC bundles and the browser hand out. Prints a status line every second; GET /status gives "
                                        "the same as JSON. Runs until Ctrl-C (or --duration).");
  auto* src = c->add_option("--natnet", a->natnet, "address of the NatNet server (Motive), e.g. 127.0.0.1");
  c->add_option("--replay", a->replay, "instead of --natnet: replay these takes in-process (looping) and track them")->excludes(src);
  c->add_option("--model", a->model, "model directory (default: models/default)");
  c->add_option("--osc", a->osc, "send OSC bundles to HOST:PORT (addresses in docs/osc.md)");
  c->add_option("--kinematic-fit", a->kinematic_fit, kKinematicFitHelp)->check(CLI::IsMember({"auto", "on", "off"}));
  c->add_option("--labeller-orders", a->labeller_orders, kLabellerOrdersHelp)->check(CLI::IsMember({1, 5}));
  c->add_option("--osc-points", a->osc_points, "what OSC and the browser get as joints: centres (joint centres where the model predicts them, else markers) or markers")
      ->check(CLI::IsMember({"centres", "markers"}));
  c->add_option("--osc-every", a->osc_every, "send OSC for every Nth frame only (e.g. 4: 60 Hz of a 240 Hz stream)")->check(CLI::PositiveNumber);
  c->add_option("--osc-max-bytes", a->osc_max_bytes,
                 "largest OSC datagram: 1472 (default) crosses a 1,500-byte MTU unfragmented; 4096 sends a hand per bundle, for a receiver on this machine (OscJack reads up to 4,096)")
      ->check(CLI::Range(size_t(700), size_t(65507)));
  c->add_option("--osc-frame", a->osc_frame, "coordinates in OSC: motive (right-handed, y up) or unity (x mirrored)")->check(CLI::IsMember({"motive", "unity"}));
  c->add_option("--http", a->http, "port of the browser hand and /status, 0 for any free port, or off");
  c->add_option("--bind", a->bind, "address the web server listens on (127.0.0.1: this machine only)");
  c->add_option("--allow-origin", a->allow_origins,
                "pages of this origin (http://HOST[:PORT]) may open the viewer's WebSocket too; by default only pages this server serves may")
      ->delimiter(',');
  c->add_option("--hands", a->hands, "hands to track, in rigid-body order: right, left or right,left");
  c->add_option("--rigid-bodies", a->bodies, "rigid body per hand (names or ids, comma-separated); default: the first, second, ... of the stream");
  c->add_option("--local", a->local, "local interface for the NatNet sockets and the multicast group (default: the address this machine reaches the NatNet server from; 127.0.0.1 for a server on this machine)");
  c->add_option("--transport", a->transport, "auto (as the server says), multicast or unicast")->check(CLI::IsMember({"auto", "multicast", "unicast"}));
  c->add_option("--multicast-group", a->group, "NatNet multicast group");
  c->add_option("--command-port", a->command_port, "NatNet command port");
  c->add_option("--data-port", a->data_port, "NatNet data port");
  c->add_option("--calibration", a->calibration, "calibration.json (default: MODEL/calibration.json if present)");
  c->add_option("--scale", a->scale, "hand scale (m); default: the calibration's, else estimated online");
  c->add_flag("--smooth", a->smooth, "One Euro filter on the predicted joints, relative to the hand (no lag behind the hand's motion)");
  c->add_option("--smooth-min-cutoff", a->smooth_min_cutoff, "with --smooth: the filter's cutoff at rest (Hz; lower: smoother, more lag)")->check(CLI::PositiveNumber);
  c->add_option("--smooth-beta", a->smooth_beta, "with --smooth: how fast the cutoff rises with the joints' speed (Hz per m/s; higher: less lag)")->check(CLI::NonNegativeNumber);
  c->add_option("--label-lag", a->label_lag_ms,
                "labels with a fixed lag (ms, at most 2000): each frame goes out that much later, labelled with what the frames after it said (solve --online --label-lag gives the same); 0: no lag")
      ->check(CLI::Range(0.0, 2000.0));
  c->add_option("--rate", a->rate, "with --replay: frames per second (default: the take's)");
  c->add_option("--natnet-version", a->version, "with --replay: the bitstream version");
  c->add_option("--duration", a->duration, "stop after this many seconds");
  c->add_option("--report", a->report, "write the final status JSON to this file");
  c->add_option("--web", a->web, "directory of the viewer (default: web/ of the source tree)");
  c->add_option("--solved", a->solved, "a solved take (from 'fingertrack solve', .c3d or .csv) for the viewer's scrubber; alone, serve only shows it");
  c->add_option("--cpu", a->cpu, "pin the thread that receives and tracks frames to this core");
  c->add_flag("--realtime", a->realtime, "run that thread SCHED_FIFO, so no other process preempts a frame (root or CAP_SYS_NICE)");
  c->add_flag("--spin", a->spin, "busy-poll the NatNet sockets: no wake-up per frame, the lowest latency; keeps one core at 100 %");
  c->add_option("--wake-ahead", a->wake_ahead,
                "without --spin: sleep until this many microseconds before the next frame is due, then poll with warm-ups until it comes (0: sleep until the datagram wakes serve)")
      ->check(CLI::Range(0.0, 100000.0));
  c->add_option("--warm-period", a->warm_period, "with --spin or --wake-ahead: every this many microseconds while polling between frames, run the networks on the last frame and send its bundle to a loopback socket of our own, to keep them in the caches (0: off)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--adapt-after", a->adapt_after,
                "record each hand's first S seconds (from its first frame with the rigid body), run 'fingertrack adapt' on them in the background "
                "and move the hand to the adapted model between two frames (docs/adapt.md); the recording and the model stay in --adapt-dir")
      ->check(CLI::Range(5.0, 600.0));
  c->add_option("--adapt-dir", a->adapt_dir, "with --adapt-after: a new directory for the recorded takes, the adapted models and adapt's logs (default: serve-adapt-DATE-TIME)");
  c->add_option("--adapt-args", a->adapt_args, "with --adapt-after: more options for 'fingertrack adapt', e.g. \"--budget-seconds 60\" (split as a shell would, quotes kept together; nothing expanded)");
  c->add_flag("--quiet", a->quiet, "no status line every second");
  c->callback([a, &run]() {
    run = [a]() {
      const std::string dir = a->model.empty() ? default_model_dir() : a->model;
      const auto bundle = read_bundle(dir);
      live::ServiceConfig cfg;
      cfg.natnet.server = a->natnet.empty() ? "127.0.0.1" : a->natnet;
      cfg.natnet.local = a->local;
      cfg.natnet.multicast_group = a->group;
      cfg.natnet.command_port = a->command_port;
      cfg.natnet.data_port = a->data_port;
      cfg.natnet.transport = live::natnet::parse_transport(a->transport);
      cfg.natnet.cpu = a->cpu;
      cfg.natnet.realtime = a->realtime;
      cfg.natnet.spin = a->spin;
      cfg.natnet.idle_period_us = a->warm_period;
      cfg.natnet.wake_ahead_us = a->wake_ahead;
      const auto sides = split(a->hands), bodies = split(a->bodies);
      if (sides.empty()) throw std::invalid_argument("--hands: name at least one hand (right or left)");
      if (!bodies.empty() && bodies.size() != sides.size())
        throw std::invalid_argument("--rigid-bodies names " + std::to_string(bodies.size()) + " bodies for " + std::to_string(sides.size()) + " hands");
      cfg.hands.clear();
      for (size_t k = 0; k < sides.size(); ++k) {
        const auto side = side_from_name(sides[k]);
        if (!side) throw std::invalid_argument("--hands: '" + sides[k] + "' is not a hand: expected right or left");
        cfg.hands.push_back({*side, bodies.empty() ? "" : bodies[k]});
      }
      // The calibration (given, else the model's): read once, for the trackers, the fit and adapt.
      const FoundCalibration found = find_calibration(dir, a->calibration);
      if (found.cal) {
        const std::string& calib = found.path;
        const CalibrationFile& cf = *found.cal;
        for (const auto& h : cfg.hands)
          if (cf.side && *cf.side != h.side)
            throw std::invalid_argument(calib + ": calibrated on a " + std::string(side_name(*cf.side)) + " hand, but serve tracks a " +
                                        std::string(side_name(h.side)) + " hand (--hands " + a->hands + ")");
        cfg.tracker.hand_T_body = cf.hand_T_body;
        cfg.tracker.scale = cf.scale;
      }
      // An adapted model: each hand's joints fitted onto the person's hand (hand.json).
      std::string fitted_note;
      for (auto& h : cfg.hands)
        if (const auto hand = sim::adapted_hand(dir, a->kinematic_fit, found.path, h.side)) {
          h.refiner = std::make_shared<HandRefiner>(*hand, cfg.tracker.hand_T_body);
          fitted_note = "serve: joints fitted frame by frame onto the hand of " + dir + "/hand.json (--kinematic-fit off: the networks' own)";
        }
      if (a->scale > 0) cfg.tracker.scale = a->scale;
      cfg.tracker.smoothing = a->smooth;
      cfg.tracker.oe_min_cutoff = a->smooth_min_cutoff;
      cfg.tracker.oe_beta = a->smooth_beta;
      cfg.tracker.labeller_orders = a->labeller_orders;
      cfg.label_lag_s = a->label_lag_ms / 1000;
      if (a->adapt_after > 0) {
        if (a->adapt_dir.empty()) {
          char stamp[32];
          const std::time_t now = std::time(nullptr);
          std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
          a->adapt_dir = std::string("serve-adapt-") + stamp;
        }
        // Nothing recorded before is overwritten; the directory is made when a take is recorded.
        if (std::filesystem::exists(a->adapt_dir) && !std::filesystem::is_empty(a->adapt_dir))
          throw std::invalid_argument("--adapt-dir " + a->adapt_dir + ": exists and is not empty; name a new directory (nothing in it is overwritten)");
        const std::string calibration = found.path;
        cfg.adapt.after_s = a->adapt_after;
        // The adapted model's hand (its hand.json, in the frame of its calibration.json) goes live with it.
        cfg.adapt.refiner = [mode = a->kinematic_fit](const std::string& mdir, Side side, const Pose& hand_T_body) -> std::shared_ptr<live::JointRefiner> {
          const auto hand = sim::adapted_hand(mdir, mode == "off" ? "off" : "auto", mdir + "/calibration.json", side);
          return hand ? std::make_shared<HandRefiner>(*hand, hand_T_body) : nullptr;
        };
        const std::vector<std::string> adapt_words = split_words(a->adapt_args, "--adapt-args");  // refused before serving
        // What serve itself gives adapt (the take, where the model goes, the side, the base model and
        // its calibration) cannot be given again: adapt would refuse it after the recording.
        for (const auto& w : adapt_words) {
          const std::string opt = w.substr(0, w.find('='));
          for (const char* own : {"-o", "--output", "--side", "--model", "--calibration", "--rigid-body", "--body"})
            if (opt == own)
              throw std::invalid_argument(std::string("--adapt-args: ") + own +
                                          " is serve's to give (the recording and its rigid body, --adapt-dir, the hand's side, --model, "
                                          "--calibration)");
        }
        cfg.adapt.run = [a, dir, calibration, adapt_words](const Take& take, Side side, size_t hand, const std::function<void(const std::string&)>& log,
                                              const std::function<bool()>& cancelled) {
          const std::string hd = a->adapt_dir + "/" + std::to_string(hand + 1) + "-" + std::string(side_name(side));
          std::filesystem::create_directories(hd);
          const std::string path = hd + "/take.csv";  // Motive CSV: the rigid body as its poses (C3D would need its markers)
          write_take(path, take);
          std::vector<std::string> args{self_exe(), "adapt", path, "-o", hd + "/model", "--side", std::string(side_name(side)), "--model", dir};
          if (!calibration.empty()) args.insert(args.end(), {"--calibration", calibration});
          for (auto& w : adapt_words) args.push_back(w);
          std::string cmd;
          for (size_t i = 1; i < args.size(); ++i) cmd += (i > 1 ? " " : "") + shell_quote(args[i]);
          log("adapt: recorded " + path + "; running fingertrack " + cmd + " (its output in " + hd + "/adapt.log)");
          run_process(args, hd + "/adapt.log", cancelled);
          return hd + "/model";
        };
      }
      cfg.osc = a->osc;
      cfg.osc_frame = live::parse_osc_frame(a->osc_frame);
      cfg.osc_every = a->osc_every;
      cfg.osc_max_bytes = a->osc_max_bytes;
      cfg.osc_points = a->osc_points == "markers" ? live::OscPoints::Markers : live::OscPoints::Centres;
      cfg.http_bind = a->bind;
      cfg.allow_origins = a->allow_origins;
      if (a->http == "off") cfg.http_port = -1;
      else {
        try {
          cfg.http_port = std::stoi(a->http);
        } catch (const std::exception&) {
          throw std::invalid_argument("--http '" + a->http + "': expected a port number or off");
        }
        if (cfg.http_port < 0 || cfg.http_port > 65535) throw std::invalid_argument("--http " + a->http + ": not a port");
      }
      // The viewer: --web, else an installed copy's, else the source tree's.
      const std::string inst = installed_data_dir();
      cfg.web_root = !a->web.empty() ? a->web : !inst.empty() && std::filesystem::exists(inst + "/web/dist/app.js") ? inst + "/web" : std::string(FT_SOURCE_DIR) + "/web";
      if (cfg.http_port >= 0 && !std::filesystem::exists(cfg.web_root + "/dist/app.js"))
        std::fprintf(stderr, "serve: the viewer is not built (%s/dist/app.js missing): run scripts/build-web; /status still works\n", cfg.web_root.c_str());

      if (!a->solved.empty()) {
        cfg.solved_json = live::solved_take_json(read_take_shown("serve", a->solved), std::filesystem::path(a->solved).filename().string());
        cfg.use_natnet = !a->natnet.empty() || !a->replay.empty();
      }
      std::unique_ptr<live::natnet::ReplayServer> replay;
      if (!a->replay.empty()) {
        live::natnet::ServerConfig sc;
        sc.bind = cfg.natnet.server;
        sc.multicast_group = a->group;
        sc.command_port = a->command_port;
        sc.data_port = a->data_port;
        sc.version = live::natnet::Version::parse(a->version);
        sc.rate = a->rate;
        sc.loop = true;
        sc.multicast = cfg.natnet.transport != live::natnet::Transport::Unicast;
        std::vector<Take> takes;
        for (const auto& t : a->replay) {
          takes.push_back(read_take_shown("serve", t));
          // Motive streams labelled markers as such, and the trackers take only the unlabelled ones.
          const auto& m = takes.back().markers;
          if (std::none_of(m.begin(), m.end(), [](const MarkerTrack& k) { return !k.labelled; }))
            throw std::invalid_argument(t + ": no unlabelled markers to track: replay a live5 take (synth --layout live5), or a take of unlabelled fingertips");
        }
        replay = std::make_unique<live::natnet::ReplayServer>(sc, std::make_shared<const live::natnet::TakeStream>(std::move(takes)));
        replay->start();
      }
      live::Service service(cfg, bundle);
      service.start();
      std::printf("serve: %s %s (model %s)%s%s\n", cfg.use_natnet ? "tracking" : "showing", cfg.use_natnet ? (a->hands + " from NatNet " + cfg.natnet.server).c_str() : a->solved.c_str(), dir.c_str(),
                  cfg.osc.empty() ? "" : (", OSC to " + cfg.osc).c_str(),
                  cfg.http_port >= 0 ? (", browser hand at http://" + cfg.http_bind + ":" + std::to_string(service.http_port()) + "/").c_str() : "");
      if (const auto ts = service.thread_setup(); !ts.empty()) std::printf("serve: NatNet thread %s\n", ts.c_str());
      if (!fitted_note.empty()) std::printf("%s\n", fitted_note.c_str());
      std::fflush(stdout);
      const auto& stop = stop_on_signals();
      const auto t0 = std::chrono::steady_clock::now();
      auto next_line = t0 + std::chrono::seconds(1);
      while (!stop) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        const auto now = std::chrono::steady_clock::now();
        if (now >= next_line) {
          const std::string line = service.status_line();
          if (!a->quiet) {
            std::printf("%s\n", line.c_str());
            std::fflush(stdout);
          }
          next_line += std::chrono::seconds(1);
        }
        if (a->duration > 0 && std::chrono::duration<double>(now - t0).count() >= a->duration) break;
      }
      const std::string final_status = service.status_json();
      service.stop();
      if (replay) replay->stop();
      if (!a->report.empty()) {
        std::ofstream(a->report) << final_status << "\n";
        std::printf("serve: wrote %s\n", a->report.c_str());
      }
      const auto st = service.status();
      std::printf("serve: %llu frames in, %llu out, %llu dropped; latency p50 %.0f us, p99 %.0f us, max %.0f us; rss %.1f MB\n",
                  static_cast<unsigned long long>(st.frames_in), static_cast<unsigned long long>(st.frames_out),
                  static_cast<unsigned long long>(st.dropped), st.p50_us, st.p99_us, st.max_us, st.rss_mb);
      return 0;
    };
  });
}

}  // namespace ft::cli
