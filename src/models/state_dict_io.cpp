#include "models/state_dict_io.h"

#include <caffe2/serialize/inline_container.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <memory>

#include "core/error.h"
#include "core/io/zip_check.h"

namespace dtcl::models {
namespace {

// A minimal unpickler for what `torch.save(state_dict)` writes (protocol 2):
// an OrderedDict of tensors rebuilt by torch._utils._rebuild_tensor_v2 from
// persistent storages. libtorch's own pickle_load rejects OrderedDict, so
// the handful of opcodes a state dict uses are interpreted here.
struct Value;
using ValuePtr = std::shared_ptr<Value>;

struct Value {
  enum Kind {
    kNone,
    kBool,
    kInt,
    kFloat,
    kStr,
    kTuple,
    kList,
    kDict,
    kGlobal,
    kTensor,
    kStorage,
    kMark,
    kOther
  } kind = kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;                // str, global "module.name", storage key
  std::vector<ValuePtr> items;  // tuple / list
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;
  torch::Tensor tensor;  // tensor, storage (1-D)
};

ValuePtr make(Value::Kind k) {
  auto v = std::make_shared<Value>();
  v->kind = k;
  return v;
}

class StateDictUnpickler {
 public:
  StateDictUnpickler(const std::string& path, caffe2::serialize::PyTorchStreamReader& reader)
      : path_(path), reader_(reader) {
    auto [ptr, size] = reader_.getRecord("data.pkl");
    const char* p = static_cast<const char*>(ptr.get());
    data_.assign(p, p + size);
  }

  // One switch over the accepted opcodes, kept whole (114 lines): each case
  // is a few lines against the shared stack and memo, and the list of cases
  // is the whitelist a reader audits (anything else is refused below).
  ValuePtr run() {
    while (true) {
      const uint8_t op = byte();
      switch (op) {
        case 0x80: byte(); break;                    // PROTO
        case '}': push(make(Value::kDict)); break;   // EMPTY_DICT
        case ']': push(make(Value::kList)); break;   // EMPTY_LIST
        case ')': push(make(Value::kTuple)); break;  // EMPTY_TUPLE
        case 'N': push(make(Value::kNone)); break;
        case 0x88:
        case 0x89: {  // NEWTRUE / NEWFALSE
          auto v = make(Value::kBool);
          v->i = op == 0x88;
          push(v);
          break;
        }
        case 'K': push_int(byte()); break;                       // BININT1
        case 'M': push_int(le(2)); break;                        // BININT2
        case 'J': push_int(static_cast<int32_t>(le(4))); break;  // BININT
        case 0x8a: {                                             // LONG1
          const int n = byte();
          check(n <= 8, "LONG1 integer wider than 64 bits");
          uint64_t u = 0;
          for (int k = 0; k < n; ++k) u |= uint64_t{byte()} << (8 * k);
          if (n > 0 && n < 8 && (u >> (8 * n - 1)) & 1) u |= ~uint64_t{0} << (8 * n);  // sign
          push_int(static_cast<int64_t>(u));
          break;
        }
        case 'G': {  // BINFLOAT (big endian)
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | byte();
          auto v = make(Value::kFloat);
          std::memcpy(&v->f, &bits, 8);
          push(v);
          break;
        }
        case 'X': {  // BINUNICODE
          auto v = make(Value::kStr);
          v->s = bytes(le(4));
          push(v);
          break;
        }
        case 0x8c: {  // SHORT_BINUNICODE
          auto v = make(Value::kStr);
          v->s = bytes(byte());
          push(v);
          break;
        }
        case 'c': {  // GLOBAL
          auto v = make(Value::kGlobal);
          // Two statements: the operands of + are evaluated in unspecified order.
          const std::string module = line();
          v->s = module + "." + line();
          DTCL_CHECK(allowed_global(v->s), ErrorKind::kData, path_, "pickle global '", v->s,
                     "' is not allowed: a checkpoint may hold only tensors and plain Python "
                     "values (dict, list, tuple, str, int, float, bool, None)");
          push(v);
          break;
        }
        case 'q': memo_[byte()] = top(); break;     // BINPUT
        case 'r': memo_[le(4)] = top(); break;      // LONG_BINPUT
        case 'h': push(memo(byte())); break;        // BINGET
        case 'j': push(memo(le(4))); break;         // LONG_BINGET
        case '(': push(make(Value::kMark)); break;  // MARK
        case 't': {                                 // TUPLE
          auto v = make(Value::kTuple);
          v->items = pop_to_mark();
          push(v);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          auto v = make(Value::kTuple);
          v->items.resize(op - 0x84);
          for (size_t k = v->items.size(); k-- > 0;) v->items[k] = pop();
          push(v);
          break;
        }
        case 'a': {  // APPEND
          auto x = pop();
          top()->items.push_back(x);
          break;
        }
        case 'e': {  // APPENDS
          auto xs = pop_to_mark();
          auto& l = top()->items;
          l.insert(l.end(), xs.begin(), xs.end());
          break;
        }
        case 's': {  // SETITEM
          auto val = pop();
          auto key = pop();
          top()->dict.emplace_back(key, val);
          break;
        }
        case 'u': {  // SETITEMS
          auto xs = pop_to_mark();
          check(xs.size() % 2 == 0, "odd SETITEMS");
          for (size_t k = 0; k < xs.size(); k += 2) top()->dict.emplace_back(xs[k], xs[k + 1]);
          break;
        }
        case 'b': pop(); break;  // BUILD: OrderedDict's _metadata state, not needed
        case 'Q': push(load_storage(pop())); break;  // BINPERSID
        case 'R': {                                  // REDUCE
          auto args = pop();
          auto fn = pop();
          push(reduce(fn, args));
          break;
        }
        case '.': return pop();  // STOP
        default:
          DTCL_FAIL(ErrorKind::kData, path_, "unsupported pickle opcode 0x", std::hex,
                    static_cast<int>(op), " in data.pkl (not a state dict of tensors?)");
      }
    }
  }

 private:
  // The only callables a state dict needs: OrderedDict, the tensor and
  // parameter rebuilders, the storage types named in persistent ids and
  // libtorch's (torch::pickle_save) type tag of a typed dict / list.
  // Nothing is ever called; REDUCE interprets these by name.
  static bool allowed_global(const std::string& g) {
    static const char* const kAllowed[] = {"collections.OrderedDict",
                                           "torch._utils._rebuild_tensor_v2",
                                           "torch._utils._rebuild_parameter",
                                           "torch.jit._pickle.restore_type_tag",
                                           "torch.FloatStorage",
                                           "torch.DoubleStorage",
                                           "torch.HalfStorage",
                                           "torch.BFloat16Storage",
                                           "torch.LongStorage",
                                           "torch.IntStorage",
                                           "torch.ShortStorage",
                                           "torch.CharStorage",
                                           "torch.ByteStorage",
                                           "torch.BoolStorage"};
    for (const char* a : kAllowed) {
      if (g == a) return true;
    }
    return false;
  }
  void check(bool ok, const char* what) {
    DTCL_CHECK(ok, ErrorKind::kData, path_, "malformed data.pkl: ", what);
  }
  uint8_t byte() {
    check(pos_ < data_.size(), "truncated");
    return static_cast<uint8_t>(data_[pos_++]);
  }
  uint32_t le(int n) {
    uint32_t v = 0;
    for (int k = 0; k < n; ++k) v |= static_cast<uint32_t>(byte()) << (8 * k);
    return v;
  }
  std::string bytes(size_t n) {
    check(pos_ + n <= data_.size(), "truncated string");
    std::string s(data_.data() + pos_, n);
    pos_ += n;
    return s;
  }
  std::string line() {
    std::string s;
    for (char c = static_cast<char>(byte()); c != '\n'; c = static_cast<char>(byte())) s += c;
    return s;
  }
  void push(ValuePtr v) { stack_.push_back(std::move(v)); }
  void push_int(int64_t i) {
    auto v = make(Value::kInt);
    v->i = i;
    push(v);
  }
  ValuePtr top() {
    check(!stack_.empty(), "empty stack");
    return stack_.back();
  }
  ValuePtr pop() {
    auto v = top();
    stack_.pop_back();
    return v;
  }
  ValuePtr memo(uint32_t k) {
    auto it = memo_.find(k);
    check(it != memo_.end(), "unknown memo key");
    return it->second;
  }
  std::vector<ValuePtr> pop_to_mark() {
    std::vector<ValuePtr> out;
    while (top()->kind != Value::kMark) out.insert(out.begin(), pop());
    pop();
    return out;
  }

  ValuePtr load_storage(const ValuePtr& pid) {
    check(pid->kind == Value::kTuple && pid->items.size() >= 5 && pid->items[0]->s == "storage" &&
              pid->items[1]->kind == Value::kGlobal,
          "unexpected persistent id");
    const std::string& type = pid->items[1]->s;
    const std::string& key = pid->items[2]->s;
    const int64_t numel = pid->items[4]->i;
    static const std::map<std::string, c10::ScalarType> kTypes = {
        {"torch.FloatStorage", c10::kFloat}, {"torch.DoubleStorage", c10::kDouble},
        {"torch.HalfStorage", c10::kHalf},   {"torch.BFloat16Storage", c10::kBFloat16},
        {"torch.LongStorage", c10::kLong},   {"torch.IntStorage", c10::kInt},
        {"torch.ShortStorage", c10::kShort}, {"torch.CharStorage", c10::kChar},
        {"torch.ByteStorage", c10::kByte},   {"torch.BoolStorage", c10::kBool}};
    auto t = kTypes.find(type);
    DTCL_CHECK(t != kTypes.end(), ErrorKind::kData, path_, "unsupported storage type ", type);
    auto cached = storages_.find(key);
    if (cached != storages_.end()) return cached->second;
    auto [ptr, size] = reader_.getRecord("data/" + key);
    auto v = make(Value::kStorage);
    v->s = key;
    const int64_t elem = static_cast<int64_t>(c10::elementSize(t->second));
    check(numel >= 0 && numel <= static_cast<int64_t>(size) / elem, "storage record too short");
    v->tensor = torch::empty({numel}, torch::TensorOptions().dtype(t->second));
    // An empty storage has no buffer: memcpy must not see its null pointer.
    if (numel > 0) std::memcpy(v->tensor.data_ptr(), ptr.get(), static_cast<size_t>(numel * elem));
    storages_[key] = v;
    return v;
  }

  std::vector<int64_t> ints(const ValuePtr& t) {
    std::vector<int64_t> out;
    for (const auto& x : t->items) out.push_back(x->i);
    return out;
  }

  ValuePtr reduce(const ValuePtr& fn, const ValuePtr& args) {
    check(fn->kind == Value::kGlobal, "REDUCE of a non-global");
    if (fn->s == "collections.OrderedDict") return make(Value::kDict);
    if (fn->s == "torch._utils._rebuild_tensor_v2") {
      check(args->items.size() >= 4 && args->items[0]->kind == Value::kStorage, "bad tensor");
      auto v = make(Value::kTensor);
      v->s = args->items[0]->s;  // its storage's record, data/<key>
      v->tensor =
          args->items[0]
              ->tensor.as_strided(ints(args->items[2]), ints(args->items[3]), args->items[1]->i)
              .clone();
      return v;
    }
    if (fn->s == "torch._utils._rebuild_parameter") {
      check(!args->items.empty() && args->items[0]->kind == Value::kTensor, "bad parameter");
      return args->items[0];
    }
    if (fn->s == "torch.jit._pickle.restore_type_tag") {
      // (value, "Dict[str, Tensor]"): the value itself.
      check(!args->items.empty(), "bad type tag");
      return args->items[0];
    }
    DTCL_FAIL(ErrorKind::kData, path_, "pickle REDUCE of '", fn->s,
              "' is not part of a state dict");
  }

  std::string path_;
  caffe2::serialize::PyTorchStreamReader& reader_;
  std::vector<char> data_;
  size_t pos_ = 0;
  std::vector<ValuePtr> stack_;
  std::map<uint32_t, ValuePtr> memo_;
  std::map<std::string, ValuePtr> storages_;
};

/// Throws naming the damaged entries of `path` and the state dict keys
/// whose storage they hold (from `root`, the dict as unpickled, if any).
[[noreturn]] void fail_damaged(const std::string& path, const std::vector<io::ZipDamage>& damaged,
                               const ValuePtr& root) {
  std::map<std::string, std::string> keys_of_storage;
  // The dict's tensors, and those of dicts nested in it (an mmcv
  // checkpoint's "state_dict"), keyed by the storage record they use.
  std::function<void(const ValuePtr&, const std::string&)> walk = [&](const ValuePtr& d,
                                                                      const std::string& prefix) {
    for (const auto& [k, v] : d->dict) {
      if (k->kind != Value::kStr) continue;
      if (v->kind == Value::kDict && prefix.empty()) walk(v, k->s + ".");
      if (v->kind != Value::kTensor) continue;
      std::string& names = keys_of_storage[v->s];
      names += (names.empty() ? "tensor '" : ", '") + prefix + k->s + "'";
    }
  };
  if (root && root->kind == Value::kDict) walk(root, "");
  auto holds = [&](const io::ZipDamage& d) -> std::string {
    const std::string& e = d.entry;
    if (e.size() >= 8 && e.compare(e.size() - 8, 8, "data.pkl") == 0) {
      return "the pickled dict: key names and tensor layouts";
    }
    const size_t at = e.rfind("/data/");
    if (at == std::string::npos) return "";
    auto it = keys_of_storage.find(e.substr(at + 6));
    return it == keys_of_storage.end() ? "" : it->second;
  };
  DTCL_FAIL(ErrorKind::kData, path, "damaged file: ", io::describe_zip_damage(damaged, holds));
}

}  // namespace

std::map<std::string, torch::Tensor> read_state_dict(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    DTCL_CHECK(probe.good(), ErrorKind::kIo, path, "cannot open the state dict file");
    char magic[2] = {0, 0};
    probe.read(magic, 2);
    // Files of PyTorch < 1.6 (and torchvision's 2017 uploads) are a raw
    // pickle stream, not a zip.
    DTCL_CHECK(magic[0] == 'P' && magic[1] == 'K', ErrorKind::kData, path,
               "not a zip-format torch.save file (legacy format: re-save it with "
               "torch.save(torch.load(f), f) in PyTorch >= 1.6)");
  }
  // libtorch's reader does not check the entries' CRC-32s: a flipped bit
  // in a downloaded file would load silently.
  const std::vector<io::ZipDamage> damaged = io::check_zip(path);
  std::unique_ptr<caffe2::serialize::PyTorchStreamReader> reader;
  ValuePtr root;
  try {
    reader = std::make_unique<caffe2::serialize::PyTorchStreamReader>(path);
    root = StateDictUnpickler(path, *reader).run();
  } catch (const c10::Error& e) {
    if (damaged.empty()) {
      DTCL_FAIL(ErrorKind::kData, path,
                "cannot read the torch.save archive: ", e.what_without_backtrace());
    }
  } catch (const std::exception&) {
    if (damaged.empty()) throw;
  }
  if (!damaged.empty()) fail_damaged(path, damaged, root);
  DTCL_CHECK(root && root->kind == Value::kDict, ErrorKind::kData, path,
             "expected a dict of tensors (a state_dict)");
  // mmcv / mmdet3d checkpoints: {"meta": {...}, "state_dict": {...},
  // "optimizer": {...}}; only the state dict is read.
  ValuePtr nested;
  for (const auto& [k, v] : root->dict) {
    if (k->kind == Value::kStr && k->s == "state_dict" && v->kind == Value::kDict) nested = v;
  }
  if (nested) root = nested;
  std::map<std::string, torch::Tensor> out;
  for (const auto& [k, v] : root->dict) {
    DTCL_CHECK(k->kind == Value::kStr && v->kind == Value::kTensor, ErrorKind::kData, path,
               "expected string keys and tensor values in the state dict");
    out.emplace(k->s, v->tensor);
  }
  return out;
}

LoadReport load_state_dict_file(torch::nn::Module& module, const std::string& path,
                                const std::vector<std::string>& ignore_prefixes) {
  auto file = read_state_dict(path);
  std::map<std::string, torch::Tensor> targets;
  for (const auto& p : module.named_parameters()) targets.emplace(p.key(), p.value());
  for (const auto& b : module.named_buffers()) targets.emplace(b.key(), b.value());
  LoadReport report;
  torch::NoGradGuard no_grad;
  for (auto& [key, src] : file) {
    bool ignored = false;
    for (const auto& pre : ignore_prefixes) ignored |= key.rfind(pre, 0) == 0;
    if (ignored) {
      report.skipped.push_back(key);
      continue;
    }
    auto it = targets.find(key);
    DTCL_CHECK(it != targets.end(), ErrorKind::kData, path, "unexpected key ", key,
               " (no such parameter or buffer in the model)");
    auto& dst = it->second;
    DTCL_CHECK(dst.sizes() == src.sizes(), ErrorKind::kData, path, "shape mismatch for ", key,
               ": model ", dst.sizes(), ", file ", src.sizes());
    dst.copy_(src.to(dst.device(), dst.scalar_type()));
    targets.erase(it);
    ++report.loaded;
  }
  DTCL_CHECK(targets.empty(), ErrorKind::kData, path, "missing key ",
             targets.empty() ? std::string() : targets.begin()->first, " (and ",
             targets.empty() ? 0 : targets.size() - 1, " more)");
  return report;
}

}  // namespace dtcl::models
