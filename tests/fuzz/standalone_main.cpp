// A libFuzzer target without libFuzzer, for the g++ builds and the test suite: replays every
// input given (files, or directories of files: seeds and the inputs that once failed), then
// runs random mutations of them for a while. No coverage guidance (scripts/fuzz runs the real
// libFuzzer); what it adds is that every build, the sanitizer one included, runs each target.
//   fuzz_X_run [--seconds S] [--runs N] [--seed K] PATH...
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <exception>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

using Bytes = std::vector<uint8_t>;

Bytes read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Mutations in the spirit of libFuzzer's: bits, bytes, interesting integers, insertions,
// deletions, copies, splices with another input, and numbers in text swapped for edge cases.
void mutate(Bytes& d, const std::vector<Bytes>& pool, std::mt19937_64& rng) {
  auto pick = [&](size_t n) { return n ? static_cast<size_t>(rng() % n) : 0; };
  static const uint8_t bytes[] = {0, 1, 0x7f, 0x80, 0xff, '0', '9', '-', '.', 'e', ',', '\n', '\t', '"', '{', '}', '[', ']', ':', ' ', 0xc3, 0xed};
  static const int64_t ints[] = {0, -1, 1, 0x7f, 0x80, 0xff, 0x7fff, 0x8000, 0xffff, 0x7fffffff, INT64_C(0x80000000), INT64_C(0xffffffff), INT64_MAX};
  static const char* numbers[] = {"1e999", "-1", "0", "65535", "4294967296", "nan", "inf", "99999999999999999999", "-0", "1e-400", "1e308", "0x10", ""};
  const int ops = 1 + static_cast<int>(rng() % 4);
  for (int k = 0; k < ops; ++k) {
    switch (rng() % 9) {
      case 0:
        if (!d.empty()) d[pick(d.size())] ^= static_cast<uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        if (!d.empty()) d[pick(d.size())] = bytes[pick(sizeof bytes)];
        break;
      case 2: {
        const size_t w = size_t{1} << (rng() % 4);  // 1, 2, 4 or 8 bytes
        if (d.size() < w) break;
        const int64_t v = ints[pick(std::size(ints))] * (rng() % 2 ? 1 : -1);
        std::memcpy(&d[pick(d.size() - w + 1)], &v, w);
        break;
      }
      case 3: {
        const size_t at = pick(d.size() + 1), n = 1 + pick(16);
        Bytes ins(n);
        for (auto& b : ins) b = static_cast<uint8_t>(rng());
        d.insert(d.begin() + static_cast<long>(at), ins.begin(), ins.end());
        break;
      }
      case 4:
        if (!d.empty()) {
          const size_t at = pick(d.size()), n = 1 + pick(std::min<size_t>(64, d.size() - at));
          d.erase(d.begin() + static_cast<long>(at), d.begin() + static_cast<long>(at + n));
        }
        break;
      case 5:
        if (!d.empty() && d.size() < (1u << 20)) {
          const size_t at = pick(d.size()), n = 1 + pick(std::min<size_t>(256, d.size() - at));
          const Bytes part(d.begin() + static_cast<long>(at), d.begin() + static_cast<long>(at + n));
          d.insert(d.begin() + static_cast<long>(pick(d.size() + 1)), part.begin(), part.end());
        }
        break;
      case 6:
        if (!pool.empty()) {
          const Bytes& o = pool[pick(pool.size())];
          d.resize(pick(d.size() + 1));
          d.insert(d.end(), o.begin() + static_cast<long>(pick(o.size() + 1)), o.end());
        }
        break;
      case 7: {
        // A run of digits in text replaced by an edge case.
        if (d.empty()) break;
        size_t at = pick(d.size());
        while (at < d.size() && !(d[at] >= '0' && d[at] <= '9')) ++at;
        size_t end = at;
        while (end < d.size() && ((d[end] >= '0' && d[end] <= '9') || d[end] == '.' || d[end] == 'e' || d[end] == '-')) ++end;
        if (at >= d.size()) break;
        const char* n = numbers[pick(std::size(numbers))];
        d.erase(d.begin() + static_cast<long>(at), d.begin() + static_cast<long>(end));
        d.insert(d.begin() + static_cast<long>(at), n, n + std::strlen(n));
        break;
      }
      case 8:
        d.resize(pick(d.size() + 1));
        break;
    }
  }
}

// The input being run, written out when it ends the process (a crash, a sanitizer report, an
// uncaught exception), so that the finding can be replayed: fuzz_X_run crash-X.bin.
const Bytes* current = nullptr;
char crash_path[256] = "crash.bin";
void save_current() {
  if (!current) return;
  const int fd = ::open(crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  if (::write(fd, current->data(), current->size()) >= 0) {
    const char msg[] = "\nfuzz: the input that failed is saved in ";
    (void)::write(2, msg, sizeof msg - 1);
    (void)::write(2, crash_path, std::strlen(crash_path));
    (void)::write(2, "\n", 1);
  }
  ::close(fd);
}
void on_signal(int sig) {
  save_current();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

// AddressSanitizer calls this before it ends the process with a report.
extern "C" void __sanitizer_set_death_callback(void (*)(void)) __attribute__((weak));

int main(int argc, char** argv) {
  double seconds = 5;
  uint64_t runs = 0, seed = 1;
  std::vector<Bytes> pool;
  size_t files = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) seconds = std::stod(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::stoull(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = std::stoull(argv[++i]);
    else if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a))
        if (e.is_regular_file()) pool.push_back(read_file(e.path())), ++files;
    } else if (std::filesystem::is_regular_file(a)) {
      pool.push_back(read_file(a)), ++files;
    } else {
      std::fprintf(stderr, "%s: '%s' is neither an option, a file nor a directory (missing inputs are skipped)\n", argv[0], a.c_str());
    }
  }
  const char* name = std::strrchr(argv[0], '/') ? std::strrchr(argv[0], '/') + 1 : argv[0];
  std::snprintf(crash_path, sizeof crash_path, "crash-%s.bin", name);
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP}) std::signal(sig, on_signal);
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(save_current);
  for (const auto& in : pool) {
    current = &in;
    LLVMFuzzerTestOneInput(in.data(), in.size());
  }
  if (pool.empty()) pool.push_back({});
  std::mt19937_64 rng(seed);
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t n = 0;
  Bytes d;
  while (runs ? n < runs : std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    d = pool[rng() % pool.size()];
    mutate(d, pool, rng);
    current = &d;
    LLVMFuzzerTestOneInput(d.data(), d.size());
    ++n;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu inputs replayed, %llu mutated inputs in %.1f s (%.0f/s), none crashed\n", name, files, static_cast<unsigned long long>(n), s, n / s);
  return 0;
}
