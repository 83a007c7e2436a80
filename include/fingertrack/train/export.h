// ONNX export of a network (opset 13: Gemm + activations), checked by the ONNX checker.
#pragma once
#include <string>

#include "fingertrack/core/mlp.h"

namespace ft::train {

/// Writes an ONNX model with input "input" [batch, in] and output "output" [batch, out];
/// runs onnx::checker::check_model and throws std::runtime_error if it fails.
void write_onnx(const std::string& path, const MlpWeights& w, const std::string& graph_name);
/// Loads an ONNX file and runs the checker on it; throws with the checker's message.
void check_onnx(const std::string& path);

}  // namespace ft::train
