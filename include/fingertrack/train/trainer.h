// Training of multilayer perceptrons. The interface is LibTorch-free; only
// src/train/torch_trainer.cpp includes torch.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "fingertrack/core/mlp.h"

namespace ft::train {

enum class Loss { Mse, Assignment5 };  ///< Assignment5: 25 logits, cross-entropy over fingers for each input slot

struct TrainConfig {
  std::vector<int> hidden{64, 64, 64};
  Activation activation = Activation::Elu;
  std::string optimizer = "adam";  ///< adam, adagrad, sgd, rmsprop
  double lr = 1e-3;
  /// Learning rate at the end of the budget as a share of lr, reached by a cosine decay over the
  /// budget (seconds or epochs, whichever ends first); 1: constant, as in the paper.
  double lr_end = 1.0;
  int batch = 1800;                ///< 0: full batch
  int max_epochs = 0;              ///< 0: no limit
  double seconds = 60;             ///< wall-clock budget; 0: no limit (needs max_epochs)
  bool reshuffle = true;           ///< new batches every epoch
  uint64_t seed = 1;
  Loss loss = Loss::Mse;
  int threads = 1;                 ///< intra-op threads for LibTorch
  double eval_every = 1.0;         ///< seconds between validation points on the curve
  bool verbose = true;             ///< progress on stderr
  std::string name = "network";
  /// Start from these weights instead of a random initialisation (same shape), e.g. to go on
  /// with the winner of a comparison; nullptr: random.
  std::shared_ptr<const MlpWeights> init;
};

struct CurvePoint {
  double seconds = 0;
  int epoch = 0;
  double train_loss = 0;
  double val = 0;  ///< the caller's validation metric
};

struct TrainResult {
  MlpWeights weights;
  std::vector<CurvePoint> curve;
  int epochs = 0;
  double seconds = 0;
};

/// Validation metric of a snapshot (lower is better); called every eval_every seconds and at the end.
using Metric = std::function<double(const MlpWeights&)>;
/// Fresh training data for an epoch (augmentation); nullptr: the same x, y every epoch.
using EpochData = std::function<void(std::mt19937_64&, Eigen::MatrixXf& x, Eigen::MatrixXf& y)>;

/// Trains on x (inputs x N) and y (outputs x N; for Assignment5, 5 x N finger indices).
TrainResult train_mlp(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y, const TrainConfig& cfg, const Metric& val,
                      const EpochData& epoch_data = nullptr);

/// A LibTorch module built once from weights, for fair speed comparisons.
class TorchNet {
 public:
  explicit TorchNet(const MlpWeights& w);
  ~TorchNet();
  /// Forward pass of x (inputs x N), no gradients.
  Eigen::MatrixXf forward(const Eigen::MatrixXf& x) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// LibTorch's forward pass of the same weights (for golden tests and benchmarks).
Eigen::MatrixXf torch_forward(const MlpWeights& w, const Eigen::MatrixXf& x);

/// Sets LibTorch's thread counts (intra- and inter-op) once for the process.
void set_torch_threads(int n);

}  // namespace ft::train
