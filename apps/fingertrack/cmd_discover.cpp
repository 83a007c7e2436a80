#include <cstdio>

#include "commands.h"
#include "fingertrack/live/natnet_net.h"

namespace ft::cli {

namespace {
struct DiscoverArgs {
  std::string broadcast = "255.255.255.255", local = "0.0.0.0";
  uint16_t command_port = live::natnet::kCommandPort;
  double wait = 2;
};
}  // namespace

void add_discover(CLI::App& app, Runner& run) {
  auto a = std::make_shared<DiscoverArgs>();
  auto* c = app.add_subcommand("discover", "Find NatNet servers (Motive, fingertrack replay) on the network: a NAT_DISCOVERY broadcast, as the "
                                           "SDK's clients send it; lists each server that answers with its application, NatNet version, "
                                           "transport and the serve command that connects to it.");
  c->add_option("--broadcast", a->broadcast, "where the discovery goes: 255.255.255.255 (this network), a subnet's broadcast address, or one host");
  c->add_option("--local", a->local, "the interface it goes out of (default: any)");
  c->add_option("--command-port", a->command_port, "the servers' command port");
  c->add_option("--wait", a->wait, "seconds to collect answers")->check(CLI::Range(0.1, 60.0));
  c->callback([a, &run]() {
    run = [a]() {
      live::natnet::DiscoverConfig cfg;
      cfg.broadcast = a->broadcast;
      cfg.local = a->local;
      cfg.command_port = a->command_port;
      cfg.wait_s = a->wait;
      const auto found = live::natnet::discover(cfg);
      if (found.empty()) {
        std::printf("no NatNet server answered a discovery sent to %s:%u within %.1f s (Motive answers when streaming is on; "
                    "a firewall, another subnet or a disabled broadcast also silence it: try --broadcast with the server's address)\n",
                    cfg.broadcast.c_str(), unsigned(cfg.command_port), cfg.wait_s);
        return 1;
      }
      for (const auto& d : found) {
        const auto& i = d.info;
        const std::string group = std::to_string(i.multicast_address[0]) + "." + std::to_string(i.multicast_address[1]) + "." +
                                  std::to_string(i.multicast_address[2]) + "." + std::to_string(i.multicast_address[3]);
        std::printf("%s:%u  %s %u.%u.%u  NatNet %s%s  %s, data port %u\n", d.address.c_str(), unsigned(d.command_port), i.app_name.c_str(),
                    unsigned(i.app_version[0]), unsigned(i.app_version[1]), unsigned(i.app_version[2]), i.natnet.str().c_str(),
                    i.natnet.supported() ? "" : " (not supported: 2.0 to 4.x)", i.multicast ? ("multicast " + group).c_str() : "unicast",
                    unsigned(i.data_port));
        std::printf("  fingertrack serve --natnet %s --command-port %u --data-port %u\n", d.address.c_str(), unsigned(d.command_port), unsigned(i.data_port));
      }
      return 0;
    };
  });
}

}  // namespace ft::cli
