#include "train/distributed.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <algorithm>
#include <cstdlib>
#include <map>

#include "core/error.h"
#include "core/log.h"

namespace dtcl::train {
namespace {

int env_int(const char* name, int fallback, int min_value) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  DTCL_CHECK(end != v && *end == '\0' && x >= min_value && x <= 1 << 20, ErrorKind::kUsage, name,
             "expected an integer >= ", min_value, ", got '", v, "'");
  return static_cast<int>(x);
}

}  // namespace

DistEnv dist_env_from_environment() {
  DistEnv e;
  e.world_size = env_int("WORLD_SIZE", 1, 1);
  e.rank = env_int("RANK", 0, 0);
  e.local_rank = env_int("LOCAL_RANK", e.rank, 0);
  e.master_port = env_int("MASTER_PORT", 29500, 1);
  if (const char* a = std::getenv("MASTER_ADDR"); a != nullptr && *a != '\0') e.master_addr = a;
  DTCL_CHECK(e.rank < e.world_size, ErrorKind::kUsage, "RANK", "must be < WORLD_SIZE (",
             e.world_size, "), got ", e.rank);
  DTCL_CHECK(e.master_port <= 65535, ErrorKind::kUsage, "MASTER_PORT", "must be a TCP port, got ",
             e.master_port);
  return e;
}

Distributed::Distributed(const DistEnv& env, std::chrono::seconds timeout)
    : env_(env), timeout_(std::chrono::duration_cast<std::chrono::milliseconds>(timeout)) {
  if (env_.world_size == 1) return;
  c10d::TCPStoreOptions so;
  so.port = static_cast<uint16_t>(env_.master_port);
  so.isServer = env_.rank == 0;
  so.numWorkers = static_cast<size_t>(env_.world_size);
  so.waitWorkers = true;
  so.timeout = timeout_;
  try {
    store_ = c10::make_intrusive<c10d::TCPStore>(env_.master_addr, so);
    auto opts = c10d::ProcessGroupGloo::Options::create(timeout_);
    const bool loopback = env_.master_addr == "127.0.0.1" || env_.master_addr == "localhost";
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname != nullptr && *ifname) {
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    } else if (loopback) {
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    pg_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store_, env_.rank, env_.world_size, opts);
  } catch (const c10::Error& e) {
    DTCL_FAIL(ErrorKind::kRuntime, "distributed", "rendezvous at ", env_.master_addr, ":",
              env_.master_port, " failed for rank ", env_.rank, " of ", env_.world_size, ": ",
              e.what_without_backtrace());
  }
  // A tenth of the timeout, within [100 ms, 500 ms]: naming a dead rank
  // takes three periods after the failure.
  const auto period =
      std::clamp(timeout_ / 10, std::chrono::milliseconds(100), std::chrono::milliseconds(500));
  heartbeat_ = std::make_unique<Heartbeat>(env_.master_addr, env_.master_port, env_.rank,
                                           env_.world_size, period, timeout_);
  log::info("distributed: rank ", env_.rank, " of ", env_.world_size, " (gloo, ", env_.master_addr,
            ":", env_.master_port, ")");
}

Distributed::~Distributed() = default;

void Distributed::wait(const std::string& what, const std::function<void()>& op) {
  try {
    op();
  } catch (const std::exception& e) {
    const auto failed_at = Heartbeat::Clock::now();
    const auto* c = dynamic_cast<const c10::Error*>(&e);
    const std::string who = heartbeat_ ? heartbeat_->describe_silent(failed_at) : "";
    DTCL_FAIL(ErrorKind::kRuntime, "distributed", what, " failed on rank ", env_.rank, " of ",
              env_.world_size, ": ",
              who.empty() ? "a worker died or timed out after " +
                                std::to_string(timeout_.count() / 1000) + " s"
                          : who,
              ": ", c != nullptr ? c->what_without_backtrace() : e.what());
  }
}

void Distributed::broadcast_parameters(torch::nn::Module& model) {
  if (!pg_) return;
  torch::NoGradGuard ng;
  std::vector<torch::Tensor> tensors;
  for (auto& p : model.parameters()) tensors.push_back(p);
  for (auto& b : model.buffers()) tensors.push_back(b);
  for (auto& t : tensors) {
    std::vector<torch::Tensor> one{t.data()};
    wait("broadcast of parameters", [&] { pg_->broadcast(one)->wait(timeout_); });
  }
}

void Distributed::allreduce_gradients(const std::vector<torch::Tensor>& params,
                                      int64_t bucket_bytes) {
  if (!pg_) return;
  torch::NoGradGuard ng;
  std::vector<torch::Tensor> grads;
  for (const auto& p : params) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  size_t i = 0;
  while (i < grads.size()) {
    // One bucket: consecutive gradients of one dtype up to bucket_bytes.
    size_t j = i;
    int64_t bytes = 0;
    while (j < grads.size() && grads[j].scalar_type() == grads[i].scalar_type() &&
           (j == i || bytes + grads[j].nbytes() <= static_cast<size_t>(bucket_bytes))) {
      bytes += static_cast<int64_t>(grads[j].nbytes());
      ++j;
    }
    std::vector<torch::Tensor> flat_parts;
    for (size_t k = i; k < j; ++k) flat_parts.push_back(grads[k].reshape({-1}));
    std::vector<torch::Tensor> flat{torch::cat(flat_parts)};
    wait("gradient all-reduce", [&] { pg_->allreduce(flat)->wait(timeout_); });
    flat[0].div_(env_.world_size);
    int64_t off = 0;
    for (size_t k = i; k < j; ++k) {
      const int64_t n = grads[k].numel();
      grads[k].copy_(flat[0].narrow(0, off, n).view_as(grads[k]));
      off += n;
    }
    i = j;
  }
}

std::vector<double> Distributed::allreduce_sum(const std::vector<double>& values) {
  if (!pg_ || values.empty()) return values;
  std::vector<torch::Tensor> t{torch::tensor(values, torch::kFloat64)};
  wait("all-reduce", [&] { pg_->allreduce(t)->wait(timeout_); });
  return std::vector<double>(t[0].data_ptr<double>(), t[0].data_ptr<double>() + t[0].numel());
}

double Distributed::allreduce_sum(double value) {
  return allreduce_sum(std::vector<double>{value})[0];
}

std::vector<double> Distributed::allgather(const std::vector<double>& values) {
  if (!pg_) return values;
  std::vector<torch::Tensor> in{torch::tensor(values, torch::kFloat64)};
  std::vector<std::vector<torch::Tensor>> out(1);
  for (int r = 0; r < env_.world_size; ++r) out[0].push_back(torch::empty_like(in[0]));
  wait("all-gather", [&] { pg_->allgather(out, in)->wait(timeout_); });
  std::vector<double> all;
  for (auto& t : out[0])
    all.insert(all.end(), t.data_ptr<double>(), t.data_ptr<double>() + t.numel());
  return all;
}

void Distributed::barrier() {
  if (!pg_) return;
  wait("barrier", [&] { pg_->barrier()->wait(timeout_); });
}

}  // namespace dtcl::train
