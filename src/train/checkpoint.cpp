#include "train/checkpoint.h"

#include <ATen/core/Generator.h>
#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>

#include "core/error.h"
#include "core/io/atomic_file.h"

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
          {"extra", extra}};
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
  return m;
}

void save_checkpoint(const std::string& path, torch::nn::Module& model,
                     torch::optim::Optimizer* opt, const CheckpointMeta& meta) {
  torch::serialize::OutputArchive root;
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
    root.write("rng_cpu", gen.get_state());
  }
  root.write("meta", c10::IValue(meta.to_json().dump()));
  io::write_atomic(path, [&](const std::string& tmp) {
    try {
      root.save_to(tmp);
    } catch (const c10::Error& e) {
      DTCL_FAIL(ErrorKind::kIo, path, "cannot write checkpoint (disk full or unwritable?): ",
                e.what_without_backtrace());
    }
  });
}

namespace {

torch::serialize::InputArchive open_archive(const std::string& path) {
  DTCL_CHECK(fs::is_regular_file(path), ErrorKind::kIo, path, "checkpoint not found");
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

void load_model_tensors(torch::serialize::InputArchive& root, const std::string& path,
                        torch::nn::Module& model) {
  c10::IValue names_v, tensors_v;
  DTCL_CHECK(root.try_read("model_names", names_v) && root.try_read("model_tensors", tensors_v) &&
                 names_v.isList() && tensors_v.isList(),
             ErrorKind::kData, path, "checkpoint holds no model tensors");
  const auto names = names_v.toListRef();
  const auto tensors = tensors_v.toListRef();
  DTCL_CHECK(names.size() == tensors.size(), ErrorKind::kData, path,
             "corrupt checkpoint: ", names.size(), " names for ", tensors.size(), " tensors");
  std::map<std::string, at::Tensor> saved;
  for (size_t i = 0; i < names.size(); ++i) saved[names[i].toStringRef()] = tensors[i].toTensor();
  std::vector<std::pair<std::string, at::Tensor>> wanted;
  for (const auto& p : model.named_parameters(true)) wanted.emplace_back(p.key(), p.value());
  for (const auto& b : model.named_buffers(true)) wanted.emplace_back("buffer:" + b.key(), b.value());
  for (const auto& [name, t] : wanted) {
    auto it = saved.find(name);
    DTCL_CHECK(it != saved.end(), ErrorKind::kData, path,
               "does not match the model: no tensor '", name, "' in the checkpoint");
    DTCL_CHECK(it->second.sizes() == t.sizes(), ErrorKind::kData, path,
               "does not match the model: '", name, "' has shape ", shape_str(it->second),
               " in the checkpoint, ", shape_str(t), " in the model");
  }
  DTCL_CHECK(saved.size() == wanted.size(), ErrorKind::kData, path,
             "does not match the model: the checkpoint has ", saved.size(),
             " tensors, the model ", wanted.size());
  torch::NoGradGuard ng;
  for (auto& [name, t] : wanted) t.copy_(saved[name]);
}

}  // namespace

CheckpointMeta load_checkpoint(const std::string& path, torch::nn::Module& model,
                               torch::optim::Optimizer* opt, bool restore_rng) {
  auto root = open_archive(path);
  CheckpointMeta meta = read_meta(root, path);
  load_model_tensors(root, path, model);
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
  if (restore_rng) {
    torch::Tensor state;
    if (root.try_read("rng_cpu", state)) {
      auto gen = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(state);
    }
  }
  return meta;
}

CheckpointMeta read_checkpoint_meta(const std::string& path) {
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

}  // namespace dtcl::train
