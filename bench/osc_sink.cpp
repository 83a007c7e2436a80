// A real OSC receiver for the loopback benchmark (liblo's server), counting bundles and
// messages without printing them, so the receiver costs the machine little.
// Usage: osc_sink PORT SECONDS [--spin]
//   --spin: poll without sleeping, so that a sender on another core never has to wake this one
#include <lo/lo.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {
long bundles = 0, messages = 0;
int on_msg(const char*, const char*, lo_arg**, int, lo_message, void*) {
  ++messages;
  return 0;
}
int on_start(lo_timetag, void*) {
  ++bundles;
  return 0;
}
int on_end(void*) { return 0; }
}  // namespace

int main(int argc, char** argv) {
  const bool spin = argc == 4 && std::string(argv[3]) == "--spin";
  if (argc != 3 && !spin) {
    std::fprintf(stderr, "usage: osc_sink PORT SECONDS [--spin]\n");
    return 2;
  }
  lo_server s = lo_server_new(argv[1], nullptr);
  if (!s) {
    std::fprintf(stderr, "osc_sink: cannot listen on UDP port %s\n", argv[1]);
    return 1;
  }
  lo_server_add_method(s, nullptr, nullptr, on_msg, nullptr);
  lo_server_add_bundle_handlers(s, on_start, on_end, nullptr);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::atof(argv[2]));
  while (std::chrono::steady_clock::now() < end) lo_server_recv_noblock(s, spin ? 0 : 100);
  std::printf("osc_sink: received %ld bundles, %ld messages\n", bundles, messages);
  lo_server_free(s);
  return 0;
}
