// libFuzzer target: the model bundle reader (model.json), and the networks it read run once,
// as the tracker would: a bundle that loads must give finite outputs on a finite input.
// A reader may reject an input with a FormatError naming the key; anything else is a finding.
#include <cmath>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/error.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ft::fuzz::MemDir dir;
  try {
    const ft::ModelBundle b = ft::read_bundle(dir.write("model.json", data, size));
    const Eigen::MatrixXf x = Eigen::MatrixXf::Constant(15, 1, 0.5f);
    for (const auto* net : {&b.labeller, &b.pose, &b.centres}) {
      if (net->layers.empty()) continue;  // no centres network
      const Eigen::MatrixXf y = ft::mlp_forward(*net, x);
      for (int i = 0; i < y.size(); ++i)
        if (!std::isfinite(y(i))) __builtin_trap();
    }
  } catch (const ft::FormatError&) {
  }
  return 0;
}
