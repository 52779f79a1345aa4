#include "losses/loss_terms.h"

#include "core/error.h"

namespace dtcl::losses {

void LossTerms::add(const std::string& name, const at::Tensor& value) {
  terms.emplace_back(name, value);
  total = total.defined() ? total + value : value;
}

bool LossTerms::has(const std::string& name) const {
  for (const auto& t : terms)
    if (t.first == name) return true;
  return false;
}

const at::Tensor& LossTerms::at(const std::string& name) const {
  for (const auto& t : terms)
    if (t.first == name) return t.second;
  std::string known;
  for (const auto& t : terms) known += (known.empty() ? "" : ", ") + t.first;
  DTCL_FAIL(ErrorKind::kRuntime, name, "no such loss term; the terms are: ", known);
}

std::vector<std::string> LossTerms::names() const {
  std::vector<std::string> out;
  for (const auto& t : terms) out.push_back(t.first);
  return out;
}

}  // namespace dtcl::losses
