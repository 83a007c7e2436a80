// Golden data between training and runtime (tests/data/runtime_golden.json): fixed fingertips
// in the hand frame and what LibTorch (the trainer's networks) gives for them with the default
// model. test_train checks the file against LibTorch (and writes it with FT_WRITE_GOLDEN=1);
// test_runtime checks the runtime against the file, without linking LibTorch.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace ft::test {

struct Golden {
  std::string model_fingerprint;  ///< FNV-1a of model.json: the model the outputs belong to
  double scale = 0;
  std::vector<std::array<Eigen::Vector3f, 5>> tips;  ///< hand frame, finger order
  Eigen::MatrixXf features, pose, labeller;          ///< one column per sample
};

inline std::string golden_path() { return std::string(FT_SOURCE_DIR) + "/tests/data/runtime_golden.json"; }

inline std::string file_fingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  uint64_t h = 1469598103934665603ull;
  for (std::istreambuf_iterator<char> it(in), end; it != end; ++it) h = (h ^ static_cast<unsigned char>(*it)) * 1099511628211ull;
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

inline nlohmann::json matrix_json(const Eigen::MatrixXf& m) {
  auto cols = nlohmann::json::array();
  for (int c = 0; c < m.cols(); ++c) {
    auto col = nlohmann::json::array();
    for (int r = 0; r < m.rows(); ++r) col.push_back(m(r, c));
    cols.push_back(col);
  }
  return cols;
}
inline Eigen::MatrixXf json_matrix(const nlohmann::json& j) {
  const auto cols = static_cast<int>(j.size()), rows = cols ? static_cast<int>(j[0].size()) : 0;
  Eigen::MatrixXf m(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) m(r, c) = j[c][r].get<float>();
  return m;
}

inline void write_golden(const std::string& path, const Golden& g) {
  nlohmann::json j;
  j["what"] = "fingertips (hand frame) and LibTorch's outputs of the default model for them; regenerate: FT_WRITE_GOLDEN=1 test_train --gtest_filter=Golden.*";
  j["model_fingerprint"] = g.model_fingerprint;
  j["scale"] = g.scale;
  auto tips = nlohmann::json::array();
  for (const auto& t : g.tips) {
    auto one = nlohmann::json::array();
    for (const auto& p : t) one.push_back({p.x(), p.y(), p.z()});
    tips.push_back(one);
  }
  j["tips"] = tips;
  j["features"] = matrix_json(g.features);
  j["pose"] = matrix_json(g.pose);
  j["labeller"] = matrix_json(g.labeller);
  std::ofstream(path) << j.dump(1) << "\n";
}

inline Golden read_golden(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the golden data");
  const auto j = nlohmann::json::parse(in);
  Golden g;
  g.model_fingerprint = j.at("model_fingerprint").get<std::string>();
  g.scale = j.at("scale").get<double>();
  for (const auto& t : j.at("tips")) {
    std::array<Eigen::Vector3f, 5> one;
    for (int f = 0; f < 5; ++f) one[f] = Eigen::Vector3f(t[f][0].get<float>(), t[f][1].get<float>(), t[f][2].get<float>());
    g.tips.push_back(one);
  }
  g.features = json_matrix(j.at("features"));
  g.pose = json_matrix(j.at("pose"));
  g.labeller = json_matrix(j.at("labeller"));
  return g;
}

}  // namespace ft::test
