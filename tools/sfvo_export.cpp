// sfvo_export: turns a training checkpoint into a TorchScript model for sfvo_infer (no Python).
#include <cxxopts.hpp>
#include <torch/torch.h>

#include <cstdio>
#include <iostream>

#include "sfvo/core/cli_main.h"
#include "sfvo/core/cuda_math.h"
#include "sfvo/core/error.h"
#include "sfvo/deploy/export.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_export", "Exports an SFVO checkpoint as a TorchScript model of a fixed input size");
  cli.add_options()
      ("checkpoint", "training checkpoint (runs/NAME/checkpoint.pt), or an exported model to export again", cxxopts::value<std::string>())
      ("untrained", "instead of --checkpoint: the freshly initialised network of this experiment config "
                    "(seeded by training.seed; the floor of a results table)", cxxopts::value<std::string>())
      ("out", "TorchScript file to write", cxxopts::value<std::string>())
      ("height", "input height (0: the checkpoint's data.samples.height)", cxxopts::value<int64_t>()->default_value("0"))
      ("width", "input width (0: the checkpoint's data.samples.width)", cxxopts::value<int64_t>()->default_value("0"))
      ("iterations", "solver iterations K of the exported model (0: the training config's)",
       cxxopts::value<int>()->default_value("0"))
      ("device", "cpu or cuda: where the traced model's tensors live", cxxopts::value<std::string>()->default_value("cpu"))
      ("no-tf32", "cuda: trace with strict float32 (by default TF32 is allowed there, as sfvo_infer runs, "
                  "and the trace keeps float32 attention in the float16 kernels)")
      ("weights", "fp32 or fp16: how the weights are stored (fp16 halves the file; the arithmetic is --precision's)",
       cxxopts::value<std::string>()->default_value("fp32"))
      ("precision", "fp32, or bf16 / fp16 (cuda): mixed precision, CUDA autocast traced into the model",
       cxxopts::value<std::string>()->default_value("fp32"))
      ("norm-kernels", "record the norms as sfvo:: operators, so the fused CUDA kernels run in the export; "
                       "the file then loads only in this project's programs, not in plain LibTorch or Python")
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_export", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::cout << cli.help() << "\n";
      return 0;
    }
    if (args.count("checkpoint") + args.count("untrained") != 1 || !args.count("out")) {
      throw sfvo::InputError("usage: expected --checkpoint CKPT (or --untrained CONFIG) --out model.pt (see --help)");
    }
    const auto checkpoint = args.count("checkpoint") ? args["checkpoint"].as<std::string>() : args["untrained"].as<std::string>();
    sfvo::deploy::ExportOptions options;
    auto network = args.count("checkpoint")
                       ? sfvo::deploy::network_from_checkpoint(checkpoint, &options.config_json, args["iterations"].as<int>())
                       : sfvo::deploy::untrained_network(checkpoint, &options.config_json, args["iterations"].as<int>());
    const auto sizes = sfvo::deploy::trained_input_size(options.config_json);
    options.height = args["height"].as<int64_t>() > 0 ? args["height"].as<int64_t>() : sizes.first;
    options.width = args["width"].as<int64_t>() > 0 ? args["width"].as<int64_t>() : sizes.second;
    const std::string device = args["device"].as<std::string>();
    if (device != "cpu" && device != "cuda") throw sfvo::InputError("--device: expected cpu or cuda, got '" + device + "'");
    const std::string weights = args["weights"].as<std::string>();
    if (weights != "fp32" && weights != "fp16") throw sfvo::InputError("--weights: expected fp32 or fp16, got '" + weights + "'");
    options.half_weights = weights == "fp16";
    try {
      options.precision = sfvo::deploy::export_precision_from_string(args["precision"].as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw sfvo::InputError(std::string("--precision: ") + e.what());
    }
    options.norm_kernels = args.count("norm-kernels") > 0;
    if (options.precision != sfvo::deploy::ExportPrecision::kFloat32 && device != "cuda") {
      throw sfvo::InputError("--precision " + args["precision"].as<std::string>() +
                             ": expected --device cuda (mixed precision is CUDA autocast), got --device " + device);
    }
    if (device == "cuda") sfvo::configure_cuda_math(!args.count("no-tf32"));
    network->to(torch::Device(device));
    auto module = sfvo::deploy::export_network(network, options);
    sfvo::deploy::save_module(module, args["out"].as<std::string>());
    std::printf("sfvo_export: %s -> %s (%ldx%ld, %s, %s weights, %s arithmetic)\n", checkpoint.c_str(),
                args["out"].as<std::string>().c_str(), static_cast<long>(options.width), static_cast<long>(options.height),
                device.c_str(), weights.c_str(), sfvo::deploy::to_string(options.precision).c_str());
    return 0;
  });
}
