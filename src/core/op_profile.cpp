#include "core/op_profile.h"

#include <ATen/core/ivalue.h>
#include <ATen/record_function.h>
#include <c10/util/Exception.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>
#include <unordered_map>

namespace dtcl {

using Clock = std::chrono::steady_clock;

struct OpProfile::State {
  struct Frame {
    size_t key;
    Clock::time_point start;
    double nested_ms = 0;
  };
  std::vector<Frame> stack;
  std::unordered_map<std::string, size_t> index;
  std::vector<OpStat> stats;
  double macs = 0;
  int open_convolutions = 0;  ///< aten::convolution frames on the stack
  std::thread::id owner = std::this_thread::get_id();
};

namespace {

std::atomic<OpProfile::State*> g_active{nullptr};  // the recording profile, if any

int64_t at_or_last(const std::vector<int64_t>& v, size_t i) {
  return v.empty() ? 0 : v[std::min(i, v.size() - 1)];
}

std::vector<int64_t> int_list(const c10::IValue& v) {
  return v.isIntList() ? v.toIntVector() : std::vector<int64_t>{};
}

std::string shapes_of(const at::RecordFunction& fn) {
  std::ostringstream os;
  bool first = true;
  for (const auto& v : fn.inputs()) {
    if (!v.isTensor() || !v.toTensor().defined()) continue;
    os << (first ? "[" : " [");
    first = false;
    const auto s = v.toTensor().sizes();
    for (size_t i = 0; i < s.size(); ++i) os << (i ? "," : "") << s[i];
    os << "]";
  }
  return os.str();
}

/// aten::convolution(input, weight, bias, stride, padding, dilation,
/// transposed, output_padding, groups); transposed convs are not counted.
double macs_of_convolution(const at::RecordFunction& fn) {
  const auto in = fn.inputs();
  if (in.size() < 9 || !in[0].isTensor() || !in[1].isTensor()) return 0;
  if (in[6].isBool() && in[6].toBool()) return 0;
  return conv_macs(in[0].toTensor().sizes().vec(), in[1].toTensor().sizes().vec(), int_list(in[3]),
                   int_list(in[4]), int_list(in[5]));
}

/// aten::mkldnn_convolution(input, weight, bias, padding, stride, dilation,
/// groups), called directly (models/fold_batchnorm.h), not via aten::convolution.
double macs_of_mkldnn_convolution(const at::RecordFunction& fn) {
  const auto in = fn.inputs();
  if (in.size() < 7 || !in[0].isTensor() || !in[1].isTensor()) return 0;
  return conv_macs(in[0].toTensor().sizes().vec(), in[1].toTensor().sizes().vec(), int_list(in[4]),
                   int_list(in[3]), int_list(in[5]));
}

std::unique_ptr<at::ObserverContext> on_start(const at::RecordFunction& fn) {
  OpProfile::State* s = g_active;
  // Intra-op workers may inherit the thread-local callback: only the
  // recording thread's ops are timed.
  if (s == nullptr || std::this_thread::get_id() != s->owner) return nullptr;
  const std::string name = fn.name();
  if (name == "aten::convolution") {
    s->macs += macs_of_convolution(fn);
    ++s->open_convolutions;
  } else if (name == "aten::mkldnn_convolution" && s->open_convolutions == 0) {
    s->macs += macs_of_mkldnn_convolution(fn);
  }
  const std::string shapes = shapes_of(fn);
  std::string key = name + " " + shapes;
  auto it = s->index.find(key);
  if (it == s->index.end()) {
    it = s->index.emplace(std::move(key), s->stats.size()).first;
    OpStat st;
    st.name = name;
    st.shapes = shapes;
    s->stats.push_back(std::move(st));
  }
  s->stack.push_back({it->second, Clock::now()});
  return nullptr;
}

void on_end(const at::RecordFunction& fn, at::ObserverContext* /*ctx*/) {
  OpProfile::State* s = g_active;
  if (s == nullptr || std::this_thread::get_id() != s->owner || s->stack.empty()) return;
  if (s->open_convolutions > 0 && std::string(fn.name()) == "aten::convolution") {
    --s->open_convolutions;
  }
  const auto f = s->stack.back();
  s->stack.pop_back();
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - f.start).count();
  OpStat& st = s->stats[f.key];
  ++st.calls;
  st.total_ms += ms;
  st.self_ms += ms - f.nested_ms;
  if (!s->stack.empty()) s->stack.back().nested_ms += ms;
}

}  // namespace

double conv_macs(const std::vector<int64_t>& input, const std::vector<int64_t>& weight,
                 const std::vector<int64_t>& stride, const std::vector<int64_t>& padding,
                 const std::vector<int64_t>& dilation) {
  TORCH_CHECK(input.size() >= 3 && weight.size() == input.size(),
              "conv_macs: expected input [N, C, *spatial] and weight of the same rank");
  double macs = static_cast<double>(input[0]) * static_cast<double>(weight[0]) *
                static_cast<double>(weight[1]);
  for (size_t d = 0; d + 2 < input.size(); ++d) {
    const int64_t k = weight[d + 2];
    const int64_t s = std::max<int64_t>(1, at_or_last(stride, d));
    const int64_t dil = std::max<int64_t>(1, at_or_last(dilation, d));
    const int64_t out = (input[d + 2] + 2 * at_or_last(padding, d) - dil * (k - 1) - 1) / s + 1;
    macs *= static_cast<double>(std::max<int64_t>(0, out)) * static_cast<double>(k);
  }
  return macs;
}

OpProfile::OpProfile() : state_(std::make_unique<State>()) {
  OpProfile::State* none = nullptr;
  TORCH_CHECK(g_active.compare_exchange_strong(none, state_.get()),
              "OpProfile: another profile is recording");
  handle_ =
      at::addThreadLocalCallback(at::RecordFunctionCallback(&on_start, &on_end).needsInputs(true));
}

OpProfile::~OpProfile() { stop(); }

void OpProfile::stop() {
  if (handle_ == 0) return;
  at::removeCallback(handle_);
  handle_ = 0;
  g_active.store(nullptr);
}

std::vector<OpStat> OpProfile::by_self_time() const {
  auto v = state_->stats;
  std::sort(v.begin(), v.end(),
            [](const OpStat& a, const OpStat& b) { return a.self_ms > b.self_ms; });
  return v;
}

double OpProfile::recorded_ms() const {
  double t = 0;
  for (const auto& s : state_->stats) t += s.self_ms;
  return t;
}

double OpProfile::conv_macs() const { return state_->macs; }

void merge_op_stats(std::vector<OpStat>& into, const std::vector<OpStat>& more) {
  std::unordered_map<std::string, size_t> index;
  for (size_t i = 0; i < into.size(); ++i) index.emplace(into[i].name + " " + into[i].shapes, i);
  for (const OpStat& m : more) {
    const auto [it, added] = index.emplace(m.name + " " + m.shapes, into.size());
    if (added) {
      into.push_back(m);
      continue;
    }
    OpStat& s = into[it->second];
    s.calls += m.calls;
    s.self_ms += m.self_ms;
    s.total_ms += m.total_ms;
  }
  std::sort(into.begin(), into.end(),
            [](const OpStat& a, const OpStat& b) { return a.self_ms > b.self_ms; });
}

void print_op_table(std::ostream& os, const std::vector<OpStat>& stats, int top, double total_ms) {
  char line[96];
  std::snprintf(line, sizeof line, "  %9s %6s %9s %6s  %s\n", "self ms", "self%", "total ms",
                "calls", "op [input shapes]");
  os << line;
  for (int i = 0; i < top && i < static_cast<int>(stats.size()); ++i) {
    const OpStat& s = stats[static_cast<size_t>(i)];
    std::snprintf(line, sizeof line, "  %9.1f %5.1f%% %9.1f %6lld  ", s.self_ms,
                  total_ms > 0 ? 100.0 * s.self_ms / total_ms : 0.0, s.total_ms,
                  static_cast<long long>(s.calls));
    os << line << s.name << " " << s.shapes << "\n";
  }
}

}  // namespace dtcl
