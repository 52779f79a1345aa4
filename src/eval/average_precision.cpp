#include "eval/average_precision.h"

#include <cstdio>
#include <cstdlib>

#include "core/error.h"
#include "core/str_format.h"
#include "eval/numpy_sum.h"

namespace dtcl::eval {
namespace {

template <typename T>
T average_precision_area_t(const std::vector<T>& recalls, const std::vector<T>& precisions) {
  DTCL_CHECK(recalls.size() == precisions.size(), ErrorKind::kRuntime, "average_precision",
             "recalls and precisions differ in length: ", recalls.size(), " vs ",
             precisions.size());
  const size_t n = recalls.size() + 2;
  std::vector<T> mrec(n), mpre(n);
  mrec[0] = 0;
  mpre[0] = 0;
  for (size_t i = 0; i < recalls.size(); ++i) {
    mrec[i + 1] = recalls[i];
    mpre[i + 1] = precisions[i];
  }
  mrec[n - 1] = 1;
  mpre[n - 1] = 0;
  for (size_t i = n - 1; i > 0; --i) mpre[i - 1] = std::max(mpre[i - 1], mpre[i]);
  std::vector<T> terms;
  terms.reserve(n);
  for (size_t i = 0; i + 1 < n; ++i) {
    if (mrec[i + 1] != mrec[i]) terms.push_back((mrec[i + 1] - mrec[i]) * mpre[i + 1]);
  }
  return numpy_sum(terms.data(), terms.size());
}

}  // namespace

float average_precision_area(const std::vector<float>& recalls,
                             const std::vector<float>& precisions) {
  return average_precision_area_t(recalls, precisions);
}

double average_precision_area_f64(const std::vector<double>& recalls,
                                  const std::vector<double>& precisions) {
  return average_precision_area_t(recalls, precisions);
}

void ApTable::reset(const std::vector<std::string>& names, const std::vector<double>& ts) {
  class_names = names;
  thresholds = ts;
  ap.assign(names.size(), std::vector<double>(ts.size(), 0.0));
  ap_mean.assign(names.size(), 0.0);
  num_gts.assign(names.size(), 0);
  num_preds.assign(names.size(), 0);
}

std::string format_ap_rows(const ApTable& t, const std::string& threshold_prefix,
                           const char* mean_header, const std::vector<ApCountColumn>& counts) {
  int w = 12;
  for (const std::string& n : t.class_names) w = std::max(w, static_cast<int>(n.size()));
  std::string out = str_format("%-*s", w, "class");
  for (double th : t.thresholds) {
    out += str_format(" %9s", (threshold_prefix + threshold_key(th)).c_str());
  }
  out += str_format(" %9s", mean_header);
  for (const ApCountColumn& col : counts) out += str_format(" %9s", col.header);
  out += '\n';
  for (size_t c = 0; c < t.class_names.size(); ++c) {
    out += str_format("%-*s", w, t.class_names[c].c_str());
    for (double a : t.ap[c]) out += str_format(" %9.4f", a);
    out += str_format(" %9.4f", t.ap_mean[c]);
    for (const ApCountColumn& col : counts) {
      out += str_format(" %9lld", static_cast<long long>((*col.per_class)[c]));
    }
    out += '\n';
  }
  return out;
}

std::string threshold_key(double t) {
  char buf[64];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof(buf), "%.*g", prec, t);
    if (std::strtod(buf, nullptr) == t) break;
  }
  std::string s(buf);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace dtcl::eval
