#include "fingertrack/io/bundle.h"

#if defined(_WIN32)
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/io/json_field.h"

#ifndef FT_SOURCE_DIR
#define FT_SOURCE_DIR "."
#endif

namespace ft {

namespace {
nlohmann::json net_to_json(const MlpWeights& w) {
  nlohmann::json j;
  j["activation"] = activation_name(w.hidden);
  for (const auto& l : w.layers) {
    nlohmann::json lj;
    lj["out"] = l.w.rows();
    lj["in"] = l.w.cols();
    std::vector<float> wv(static_cast<size_t>(l.w.size()));
    // Row-major (out x in), as torch and ONNX store it.
    for (long r = 0; r < l.w.rows(); ++r)
      for (long c = 0; c < l.w.cols(); ++c) wv[static_cast<size_t>(r * l.w.cols() + c)] = l.w(r, c);
    lj["w"] = wv;
    lj["b"] = std::vector<float>(l.b.data(), l.b.data() + l.b.size());
    j["layers"].push_back(lj);
  }
  return j;
}

// Weights far beyond what training produces mean a corrupt file: a network whose products
// overflow float gives infinite outputs and NaN confidences on every frame.
constexpr double kMaxWeight = 1e6;

MlpWeights net_from_json(const JsonField& j) {
  MlpWeights w;
  try {
    w.hidden = parse_activation(j["activation"].string());
  } catch (const std::invalid_argument& e) {
    j["activation"].fail(e.what());
  }
  const JsonField layers = j["layers"];
  long prev = -1;
  for (size_t i = 0; i < layers.size(); ++i) {
    const JsonField lj = layers[i];
    const long out = lj["out"].integer(1, 4096), in = lj["in"].integer(1, 4096);
    if (prev >= 0 && in != prev) lj["in"].fail(std::to_string(in) + " inputs, but the layer before has " + std::to_string(prev) + " outputs");
    const auto wv = lj["w"].floats(static_cast<size_t>(out * in), kMaxWeight);
    const auto bv = lj["b"].floats(static_cast<size_t>(out), kMaxWeight);
    DenseLayer d;
    d.w.resize(out, in);
    // Row-major (out x in), as torch and ONNX store it.
    for (long r = 0; r < out; ++r)
      for (long c = 0; c < in; ++c) d.w(r, c) = wv[static_cast<size_t>(r * in + c)];
    d.b = Eigen::Map<const Eigen::VectorXf>(bv.data(), out);
    w.layers.push_back(std::move(d));
    prev = out;
  }
  if (w.layers.empty()) layers.fail("the network has no layers");
  return w;
}
}  // namespace

void write_bundle(const std::string& dir, const ModelBundle& b) {
  std::filesystem::create_directories(dir);
  nlohmann::json j;
  j["format"] = "fingertrack-model 1";
  j["features"] = b.features;
  j["default_scale_m"] = b.default_scale;
  j["layouts"] = {{"input", "live5"}, {"training", "train20"}};
  j["hand_frame"] = "canonical (SPEC 4); left hands mirrored z -> -z into a right hand";
  j["labeller"] = net_to_json(b.labeller);
  j["labeller"]["kind"] = labeller_kind_name(b.labeller_kind);
  j["pose"] = net_to_json(b.pose);
  if (b.has_centres()) j["centres"] = net_to_json(b.centres);
  j["info"] = nlohmann::json::parse(b.info_json);  // written by us: valid JSON
  const std::string path = dir + "/model.json";
  std::ofstream out(path);
  if (!out) fail_file(path, "cannot create file");
  out << json_dump(j, 1) << '\n';
  if (!out) fail_file(path, "write failed");
}

ModelBundle read_bundle(const std::string& dir) {
  const std::string path = dir + "/model.json";
  if (!std::filesystem::exists(path)) fail_file(path, "no model bundle here (expected model.json written by 'fingertrack train')");
  const nlohmann::json doc = read_json_file(path, "a model bundle");
  const JsonField j(path, doc);
  ModelBundle b;
  const std::string format = j["format"].string();
  if (format != "fingertrack-model 1") j["format"].fail("unknown bundle format '" + format + "' (this build reads 'fingertrack-model 1')");
  b.features = j["features"].one_of({"spherical"});
  b.default_scale = j["default_scale_m"].number(0.03, 0.5);
  try {
    b.labeller_kind = parse_labeller_kind(j["labeller"]["kind"].string());
  } catch (const std::invalid_argument& e) {
    j["labeller"]["kind"].fail(e.what());
  }
  b.labeller = net_from_json(j["labeller"]);
  b.pose = net_from_json(j["pose"]);
  if (j.has("centres")) b.centres = net_from_json(j["centres"]);
  if (j.has("info")) {
    if (!j["info"].json().is_object()) j["info"].fail("expected an object");
    b.info_json = json_dump(j["info"].json());
  }
  if (b.labeller.inputs() != 15 || b.labeller.outputs() != labeller_outputs(b.labeller_kind))
    j["labeller"].fail("must map 15 inputs to " + std::to_string(labeller_outputs(b.labeller_kind)) + " outputs, has " +
                       std::to_string(b.labeller.inputs()) + " to " + std::to_string(b.labeller.outputs()));
  if (b.pose.inputs() != 15 || b.pose.outputs() != 45)
    j["pose"].fail("must map 15 inputs to 45 outputs, has " + std::to_string(b.pose.inputs()) + " to " + std::to_string(b.pose.outputs()));
  if (b.has_centres() && (b.centres.inputs() != 15 || b.centres.outputs() != 60))
    j["centres"].fail("must map 15 inputs to 60 outputs (20 joint centres), has " + std::to_string(b.centres.inputs()) + " to " + std::to_string(b.centres.outputs()));
  return b;
}

std::string installed_data_dir() {
  // The file this code was loaded from (the executable, libfingertrack.so, fingertrack.dll or
  // the Python module): an installed one finds its data in PREFIX/share/fingertrack beside
  // PREFIX/bin|lib.
  std::filesystem::path file;
#if defined(_WIN32)
  HMODULE module = nullptr;
  if (GetModuleHandleExW(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
                         reinterpret_cast<LPCWSTR>(&installed_data_dir), &module)) {
    std::vector<wchar_t> name(32768);  // the longest path Windows has
    const DWORD n = GetModuleFileNameW(module, name.data(), static_cast<DWORD>(name.size()));
    if (n > 0 && n < name.size()) file = std::filesystem::path(std::wstring(name.data(), n));
  }
#else
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&installed_data_dir), &info) && info.dli_fname) file = info.dli_fname;
#endif
  if (!file.empty()) {
    std::error_code ec;
    const auto self = std::filesystem::canonical(file, ec);
    // PREFIX/bin/x, PREFIX/lib/x.so, PREFIX/lib/<arch>/x.so, PREFIX/lib/python3/dist-packages/x.so
    auto dir = self.parent_path();
    for (int up = 0; !ec && up < 3 && dir.has_relative_path(); ++up) {
      dir = dir.parent_path();
      const auto share = dir / "share" / "fingertrack";
      std::error_code missing;  // set when it is not there: not an error here
      if (std::filesystem::is_directory(share, missing)) return share.string();
    }
  }
  return "";
}

std::string default_model_dir() {
  if (const char* e = std::getenv("FINGERTRACK_MODEL")) return e;
  if (const std::string inst = installed_data_dir(); !inst.empty() && std::filesystem::exists(inst + "/models/default/model.json"))
    return inst + "/models/default";
  const std::string src = std::string(FT_SOURCE_DIR) + "/models/default";
  if (std::filesystem::exists(src + "/model.json")) return src;
  return "models/default";
}

CalibrationFile read_calibration(const std::string& path) {
  const nlohmann::json doc = read_json_file(path, "a calibration file");
  const JsonField j(path, doc);
  CalibrationFile c;
  const JsonField q = j["hand_T_body"]["q_xyzw"];
  const auto qv = q.numbers(4, -2, 2);
  const double norm = std::sqrt(qv[0] * qv[0] + qv[1] * qv[1] + qv[2] * qv[2] + qv[3] * qv[3]);
  // calibrate writes unit quaternions to 16 digits; anything else is not a rotation we wrote.
  if (std::abs(norm - 1) > 1e-3) q.fail("not a unit quaternion (norm " + json_dump(norm) + ")");
  const auto tv = j["hand_T_body"]["t"].numbers(3, -1, 1);  // metres: a mounting within a metre of the hand
  c.hand_T_body = {quat_from_xyzw(qv[0], qv[1], qv[2], qv[3]).normalized(), Vec3(tv[0], tv[1], tv[2])};
  c.scale = j["scale_m"].number(0.03, 0.5);
  if (j.has("side")) c.side = parse_side(j["side"].one_of({"left", "right"}));
  return c;
}

void write_calibration(const std::string& path, const CalibrationFile& c, const std::string& extra_json) {
  nlohmann::json j = nlohmann::json::parse(extra_json);
  const Pose& hb = c.hand_T_body;
  j["hand_T_body"] = {{"q_xyzw", {hb.q.x(), hb.q.y(), hb.q.z(), hb.q.w()}}, {"t", {hb.t.x(), hb.t.y(), hb.t.z()}}};
  j["scale_m"] = c.scale;
  if (c.side) j["side"] = side_name(*c.side);
  std::ofstream out(path);
  if (!(out << j.dump(1) << '\n')) throw std::runtime_error(path + ": cannot write the calibration file");
}

}  // namespace ft
