#include <cstdio>
#include <thread>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/live/natnet_net.h"

namespace ft::cli {

namespace {
struct ReplayArgs {
  std::vector<std::string> takes;
  double rate = 0, duration = 0;
  bool loop = false, unicast = false;
  std::string version = "4.1", bind = "127.0.0.1", group = live::natnet::kMulticastGroup, app_name = "fingertrack replay";
  uint16_t command_port = live::natnet::kCommandPort, data_port = live::natnet::kDataPort;
};
}  // namespace

void add_replay(CLI::App& app, Runner& run) {
  auto a = std::make_shared<ReplayArgs>();
  auto* c = app.add_subcommand("replay", "Stream takes as Motive would (NatNet server): server info and model definitions on the command "
                                         "port, frames with the rigid bodies and the unlabelled markers by multicast (or unicast to "
                                         "connected clients). Several takes (one per hand) play side by side. Runs until the take ends "
                                         "(or forever with --loop) or Ctrl-C.");
  c->add_option("takes", a->takes, "takes to stream (C3D, Motive CSV, Qualisys TSV), e.g. a live5 take from 'fingertrack synth'")->required();
  c->add_option("--rate", a->rate, "frames per second (default: the take's rate)")->check(CLI::Range(1.0, 10000.0));
  c->add_flag("--loop", a->loop, "start again at the end");
  c->add_option("--natnet-version", a->version, "bitstream version: 2.x, 3.x or 4.x (4.2 and later with the rigid bodies' rotation offsets; clients may change it with 'Bitstream,X.Y')");
  c->add_option("--bind", a->bind, "address of the command socket and the multicast interface (127.0.0.1: this machine only)");
  c->add_option("--multicast-group", a->group, "multicast group of the frames");
  c->add_option("--command-port", a->command_port, "command port (Motive: 1510)");
  c->add_option("--data-port", a->data_port, "data port (Motive: 1511)");
  c->add_flag("--unicast", a->unicast, "send frames to each connected client instead of the multicast group (Motive's 'Unicast' setting)");
  c->add_option("--duration", a->duration, "stop after this many seconds");
  c->add_option("--app-name", a->app_name, "the name the server info gives (default 'fingertrack replay'; e.g. Motive, or hostile text to test a client)")
      ->check([](const std::string& n) { return n.size() < 256 ? std::string() : std::string("at most 255 bytes"); });
  c->callback([a, &run]() {
    run = [a]() {
      live::natnet::ServerConfig sc;
      sc.bind = a->bind;
      sc.multicast_group = a->group;
      sc.command_port = a->command_port;
      sc.data_port = a->data_port;
      sc.multicast = !a->unicast;
      sc.version = live::natnet::Version::parse(a->version);
      sc.rate = a->rate;
      sc.loop = a->loop;
      sc.app_name = a->app_name;
      std::vector<Take> takes;
      for (const auto& t : a->takes) takes.push_back(read_take_shown("replay", t));
      auto stream = std::make_shared<const live::natnet::TakeStream>(std::move(takes));
      live::natnet::ReplayServer server(sc, stream);
      server.start();
      const double rate = a->rate > 0 ? a->rate : stream->rate();
      std::printf("replay: %zu frames at %.0f Hz, %zu rigid bodies, NatNet %s; command port %s:%u; frames %s\n", stream->frames(), rate,
                  stream->model_def().rigid_bodies.size(), sc.version.str().c_str(), sc.bind.c_str(), unsigned(sc.command_port),
                  sc.multicast ? ("to multicast " + sc.multicast_group + ":" + std::to_string(sc.data_port) + " via " + sc.bind).c_str()
                               : "to each connected client (unicast)");
      std::fflush(stdout);
      const auto& stop = stop_on_signals();
      const auto t0 = std::chrono::steady_clock::now();
      while (!stop && !server.finished()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (a->duration > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= a->duration) break;
      }
      server.stop();
      const auto st = server.stats();
      std::printf("replay: sent %llu frames, answered %llu requests (%llu malformed), worst lateness %.2f ms\n",
                  static_cast<unsigned long long>(st.frames_sent), static_cast<unsigned long long>(st.requests),
                  static_cast<unsigned long long>(st.bad_requests), st.late_ms_max);
      return 0;
    };
  });
}

}  // namespace ft::cli
