// Multilayer perceptron weights and a plain Eigen forward pass (no LibTorch): what a
// trained network is, independent of the framework that trained it.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ft {

enum class Activation { Sigmoid, Tanh, Relu, Elu, Softsign, Softplus, Identity };
Activation parse_activation(const std::string& s);
std::string activation_name(Activation a);

struct DenseLayer {
  Eigen::MatrixXf w;  ///< out x in
  Eigen::VectorXf b;  ///< out
};

struct MlpWeights {
  std::vector<DenseLayer> layers;  ///< the last layer is linear
  Activation hidden = Activation::Elu;
  int inputs() const { return layers.empty() ? 0 : static_cast<int>(layers.front().w.cols()); }
  int outputs() const { return layers.empty() ? 0 : static_cast<int>(layers.back().w.rows()); }
};

/// Applies the activation in place to any Eigen float matrix (fixed or dynamic size): the one
/// definition that training, evaluation and the real-time tracker share. Each exp runs on its
/// own so that Eigen vectorises it; the clamps keep the unused branch finite.
template <class M>
void apply_activation(Activation a, M& x) noexcept {
  using Plain = typename M::PlainObject;
  switch (a) {
    case Activation::Sigmoid: x = (1.0f + (-x.array()).exp()).inverse().matrix(); break;
    case Activation::Tanh: x = x.array().tanh().matrix(); break;
    case Activation::Relu: x = x.cwiseMax(0.0f); break;
    case Activation::Elu: {
      Plain e = x.cwiseMin(0.0f);
      e = e.array().exp().matrix();
      x = (x.array() > 0).select(x.array(), e.array() - 1.0f).matrix();
      break;
    }
    case Activation::Softsign: x = (x.array() / (1.0f + x.array().abs())).matrix(); break;
    case Activation::Softplus: {
      // log(1 + e^x), linear above 20 as torch computes it.
      Plain e = x.cwiseMin(20.0f);
      e = (1.0f + e.array().exp()).log().matrix();
      x = (x.array() > 20.0f).select(x.array(), e.array()).matrix();
      break;
    }
    case Activation::Identity: break;
  }
}

/// Applies the activation in place.
void activate(Activation a, Eigen::Ref<Eigen::MatrixXf> x);
/// Forward pass of a batch: x is inputs x batch (column per sample); returns outputs x batch.
Eigen::MatrixXf mlp_forward(const MlpWeights& m, const Eigen::MatrixXf& x);

}  // namespace ft
