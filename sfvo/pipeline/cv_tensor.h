#pragma once

#include <opencv2/core.hpp>
#include <torch/torch.h>

#include "sfvo/dataset/gt_codecs.h"

namespace sfvo::pipeline {

/// A CV_32FC1 [H, W] or CV_32FC2 [H, W, 2] image as a float32 tensor [H, W] or [2, H, W] (copied).
torch::Tensor mat_to_tensor(const cv::Mat& mat);

/// A dense field as a tensor like mat_to_tensor, with `invalid_value` where its mask is 0.
torch::Tensor field_to_tensor(const dataset::DenseField& field, float invalid_value);

/// A float32 tensor [H, W] as a CV_32FC1 image (copied).
cv::Mat tensor_to_mat(const torch::Tensor& tensor);

}  // namespace sfvo::pipeline
