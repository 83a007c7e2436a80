#include "fingertrack/bundle.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "fingertrack/error.h"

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

MlpWeights net_from_json(const nlohmann::json& j) {
  MlpWeights w;
  w.hidden = parse_activation(j.at("activation").get<std::string>());
  long prev = -1;
  for (const auto& lj : j.at("layers")) {
    const long out = lj.at("out"), in = lj.at("in");
    if (prev >= 0 && in != prev) throw std::invalid_argument("layer sizes do not chain");
    const auto wv = lj.at("w").get<std::vector<float>>();
    const auto bv = lj.at("b").get<std::vector<float>>();
    if (static_cast<long>(wv.size()) != out * in || static_cast<long>(bv.size()) != out)
      throw std::invalid_argument("layer weights do not match its sizes");
    DenseLayer d;
    d.w.resize(out, in);
    for (long r = 0; r < out; ++r)
      for (long c = 0; c < in; ++c) d.w(r, c) = wv[static_cast<size_t>(r * in + c)];
    d.b = Eigen::Map<const Eigen::VectorXf>(bv.data(), out);
    w.layers.push_back(std::move(d));
    prev = out;
  }
  if (w.layers.empty()) throw std::invalid_argument("network has no layers");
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
  j["info"] = nlohmann::json::parse(b.info_json);
  const std::string path = dir + "/model.json";
  std::ofstream out(path);
  if (!out) fail_file(path, "cannot create file");
  out << j.dump(1) << '\n';
  if (!out) fail_file(path, "write failed");
}

ModelBundle read_bundle(const std::string& dir) {
  const std::string path = dir + "/model.json";
  std::ifstream in(path);
  if (!in) fail_file(path, "no model bundle here (expected model.json written by 'fingertrack train')");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw FormatError(path, "byte " + std::to_string(e.byte), e.what());
  }
  ModelBundle b;
  try {
    if (j.at("format") != "fingertrack-model 1") fail_file(path, "unknown bundle format " + j.at("format").dump());
    b.features = j.at("features");
    b.default_scale = j.at("default_scale_m");
    b.labeller_kind = parse_labeller_kind(j.at("labeller").at("kind"));
    b.labeller = net_from_json(j.at("labeller"));
    b.pose = net_from_json(j.at("pose"));
    b.info_json = j.value("info", nlohmann::json::object()).dump();
  } catch (const nlohmann::json::exception& e) {
    fail_file(path, std::string("malformed bundle: ") + e.what());
  } catch (const std::invalid_argument& e) {
    fail_file(path, std::string("malformed bundle: ") + e.what());
  }
  if (b.labeller.inputs() != 15 || b.labeller.outputs() != labeller_outputs(b.labeller_kind))
    fail_file(path, "labeller must map 15 inputs to " + std::to_string(labeller_outputs(b.labeller_kind)) + " outputs");
  if (b.pose.inputs() != 15 || b.pose.outputs() != 45) fail_file(path, "pose estimator must map 15 inputs to 45 outputs");
  return b;
}

std::string default_model_dir() {
  if (const char* e = std::getenv("FINGERTRACK_MODEL")) return e;
  const std::string src = std::string(FT_SOURCE_DIR) + "/models/default";
  if (std::filesystem::exists(src + "/model.json")) return src;
  return "models/default";
}

CalibrationFile read_calibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail_file(path, "cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
    CalibrationFile c;
    const auto& q = j.at("hand_T_body").at("q_xyzw");
    const auto& t = j.at("hand_T_body").at("t");
    c.hand_T_body = {quat_from_xyzw(q.at(0), q.at(1), q.at(2), q.at(3)).normalized(), Vec3(t.at(0), t.at(1), t.at(2))};
    c.scale = j.at("scale_m");
    if (!(c.scale > 0) || !std::isfinite(c.scale)) fail_file(path, "scale_m must be a positive number of metres");
    return c;
  } catch (const nlohmann::json::exception& e) {
    fail_file(path, std::string("not a calibration file: ") + e.what());
  }
}

}  // namespace ft
