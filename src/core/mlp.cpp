#include "fingertrack/core/mlp.h"

#include <cmath>
#include <stdexcept>

#include "fingertrack/core/topology.h"

namespace ft {

Activation parse_activation(const std::string& s) {
  for (Activation a : {Activation::Sigmoid, Activation::Tanh, Activation::Relu, Activation::Elu, Activation::Softsign,
                       Activation::Softplus, Activation::Identity})
    if (iequals(s, activation_name(a))) return a;
  throw std::invalid_argument("unknown activation '" + s + "' (sigmoid, tanh, relu, elu, softsign, softplus, identity)");
}

std::string activation_name(Activation a) {
  switch (a) {
    case Activation::Sigmoid: return "sigmoid";
    case Activation::Tanh: return "tanh";
    case Activation::Relu: return "relu";
    case Activation::Elu: return "elu";
    case Activation::Softsign: return "softsign";
    case Activation::Softplus: return "softplus";
    case Activation::Identity: return "identity";
  }
  return "?";
}

void activate(Activation a, Eigen::Ref<Eigen::MatrixXf> x) { apply_activation(a, x); }

Eigen::MatrixXf mlp_forward(const MlpWeights& m, const Eigen::MatrixXf& x) {
  if (m.layers.empty()) throw std::invalid_argument("empty network");
  if (x.rows() != m.inputs()) throw std::invalid_argument("network expects " + std::to_string(m.inputs()) + " inputs");
  Eigen::MatrixXf h = x;
  for (size_t i = 0; i < m.layers.size(); ++i) {
    Eigen::MatrixXf y = m.layers[i].w * h;
    y.colwise() += m.layers[i].b;
    if (i + 1 < m.layers.size()) activate(m.hidden, y);
    h = std::move(y);
  }
  return h;
}

}  // namespace ft
