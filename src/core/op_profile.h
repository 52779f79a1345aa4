// Self time per operator: an at::RecordFunction observer on the calling
// thread that times every ATen op, autograd node and RECORD_FUNCTION scope,
// keyed by name and input shapes, and subtracts the time of the ops nested
// inside it (self time, the profiler table's "Self CPU"). It also counts the
// multiply-accumulates of every aten::convolution from its input shapes,
// stride, padding, dilation and groups, so a GFLOP/s figure needs no
// separate FLOP model.
//
//   OpProfile prof;                          // records from here ...
//   model->forward(frame, {});
//   prof.stop();                             // ... to here
//   print_op_table(std::cout, prof.by_self_time(), 15);
//   double gflop = 2e-9 * prof.conv_macs();
#pragma once

#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace dtcl {

struct OpStat {
  std::string name;    ///< e.g. "aten::addmm", "dtcl::gkt_sample", "MmBackward0"
  std::string shapes;  ///< tensor input shapes, e.g. "[6,20000,256] [256,256]"
  int64_t calls = 0;
  double self_ms = 0;   ///< time not spent in nested ops
  double total_ms = 0;  ///< inclusive time (nested calls of one key counted once each)
};

/// One convolution's multiply-accumulates: N·C_out·H_out·W_out·(C_in/groups)·Π k.
/// `input` [N, C_in, *spatial], `weight` [C_out, C_in/groups, *kernel];
/// stride / padding / dilation per spatial dim (one value broadcasts).
double conv_macs(const std::vector<int64_t>& input, const std::vector<int64_t>& weight,
                 const std::vector<int64_t>& stride, const std::vector<int64_t>& padding,
                 const std::vector<int64_t>& dilation);

/// Records while alive (or until stop()); one at a time per process.
/// Ops that intra-op worker threads start are not seen (their time is the
/// self time of the op that launched them).
class OpProfile {
 public:
  OpProfile();
  ~OpProfile();
  OpProfile(const OpProfile&) = delete;
  OpProfile& operator=(const OpProfile&) = delete;
  void stop();
  /// Every (name, shapes) key, largest self time first.
  std::vector<OpStat> by_self_time() const;
  /// Self time summed over all ops (= the time of the outermost ops), ms.
  double recorded_ms() const;
  /// Multiply-accumulates of the aten::convolution calls recorded.
  double conv_macs() const;

  struct State;

 private:
  std::unique_ptr<State> state_;
  uint64_t handle_ = 0;
};

/// Adds `more` into `into`, key by key (name and shapes): calls and times
/// summed (one table over several recordings, e.g. the forward of every
/// timed step).
void merge_op_stats(std::vector<OpStat>& into, const std::vector<OpStat>& more);

/// The `top` rows of `stats` as "self ms, share of `total_ms`, total ms,
/// calls, name, shapes".
void print_op_table(std::ostream& os, const std::vector<OpStat>& stats, int top, double total_ms);

}  // namespace dtcl
