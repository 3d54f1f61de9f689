#include "sfvo/loss/loss_terms.h"

namespace sfvo::loss {

void LossTerms::add(const std::string& name, const torch::Tensor& value) {
  terms.emplace_back(name, value);
  total = total.defined() ? total + value : value;
}

void LossTerms::record(const std::string& name, const torch::Tensor& value) { terms.emplace_back(name, value); }

void LossTerms::add_all(const std::string& prefix, const LossTerms& other) {
  for (const auto& [name, value] : other.terms) terms.emplace_back(prefix + name, value);
  if (other.total.defined()) total = total.defined() ? total + other.total : other.total;
}

const torch::Tensor& LossTerms::term(const std::string& name) const {
  std::string names;
  for (const auto& [key, value] : terms) {
    if (key == name) return value;
    names += (names.empty() ? "" : ", ") + key;
  }
  TORCH_CHECK(false, "LossTerms: expected a term called '", name, "', got only: ", names);
}

}  // namespace sfvo::loss
