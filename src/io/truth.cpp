#include "fingertrack/io/truth.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/input.h"
#include "fingertrack/io/json_field.h"
#include "fingertrack/core/rigid.h"

namespace ft {

namespace {
std::string base_name(const std::string& p) {
  const auto slash = p.rfind('/');
  return slash == std::string::npos ? p : p.substr(slash + 1);
}
}  // namespace

std::string truth_json_path(const std::string& take_path) { return take_path + ".truth.json"; }
std::string truth_c3d_path(const std::string& take_path) { return take_path + ".truth.c3d"; }
bool has_truth(const std::string& take_path) { return std::filesystem::exists(truth_json_path(take_path)); }

std::string take_fingerprint(const std::string& take_path) {
  const uint64_t size = check_input_file(take_path, UINT64_MAX, "a take");
  std::ifstream in(take_path, std::ios::binary);
  if (!in) fail_file(take_path, "cannot open the take to fingerprint it");
  // FNV-1a over the size and 16 blocks of 64 KiB spread over the file: a different take (or a
  // rewritten one) gives another value, at the cost of reading 1 MiB of a file of any size.
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const char* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<uint8_t>(p[i])) * 1099511628211ull;
  };
  mix(reinterpret_cast<const char*>(&size), sizeof size);
  constexpr uint64_t kBlock = 64 << 10, kBlocks = 16;
  std::vector<char> buf(kBlock);
  const uint64_t last = size > kBlock ? size - kBlock : 0;
  for (uint64_t k = 0; k < kBlocks; ++k) {
    in.seekg(static_cast<std::streamoff>(last * k / (kBlocks - 1)));
    in.read(buf.data(), static_cast<std::streamsize>(std::min(kBlock, size)));
    mix(buf.data(), static_cast<size_t>(in.gcount()));
    in.clear();
  }
  char hex[32];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::to_string(size) + ":" + hex;
}

void write_truth(const std::string& take_path, const Truth& t) {
  nlohmann::json j;
  j["format"] = "fingertrack-truth 2";
  j["points_file"] = base_name(truth_c3d_path(take_path));
  // Bound to the take written just before: read_truth refuses it beside any other file.
  j["take"] = {{"file", base_name(take_path)}, {"fingerprint", take_fingerprint(take_path)}, {"frames", t.points.frames}};
  j["hand"] = nlohmann::json::parse(t.hand_json);
  j["options"] = nlohmann::json::parse(t.options_json);
  j["labels"] = t.labels;
  j["dof_names"] = t.dof_names;
  // Angles in milliradians, rounded: exact to 1e-3 rad and a third of the size.
  auto& rows = j["dof_mrad"] = nlohmann::json::array();
  for (const auto& r : t.dof) {
    std::vector<int> v;
    for (float x : r) v.push_back(static_cast<int>(std::lround(x * 1000)));
    rows.push_back(v);
  }
  const std::string jp = truth_json_path(take_path);
  std::ofstream out(jp);
  if (!out) fail_file(jp, "cannot create file");
  out << json_dump(j) << '\n';
  if (!out) fail_file(jp, "write failed");
  write_c3d(truth_c3d_path(take_path), t.points);
}

Truth read_truth(const std::string& take_path, bool with_dof, bool with_points) {
  const std::string jp = truth_json_path(take_path);
  if (!std::filesystem::exists(jp)) fail_file(jp, "no ground truth beside " + take_path);
  const nlohmann::json doc = with_dof ? read_json_file(jp, "a ground-truth file") : read_json_file(jp, "a ground-truth file", {"dof_mrad"});
  const JsonField j(jp, doc);
  if (const auto f = j["format"].string(); f != "fingertrack-truth 2")
    j["format"].fail("'" + f + "' is not 'fingertrack-truth 2' (ground truth written before it was bound to its take: run synth again)");
  const std::string want = j["take"]["fingerprint"].string(), have = take_fingerprint(take_path);
  if (want != have)
    fail_file(jp, "belongs to another take: it was written for '" + j["take"]["file"].string() + "' with fingerprint " + want + ", " +
                      take_path + " has " + have + " (the take was replaced or rewritten)");
  Truth t;
  try {
    t.hand_json = json_dump(j["hand"].json());
    t.options_json = json_dump(j["options"].json());
    t.labels = j["labels"].json().get<std::map<std::string, std::string>>();
    t.dof_names = j["dof_names"].json().get<std::vector<std::string>>();
    if (with_dof) {
      const JsonField rows = j["dof_mrad"];
      t.dof.resize(rows.size());
      for (size_t f = 0; f < t.dof.size(); ++f) {
        const JsonField r = rows[f];
        t.dof[f].resize(r.size());
        for (size_t d = 0; d < t.dof[f].size(); ++d) t.dof[f][d] = static_cast<float>(r[d].integer(-100000, 100000)) / 1000.0f;
      }
    }
  } catch (const nlohmann::json::exception& e) {
    fail_file(jp, std::string("malformed ground truth: ") + e.what());
  }
  if (with_points) {
    t.points = read_c3d(truth_c3d_path(take_path));
  } else {
    t.points = C3dReader(truth_c3d_path(take_path)).layout();  // names and frames, no positions
  }
  const auto frames = static_cast<size_t>(j["take"]["frames"].integer(0, INT64_MAX));
  if (t.points.frames != frames)
    fail_file(truth_c3d_path(take_path), "holds " + std::to_string(t.points.frames) + " frames, its " + base_name(jp) + " says " + std::to_string(frames));
  return t;
}

}  // namespace ft
