// LossTerms: the named, weighted loss terms of one forward and their sum —
// what the criterion produces, the trainer back-propagates and accumulates
// over a step, the guard checks and the logger writes. Terms stay tensors
// (no device → host copy) until the logger reads them once per step.
//
//   losses::LossTerms t;
//   t.add("loss_cls", cls);            // total += cls
//   t.add("loss_pts", pts);
//   t.total.backward();
//   double c = t.at("loss_cls").item<double>();
#pragma once

#include <ATen/Tensor.h>

#include <string>
#include <utility>
#include <vector>

namespace dtcl::losses {

struct LossTerms {
  /// Sum of every term in the order they were added (float32 scalar, with
  /// gradient); undefined while there is none.
  at::Tensor total;
  /// (log name, weighted scalar) in a fixed order.
  std::vector<std::pair<std::string, at::Tensor>> terms;

  /// Appends a term and adds it to `total`.
  void add(const std::string& name, const at::Tensor& value);
  bool has(const std::string& name) const;
  /// The term named `name`; throws dtcl::Error(kRuntime, name) when absent.
  const at::Tensor& at(const std::string& name) const;
  std::vector<std::string> names() const;
};

}  // namespace dtcl::losses
