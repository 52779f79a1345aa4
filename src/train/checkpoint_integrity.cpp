#include "train/checkpoint_integrity.h"

#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/io/crc32.h"
#include "core/io/zip_check.h"
#include "core/str_format.h"

namespace dtcl::train {
namespace {

std::string hex32(uint32_t v) { return str_format("%08x", v); }

/// A contiguous CPU copy of `t` (the tensor itself when it already is one).
torch::Tensor cpu_contiguous(const torch::Tensor& t) {
  return t.detach().to(torch::kCPU).contiguous();
}

/// What a damaged entry held, from the storages of the tensors loaded from
/// the archive: a reader loads the damaged bytes, so the storage whose
/// CRC-32 equals the entry's computed one came from that entry.
class StorageNames {
 public:
  explicit StorageNames(const NamedTensors& loaded) : loaded_(loaded) {}
  std::string holds(const io::ZipDamage& d) {
    const std::string& e = d.entry;
    if (e.size() >= 8 && e.compare(e.size() - 8, 8, "data.pkl") == 0) {
      return "the pickled record: tensor names and the JSON metadata";
    }
    if (!d.crc_mismatch) return "";
    index();
    auto it = by_crc_.find(d.computed_crc);
    if (it == by_crc_.end()) {
      // A tensor storage, and every model tensor deserialised without it.
      const bool storage = e.find("/data/") != std::string::npos;
      return loaded_.empty() || !storage ? "" : "not a model tensor: optimiser or RNG state";
    }
    std::string out;
    for (size_t k = 0; k < it->second.size(); ++k) {
      out += (k ? ", '" : "tensor '") + it->second[k] + "'";
    }
    return out;
  }

 private:
  void index() {
    if (indexed_) return;
    indexed_ = true;
    std::set<const void*> seen;
    for (const auto& [name, t] : loaded_) {
      if (!t.defined() || !t.has_storage() || t.device().type() != torch::kCPU) continue;
      const c10::Storage& s = t.storage();
      const void* data = s.data_ptr().get();
      if (data == nullptr) continue;
      auto crc = crc_of_.find(data);
      if (crc == crc_of_.end()) crc = crc_of_.emplace(data, io::crc32(data, s.nbytes())).first;
      by_crc_[crc->second].push_back(name);
    }
  }
  const NamedTensors& loaded_;
  bool indexed_ = false;
  std::map<const void*, uint32_t> crc_of_;
  std::map<uint32_t, std::vector<std::string>> by_crc_;
};

}  // namespace

uint32_t tensor_crc32(const torch::Tensor& t) {
  const torch::Tensor c = cpu_contiguous(t);
  return io::crc32(c.data_ptr(), c.nbytes());
}

nlohmann::json payload_record(const NamedTensors& tensors) {
  std::map<std::string, std::pair<uint32_t, uint64_t>> by_name;  // crc, bytes
  for (const auto& [name, t] : tensors) {
    TORCH_CHECK(by_name.count(name) == 0, "payload_record: duplicate tensor name ", name);
    const torch::Tensor c = cpu_contiguous(t);
    by_name[name] = {io::crc32(c.data_ptr(), c.nbytes()), c.nbytes()};
  }
  nlohmann::json per = nlohmann::json::object();
  uint32_t all = 0;
  for (const auto& [name, cb] : by_name) {
    per[name] = hex32(cb.first);
    all = io::crc32_combine(all, cb.first, cb.second);
  }
  return {{"algorithm", "crc32"}, {"crc32", hex32(all)}, {"tensors", per}};
}

PayloadVerifier::PayloadVerifier(nlohmann::json record, std::string path)
    : record_(std::move(record)), path_(std::move(path)) {
  if (record_.is_null()) return;
  DTCL_CHECK(record_.is_object() && record_.value("algorithm", "") == "crc32" &&
                 record_.contains("tensors") && record_["tensors"].is_object() &&
                 record_.contains("crc32") && record_["crc32"].is_string(),
             ErrorKind::kData, path_,
             "damaged checkpoint: malformed payload record in the metadata");
}

void PayloadVerifier::check(const NamedTensors& tensors) {
  if (record_.is_null()) return;
  const nlohmann::json& per = record_["tensors"];
  for (const auto& [name, t] : tensors) {
    DTCL_CHECK(per.contains(name) && per[name].is_string(), ErrorKind::kData, path_,
               "damaged checkpoint: tensor '", name, "' is not in the payload record");
    const torch::Tensor c = cpu_contiguous(t);
    const uint32_t crc = io::crc32(c.data_ptr(), c.nbytes());
    const std::string want = per[name].get<std::string>();
    DTCL_CHECK(hex32(crc) == want, ErrorKind::kData, path_, "damaged checkpoint: tensor '", name,
               "' has CRC-32 ", hex32(crc), ", the payload record says ", want);
    seen_[name] = {crc, c.nbytes()};
  }
}

void PayloadVerifier::finish() const {
  if (record_.is_null() || seen_.size() != record_["tensors"].size()) return;
  uint32_t all = 0;
  for (const auto& [name, cb] : seen_) all = io::crc32_combine(all, cb.first, cb.second);
  const std::string want = record_["crc32"].get<std::string>();
  DTCL_CHECK(hex32(all) == want, ErrorKind::kData, path_,
             "damaged checkpoint: the payload's CRC-32 is ", hex32(all), ", the record says ",
             want);
}

void verify_payload(const nlohmann::json& record, const NamedTensors& tensors,
                    const std::string& path) {
  PayloadVerifier v(record, path);
  v.check(tensors);
  v.finish();
}

NamedTensors adamw_state_tensors(torch::optim::Optimizer& opt, torch::nn::Module& model) {
  std::map<const void*, std::string> names;
  for (const auto& p : model.named_parameters(true))
    names[p.value().unsafeGetTensorImpl()] = p.key();
  NamedTensors out;
  for (const auto& group : opt.param_groups()) {
    for (const auto& p : group.params()) {
      auto st = opt.state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
      if (st == opt.state().end()) continue;
      const auto* s = dynamic_cast<const torch::optim::AdamWParamState*>(st->second.get());
      if (s == nullptr) continue;
      auto n = names.find(p.unsafeGetTensorImpl());
      const std::string base =
          "optimizer:" + (n != names.end() ? n->second : "param" + std::to_string(out.size()));
      out.emplace_back(base + ".step", torch::tensor(s->step(), torch::kLong));
      if (s->exp_avg().defined()) out.emplace_back(base + ".exp_avg", s->exp_avg());
      if (s->exp_avg_sq().defined()) out.emplace_back(base + ".exp_avg_sq", s->exp_avg_sq());
      if (s->max_exp_avg_sq().defined()) {
        out.emplace_back(base + ".max_exp_avg_sq", s->max_exp_avg_sq());
      }
    }
  }
  return out;
}

NamedTensors model_tensors(torch::nn::Module& model) {
  NamedTensors out;
  for (const auto& p : model.named_parameters(true)) out.emplace_back(p.key(), p.value().detach());
  for (const auto& b : model.named_buffers(true)) {
    out.emplace_back("buffer:" + b.key(), b.value().detach());
  }
  return out;
}

std::string describe_zip_damage(const std::string& path, const NamedTensors& loaded) {
  const auto damaged = io::check_zip(path);
  if (damaged.empty()) return "";
  StorageNames names(loaded);
  return io::describe_zip_damage(damaged, [&](const io::ZipDamage& d) { return names.holds(d); });
}

void require_intact_zip(const std::string& path, const NamedTensors& loaded) {
  const std::string d = describe_zip_damage(path, loaded);
  DTCL_CHECK(d.empty(), ErrorKind::kData, path, "damaged checkpoint: ", d);
}

std::string checkpoint_damage(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return "not a regular file";
  try {
    return describe_zip_damage(path, {});
  } catch (const Error& e) {
    return e.message();
  }
}

}  // namespace dtcl::train
