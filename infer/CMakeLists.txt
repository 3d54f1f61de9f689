# sfvo_infer links the TorchScript runtime (LibTorch), OpenCV and the data/geometry/solver code,
# never the network definitions or the training code.
sfvo_add_executable(sfvo_infer SOURCES sfvo_infer.cpp DEPS sfvo::pipeline cxxopts::cxxopts)
