#include "train/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/core/Generator.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/zip_check.h"
#include "core/log.h"
#include "train/checkpoint_integrity.h"

namespace dtcl::train {
namespace fs = std::filesystem;

nlohmann::json CheckpointMeta::to_json() const {
  return {{"format", "dtcl-checkpoint-1"},
          {"iter", iter},
          {"epoch", epoch},
          {"config_yaml", config_yaml},
          {"config_hash", config_hash},
          {"dataset_hash", dataset_hash},
          {"command_line", command_line},
          {"eval", eval},
          {"best_map", best_map},
          {"extra", extra},
          {"payload", payload}};
}

CheckpointMeta CheckpointMeta::from_json(const nlohmann::json& j) {
  CheckpointMeta m;
  m.iter = j.value("iter", int64_t{0});
  m.epoch = j.value("epoch", int64_t{0});
  m.config_yaml = j.value("config_yaml", std::string());
  m.config_hash = j.value("config_hash", std::string());
  m.dataset_hash = j.value("dataset_hash", std::string());
  m.command_line = j.value("command_line", std::string());
  if (j.contains("eval")) m.eval = j["eval"];
  m.best_map = j.value("best_map", -1.0);
  if (j.contains("extra")) m.extra = j["extra"];
  if (j.contains("payload")) m.payload = j["payload"];
  return m;
}

namespace {

/// Streams `root` into `tmp` with write(2). libtorch's own file writer
/// terminates the process when a write fails (it throws from a destructor),
/// so the failure (ENOSPC, EFBIG) is kept here and reported once save_to
/// has returned.
void write_archive(torch::serialize::OutputArchive& root, const std::string& tmp,
                   const std::string& path) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  DTCL_CHECK(fd >= 0, ErrorKind::kIo, path, "cannot write checkpoint: ", std::strerror(errno));
  int err = 0;
  try {
    root.save_to([&](const void* data, size_t n) -> size_t {
      const char* p = static_cast<const char*>(data);
      for (size_t left = n; err == 0 && left > 0;) {
        const ssize_t w = ::write(fd, p, left);
        if (w < 0 && errno == EINTR) continue;
        if (w < 0) {
          err = errno;
          break;
        }
        p += w;
        left -= static_cast<size_t>(w);
      }
      return n;
    });
  } catch (const c10::Error& e) {
    ::close(fd);
    DTCL_FAIL(ErrorKind::kIo, path, "cannot write checkpoint: ", e.what_without_backtrace());
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  DTCL_CHECK(err == 0, ErrorKind::kIo, path,
             "cannot write checkpoint (disk full?): ", std::strerror(err));
}

}  // namespace

void save_checkpoint(const std::string& path, torch::nn::Module& model,
                     torch::optim::Optimizer* opt, const CheckpointMeta& meta_in) {
  torch::serialize::OutputArchive root;
  CheckpointMeta meta = meta_in;
  NamedTensors payload = model_tensors(model);
  // A flat list of (dotted name, tensor) instead of Module::save's nested
  // archives: loading can then check every name and shape itself
  // (InputArchive::read silently re-shapes a mismatched tensor).
  c10::List<std::string> names;
  c10::List<at::Tensor> tensors;
  for (const auto& p : model.named_parameters(true)) {
    names.push_back(p.key());
    tensors.push_back(p.value().detach());
  }
  for (const auto& b : model.named_buffers(true)) {
    names.push_back("buffer:" + b.key());
    tensors.push_back(b.value().detach());
  }
  root.write("model_names", c10::IValue(names));
  root.write("model_tensors", c10::IValue(tensors));
  if (opt != nullptr) {
    torch::serialize::OutputArchive opt_ar;
    opt->save(opt_ar);
    root.write("optimizer", opt_ar);
  }
  {
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    const torch::Tensor state = gen.get_state();
    root.write("rng_cpu", state);
    payload.emplace_back("rng_cpu", state);
  }
  if (opt != nullptr) {
    for (auto& t : adamw_state_tensors(*opt, model)) payload.push_back(std::move(t));
  }
  meta.payload = payload_record(payload);
  root.write("meta", c10::IValue(meta.to_json().dump()));
  io::write_atomic(path, [&](const std::string& tmp) {
    write_archive(root, tmp, path);
    // Read it back before it replaces the previous checkpoint: a write the
    // file system lost or cut short is an error here, not at the next resume.
    const auto damaged = io::check_zip(tmp);
    DTCL_CHECK(damaged.empty(), ErrorKind::kIo, path,
               "the checkpoint written does not read back (disk full or failing?): ",
               io::describe_zip_damage(damaged, nullptr));
  });
}

namespace {

torch::serialize::InputArchive open_archive(const std::string& path) {
  torch::serialize::InputArchive root;
  try {
    root.load_from(path);
  } catch (const c10::Error& e) {
    DTCL_FAIL(ErrorKind::kIo, path, "not a readable checkpoint: ", e.what_without_backtrace());
  }
  return root;
}

CheckpointMeta read_meta(torch::serialize::InputArchive& root, const std::string& path) {
  c10::IValue v;
  DTCL_CHECK(root.try_read("meta", v) && v.isString(), ErrorKind::kData, path,
             "not a dtcl checkpoint (no metadata)");
  try {
    return CheckpointMeta::from_json(nlohmann::json::parse(v.toStringRef()));
  } catch (const nlohmann::json::exception& e) {
    DTCL_FAIL(ErrorKind::kData, path, "corrupt checkpoint metadata: ", e.what());
  }
}

std::string shape_str(const at::Tensor& t) {
  std::string s = "[";
  for (int64_t d = 0; d < t.dim(); ++d) s += (d ? ", " : "") + std::to_string(t.size(d));
  return s + "]";
}

/// The (name, tensor) lists a checkpoint stores.
NamedTensors saved_model_tensors(torch::serialize::InputArchive& root, const std::string& path) {
  c10::IValue names_v, tensors_v;
  DTCL_CHECK(root.try_read("model_names", names_v) && root.try_read("model_tensors", tensors_v) &&
                 names_v.isList() && tensors_v.isList(),
             ErrorKind::kData, path, "checkpoint holds no model tensors");
  const auto names = names_v.toListRef();
  const auto tensors = tensors_v.toListRef();
  DTCL_CHECK(names.size() == tensors.size(), ErrorKind::kData, path,
             "corrupt checkpoint: ", names.size(), " names for ", tensors.size(), " tensors");
  NamedTensors out;
  for (size_t i = 0; i < names.size(); ++i) {
    out.emplace_back(names[i].toStringRef(), tensors[i].toTensor());
  }
  return out;
}

/// What a damaged checkpoint still deserialises to: its model tensors, the
/// AdamW state (loaded into a scratch AdamW over `opt`'s parameter groups,
/// so `opt` is untouched) and the RNG state, each named as in the payload
/// record.
NamedTensors loadable_tensors(const std::string& path, torch::nn::Module* model,
                              torch::optim::Optimizer* opt) {
  auto root = open_archive(path);
  NamedTensors out = saved_model_tensors(root, path);
  auto* adamw = dynamic_cast<torch::optim::AdamW*>(opt);
  torch::serialize::InputArchive opt_ar;
  if (adamw != nullptr && model != nullptr && root.try_read("optimizer", opt_ar)) {
    std::vector<torch::optim::OptimizerParamGroup> groups;
    for (auto& g : adamw->param_groups()) groups.emplace_back(g.params(), g.options().clone());
    torch::optim::AdamW scratch(std::move(groups),
                                static_cast<const torch::optim::AdamWOptions&>(adamw->defaults()));
    scratch.load(opt_ar);
    for (auto& t : adamw_state_tensors(scratch, *model)) out.push_back(std::move(t));
  }
  torch::Tensor rng;
  if (root.try_read("rng_cpu", rng)) out.emplace_back("rng_cpu", rng);
  return out;
}

/// Fails with the damaged entries (and the tensors they hold) unless every
/// zip entry of `path` passes its CRC-32 check. `model` and `opt` (may be
/// null) only serve to name optimiser state.
void require_intact(const std::string& path, torch::nn::Module* model = nullptr,
                    torch::optim::Optimizer* opt = nullptr) {
  DTCL_CHECK(fs::is_regular_file(path), ErrorKind::kIo, path, "checkpoint not found");
  try {
    io::read_zip_directory(path);
  } catch (const Error& e) {
    // Truncated, or not a zip archive at all.
    DTCL_FAIL(ErrorKind::kIo, path, "not a readable checkpoint: ", e.message());
  }
  if (io::check_zip(path).empty()) return;
  // Damaged: load what still loads, to name the tensors of damaged entries.
  NamedTensors loaded;
  try {
    loaded = loadable_tensors(path, model, opt);
  } catch (const std::exception&) {
    // Too damaged to deserialise: the entries alone are named.
  }
  require_intact_zip(path, loaded);
}

void load_model_tensors(torch::serialize::InputArchive& root, const std::string& path,
                        PayloadVerifier& payload, torch::nn::Module& model) {
  const NamedTensors saved_list = saved_model_tensors(root, path);
  payload.check(saved_list);
  std::map<std::string, at::Tensor> saved(saved_list.begin(), saved_list.end());
  std::vector<std::pair<std::string, at::Tensor>> wanted;
  for (const auto& p : model.named_parameters(true)) wanted.emplace_back(p.key(), p.value());
  for (const auto& b : model.named_buffers(true))
    wanted.emplace_back("buffer:" + b.key(), b.value());
  for (const auto& [name, t] : wanted) {
    auto it = saved.find(name);
    DTCL_CHECK(it != saved.end(), ErrorKind::kData, path, "does not match the model: no tensor '",
               name, "' in the checkpoint");
    DTCL_CHECK(it->second.sizes() == t.sizes(), ErrorKind::kData, path,
               "does not match the model: '", name, "' has shape ", shape_str(it->second),
               " in the checkpoint, ", shape_str(t), " in the model");
  }
  DTCL_CHECK(saved.size() == wanted.size(), ErrorKind::kData, path,
             "does not match the model: the checkpoint has ", saved.size(), " tensors, the model ",
             wanted.size());
  torch::NoGradGuard ng;
  for (auto& [name, t] : wanted) t.copy_(saved[name]);
}

}  // namespace

CheckpointMeta load_checkpoint(const std::string& path, torch::nn::Module& model,
                               torch::optim::Optimizer* opt, bool restore_rng) {
  require_intact(path, &model, opt);
  auto root = open_archive(path);
  CheckpointMeta meta = read_meta(root, path);
  PayloadVerifier payload(meta.payload, path);
  load_model_tensors(root, path, payload, model);
  try {
    if (opt != nullptr) {
      torch::serialize::InputArchive opt_ar;
      DTCL_CHECK(root.try_read("optimizer", opt_ar), ErrorKind::kData, path,
                 "checkpoint holds no optimiser state");
      opt->load(opt_ar);
    }
  } catch (const c10::Error& e) {
    DTCL_FAIL(ErrorKind::kData, path, "optimiser state does not match the model's parameters: ",
              e.what_without_backtrace());
  }
  if (opt != nullptr) payload.check(adamw_state_tensors(*opt, model));
  if (restore_rng) {
    torch::Tensor state;
    if (root.try_read("rng_cpu", state)) {
      payload.check({{"rng_cpu", state}});
      payload.finish();
      auto gen = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(state);
    }
  }
  return meta;
}

CheckpointMeta read_checkpoint_meta(const std::string& path) {
  require_intact(path);
  auto root = open_archive(path);
  return read_meta(root, path);
}

CheckpointManager::CheckpointManager(std::string dir, int keep_last)
    : dir_(std::move(dir)), keep_last_(keep_last) {
  io::make_dirs(dir_);
}

namespace {
/// Iteration of "iter_<digits>.ckpt", or -1.
int64_t iter_of(const std::string& filename) {
  const std::string prefix = "iter_", suffix = ".ckpt";
  if (filename.size() <= prefix.size() + suffix.size()) return -1;
  if (filename.compare(0, prefix.size(), prefix) != 0) return -1;
  if (filename.compare(filename.size() - suffix.size(), suffix.size(), suffix) != 0) return -1;
  const std::string digits =
      filename.substr(prefix.size(), filename.size() - prefix.size() - suffix.size());
  if (digits.empty() || !std::all_of(digits.begin(), digits.end(), ::isdigit)) return -1;
  return std::stoll(digits);
}
}  // namespace

std::string CheckpointManager::save(torch::nn::Module& model, torch::optim::Optimizer* opt,
                                    const CheckpointMeta& meta) {
  char name[64];
  std::snprintf(name, sizeof(name), "iter_%09lld.ckpt", static_cast<long long>(meta.iter));
  const std::string path = dir_ + "/" + name;
  save_checkpoint(path, model, opt, meta);
  if (keep_last_ > 0) {
    auto all = list();
    while (static_cast<int>(all.size()) > keep_last_) {
      std::error_code ec;
      fs::remove(all.front(), ec);
      all.erase(all.begin());
    }
  }
  return path;
}

std::string CheckpointManager::save_best(torch::nn::Module& model, torch::optim::Optimizer* opt,
                                         const CheckpointMeta& meta) {
  const std::string path = dir_ + "/best.ckpt";
  save_checkpoint(path, model, opt, meta);
  return path;
}

std::vector<std::string> CheckpointManager::list() const {
  std::vector<std::pair<int64_t, std::string>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const int64_t it = iter_of(e.path().filename().string());
    if (it >= 0 && e.is_regular_file()) found.emplace_back(it, e.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

std::optional<std::string> CheckpointManager::latest() const {
  auto all = list();
  if (all.empty()) return std::nullopt;
  return all.back();
}

std::optional<std::string> CheckpointManager::latest_intact(bool warn) const {
  const auto all = list();
  std::vector<std::string> skipped;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    const std::string damage = checkpoint_damage(*it);
    if (damage.empty()) {
      if (warn && !skipped.empty()) {
        log::warn("resume auto: falling back to ", *it, " (", skipped.size(), " newer checkpoint",
                  skipped.size() > 1 ? "s are" : " is", " damaged)");
      }
      return *it;
    }
    if (warn) log::warn("resume auto: skipping damaged checkpoint ", *it, ": ", damage);
    skipped.push_back(*it);
  }
  if (all.empty()) return std::nullopt;
  DTCL_FAIL(ErrorKind::kData, dir_, "resume auto: all ", all.size(),
            " checkpoints are damaged (newest ", all.back(),
            "); pass --resume CKPT or move them away to start fresh");
}

CheckpointMeta load_model_weights(const std::string& path, torch::nn::Module& model) {
  return load_checkpoint(path, model, nullptr, /*restore_rng=*/false);
}

PartialLoad load_weights_partial(const std::string& path, torch::nn::Module& model) {
  require_intact(path, &model, nullptr);
  auto root = open_archive(path);
  const CheckpointMeta meta = read_meta(root, path);
  PayloadVerifier payload(meta.payload, path);
  const NamedTensors saved_list = saved_model_tensors(root, path);
  payload.check(saved_list);
  std::map<std::string, at::Tensor> saved(saved_list.begin(), saved_list.end());
  PartialLoad r;
  std::set<std::string> seen;
  const torch::NoGradGuard ng;
  auto take = [&](const std::string& name, at::Tensor t) {
    seen.insert(name);
    auto it = saved.find(name);
    if (it == saved.end()) {
      r.missing.push_back(name);
    } else if (it->second.sizes() != t.sizes()) {
      r.mismatched.push_back(name + ": " + shape_str(it->second) + " in the checkpoint, " +
                             shape_str(t) + " in the model");
    } else {
      t.copy_(it->second);
      ++r.copied;
    }
  };
  for (const auto& p : model.named_parameters(true)) take(p.key(), p.value());
  for (const auto& b : model.named_buffers(true)) take("buffer:" + b.key(), b.value());
  for (const auto& [name, t] : saved)
    if (!seen.count(name)) r.unexpected.push_back(name);
  return r;
}

}  // namespace dtcl::train
