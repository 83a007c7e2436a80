// The only translation unit that includes LibTorch (slow to compile): keep it small.
#include <cmath>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "fingertrack/train/trainer.h"

namespace ft::train {

namespace {

torch::nn::Sequential build(int in, const std::vector<int>& hidden, int out, Activation act) {
  torch::nn::Sequential s;
  int prev = in;
  for (int h : hidden) {
    s->push_back(torch::nn::Linear(prev, h));
    switch (act) {
      case Activation::Sigmoid: s->push_back(torch::nn::Sigmoid()); break;
      case Activation::Tanh: s->push_back(torch::nn::Tanh()); break;
      case Activation::Relu: s->push_back(torch::nn::ReLU()); break;
      case Activation::Elu: s->push_back(torch::nn::ELU()); break;
      case Activation::Softsign: s->push_back(torch::nn::Softsign()); break;
      case Activation::Softplus: s->push_back(torch::nn::Softplus()); break;
      case Activation::Identity: break;
    }
    prev = h;
  }
  s->push_back(torch::nn::Linear(prev, out));
  return s;
}

std::vector<torch::nn::Linear> linears(torch::nn::Sequential& s) {
  std::vector<torch::nn::Linear> l;
  for (auto& m : s->children())
    if (auto p = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) l.emplace_back(p);
  return l;
}

MlpWeights extract(torch::nn::Sequential& s, Activation act) {
  torch::NoGradGuard ng;
  MlpWeights w;
  w.hidden = act;
  for (auto& l : linears(s)) {
    auto W = l->weight.detach().contiguous();
    auto B = l->bias.detach().contiguous();
    DenseLayer d;
    // torch is row-major (out x in); Eigen's default is column-major.
    d.w = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(W.data_ptr<float>(), W.size(0), W.size(1));
    d.b = Eigen::Map<const Eigen::VectorXf>(B.data_ptr<float>(), B.size(0));
    w.layers.push_back(std::move(d));
  }
  return w;
}

void load(torch::nn::Sequential& s, const MlpWeights& w) {
  torch::NoGradGuard ng;
  auto ls = linears(s);
  for (size_t i = 0; i < ls.size(); ++i) {
    const auto& d = w.layers[i];
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = d.w;
    ls[i]->weight.copy_(torch::from_blob(const_cast<float*>(rm.data()), {rm.rows(), rm.cols()}).clone());
    ls[i]->bias.copy_(torch::from_blob(const_cast<float*>(d.b.data()), {d.b.size()}).clone());
  }
}

// Samples as rows: torch's layout. Eigen's column-major (features x N) is the same memory.
torch::Tensor rows(const Eigen::MatrixXf& m) {
  return torch::from_blob(const_cast<float*>(m.data()), {m.cols(), m.rows()}).clone();
}

std::unique_ptr<torch::optim::Optimizer> make_optimizer(const std::string& name, std::vector<torch::Tensor> params, double lr) {
  if (name == "adam") return std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(lr));
  if (name == "adagrad") return std::make_unique<torch::optim::Adagrad>(params, torch::optim::AdagradOptions(lr));
  if (name == "sgd") return std::make_unique<torch::optim::SGD>(params, torch::optim::SGDOptions(lr));
  if (name == "rmsprop") return std::make_unique<torch::optim::RMSprop>(params, torch::optim::RMSpropOptions(lr));
  throw std::invalid_argument("unknown optimiser '" + name + "' (adam, adagrad, sgd, rmsprop)");
}

}  // namespace

void set_torch_threads(int n) {
  static bool inter_set = false;
  at::set_num_threads(std::max(1, n));
  if (!inter_set) {
    at::set_num_interop_threads(1);
    inter_set = true;
  }
}

TrainResult train_mlp(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y, const TrainConfig& cfg, const Metric& val,
                      const EpochData& epoch_data) {
  if (cfg.seconds <= 0 && cfg.max_epochs <= 0) throw std::invalid_argument("training needs a budget: seconds or epochs");
  set_torch_threads(cfg.threads);
  torch::manual_seed(cfg.seed);
  std::mt19937_64 rng(cfg.seed);
  const int out = cfg.loss == Loss::Assignment5 ? 25 : static_cast<int>(y.rows());
  auto net = build(static_cast<int>(x.rows()), cfg.hidden, out, cfg.activation);
  if (cfg.init) {
    const auto& w = *cfg.init;
    bool same = w.hidden == cfg.activation && w.layers.size() == cfg.hidden.size() + 1 && w.inputs() == x.rows() && w.outputs() == out;
    for (size_t i = 0; same && i < cfg.hidden.size(); ++i) same = w.layers[i].w.rows() == cfg.hidden[i];
    if (!same) throw std::invalid_argument(cfg.name + ": the starting weights do not have the network's shape");
    load(net, w);
  }
  auto opt = make_optimizer(cfg.optimizer, net->parameters(), cfg.lr);
  Eigen::MatrixXf xe = x, ye = y;
  torch::Tensor X = rows(xe), Y = rows(ye);
  if (cfg.loss == Loss::Assignment5) Y = Y.to(torch::kLong);
  const int64_t n = X.size(0);
  const int64_t bs = cfg.batch <= 0 ? n : std::min<int64_t>(cfg.batch, n);
  TrainResult r;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  double next_eval = 0, last_print = -1, loss_sum = 0;
  torch::Tensor perm = torch::arange(n);
  auto record = [&](double loss) {
    torch::NoGradGuard ng;
    CurvePoint p{elapsed(), r.epochs, loss, val ? val(extract(net, cfg.activation)) : 0.0};
    r.curve.push_back(p);
    if (cfg.verbose && (p.seconds - last_print >= 5 || last_print < 0)) {
      const double left = cfg.seconds > 0 ? std::max(0.0, cfg.seconds - p.seconds) : 0;
      std::fprintf(stderr, "[%s] epoch %d  loss %.5g  validation %.5g  %.0f s, %.0f s left\n", cfg.name.c_str(), p.epoch,
                   loss, p.val, p.seconds, left);
      last_print = p.seconds;
    }
  };
  while (true) {
    if (cfg.lr_end != 1.0) {
      // Cosine decay over the share of the budget used so far.
      double done = 0;
      if (cfg.seconds > 0) done = std::max(done, elapsed() / cfg.seconds);
      if (cfg.max_epochs > 0) done = std::max(done, static_cast<double>(r.epochs) / cfg.max_epochs);
      const double f = cfg.lr_end + (1 - cfg.lr_end) * 0.5 * (1 + std::cos(M_PI * std::min(1.0, done)));
      for (auto& g : opt->param_groups()) g.options().set_lr(cfg.lr * f);
    }
    if (epoch_data) {
      epoch_data(rng, xe, ye);
      X = rows(xe);
      Y = rows(ye);
      if (cfg.loss == Loss::Assignment5) Y = Y.to(torch::kLong);
    }
    if (cfg.reshuffle || r.epochs == 0) perm = torch::randperm(n);
    loss_sum = 0;
    int batches = 0;
    for (int64_t s = 0; s < n; s += bs) {
      const auto idx = perm.slice(0, s, std::min(n, s + bs));
      const auto xb = X.index_select(0, idx), yb = Y.index_select(0, idx);
      opt->zero_grad();
      auto pred = net->forward(xb);
      torch::Tensor loss;
      if (cfg.loss == Loss::Assignment5)
        loss = torch::nn::functional::cross_entropy(pred.view({-1, 5}), yb.view({-1}));
      else
        loss = torch::mse_loss(pred, yb);
      loss.backward();
      opt->step();
      loss_sum += loss.item<double>();
      ++batches;
    }
    ++r.epochs;
    const double t = elapsed();
    const bool done = (cfg.seconds > 0 && t >= cfg.seconds) || (cfg.max_epochs > 0 && r.epochs >= cfg.max_epochs);
    if (t >= next_eval || done) {
      record(loss_sum / batches);
      next_eval = t + cfg.eval_every;
    }
    if (done) break;
  }
  r.weights = extract(net, cfg.activation);
  r.seconds = elapsed();
  return r;
}

Eigen::MatrixXf torch_forward(const MlpWeights& w, const Eigen::MatrixXf& x) {
  torch::NoGradGuard ng;
  std::vector<int> hidden;
  for (size_t i = 0; i + 1 < w.layers.size(); ++i) hidden.push_back(static_cast<int>(w.layers[i].w.rows()));
  auto net = build(w.inputs(), hidden, w.outputs(), w.hidden);
  load(net, w);
  auto out = net->forward(rows(x)).contiguous();
  Eigen::MatrixXf o(w.outputs(), x.cols());
  std::memcpy(o.data(), out.data_ptr<float>(), sizeof(float) * static_cast<size_t>(o.size()));
  return o;
}

struct TorchNet::Impl {
  torch::nn::Sequential net;
  int outputs = 0;
};

TorchNet::TorchNet(const MlpWeights& w) : impl_(std::make_unique<Impl>()) {
  std::vector<int> hidden;
  for (size_t i = 0; i + 1 < w.layers.size(); ++i) hidden.push_back(static_cast<int>(w.layers[i].w.rows()));
  impl_->net = build(w.inputs(), hidden, w.outputs(), w.hidden);
  load(impl_->net, w);
  impl_->net->eval();
  impl_->outputs = w.outputs();
}

TorchNet::~TorchNet() = default;

Eigen::MatrixXf TorchNet::forward(const Eigen::MatrixXf& x) const {
  torch::NoGradGuard ng;
  auto out = impl_->net->forward(torch::from_blob(const_cast<float*>(x.data()), {x.cols(), x.rows()})).contiguous();
  Eigen::MatrixXf o(impl_->outputs, x.cols());
  std::memcpy(o.data(), out.data_ptr<float>(), sizeof(float) * static_cast<size_t>(o.size()));
  return o;
}

}  // namespace ft::train
