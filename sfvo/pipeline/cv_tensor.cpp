#include "sfvo/pipeline/cv_tensor.h"

namespace sfvo::pipeline {

torch::Tensor mat_to_tensor(const cv::Mat& mat) {
  TORCH_CHECK(mat.type() == CV_32FC1 || mat.type() == CV_32FC2, "mat_to_tensor: expected a CV_32FC1 or CV_32FC2 image, got type ",
              mat.type());
  const cv::Mat contiguous = mat.isContinuous() ? mat : mat.clone();
  const auto t = torch::from_blob(const_cast<uchar*>(contiguous.data), {mat.rows, mat.cols, mat.channels()},
                                  torch::kFloat32)
                     .clone();  // [H, W, C]
  return mat.channels() == 1 ? t.squeeze(2) : t.permute({2, 0, 1}).contiguous();
}

torch::Tensor field_to_tensor(const dataset::DenseField& field, float invalid_value) {
  auto values = mat_to_tensor(field.values);  // [H, W] or [2, H, W]
  if (field.valid.empty()) return values;
  cv::Mat valid_u8;
  field.valid.convertTo(valid_u8, CV_32F);
  const auto valid = mat_to_tensor(valid_u8) > 0.5f;  // [H, W]
  return torch::where(values.dim() == 2 ? valid : valid.unsqueeze(0), values, torch::full_like(values, invalid_value));
}

cv::Mat tensor_to_mat(const torch::Tensor& tensor) {
  TORCH_CHECK(tensor.dim() == 2, "tensor_to_mat: expected [H, W], got ", tensor.sizes());
  const auto t = tensor.to(torch::kFloat32).contiguous().cpu();
  return cv::Mat(static_cast<int>(t.size(0)), static_cast<int>(t.size(1)), CV_32FC1, t.data_ptr<float>()).clone();
}

}  // namespace sfvo::pipeline
