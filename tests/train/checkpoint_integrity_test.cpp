// Checkpoints prove their integrity: a byte flipped in a zip header, in a
// tensor or in the JSON record is refused naming the file and the entry
// (and the tensor); the payload record names a tensor whose bytes differ;
// `--resume auto` (CheckpointManager::latest_intact) skips damaged newest
// checkpoints; a write cut short by a file-size limit (a full disk) is an
// error naming the path and leaves the previous checkpoint the one resumed.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/crc32.h"
#include "core/io/zip_check.h"
#include "test_paths.h"
#include "train/checkpoint.h"
#include "train/checkpoint_integrity.h"

namespace dtcl::train {
namespace {

namespace fs = std::filesystem;

/// Linear(16, 8): a 512-byte weight filled with 0.5 and a 32-byte bias,
/// after one AdamW step (so the optimiser state is saved too).
struct Trained {
  torch::nn::Linear model{16, 8};
  std::unique_ptr<torch::optim::AdamW> opt;
  Trained() {
    torch::NoGradGuard ng;
    model->weight.fill_(0.5f);
    model->bias.fill_(-0.25f);
    opt = std::make_unique<torch::optim::AdamW>(model->parameters(),
                                                torch::optim::AdamWOptions(1e-2));
  }
  void step() {
    opt->zero_grad();
    model->forward(torch::ones({2, 16})).sum().backward();
    opt->step();
  }
};

/// Saves `t` after one more step.
std::string save_trained(Trained& t, const std::string& path) {
  t.step();
  CheckpointMeta meta;
  meta.iter = 1;
  meta.config_hash = "cfg-hash-0123";
  save_checkpoint(path, *t.model, t.opt.get(), meta);
  return path;
}

void flip_byte(const std::string& path, uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x10);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
}

uint64_t data_offset(const std::string& path, const io::ZipEntry& e) {
  const std::string bytes = io::read_file(path);
  const auto* h = reinterpret_cast<const unsigned char*>(bytes.data() + e.header_offset);
  return e.header_offset + 30 + (h[26] | h[27] << 8) + (h[28] | h[29] << 8);
}

/// The zip entry holding exactly the bytes of `t`.
io::ZipEntry entry_holding(const std::string& path, const torch::Tensor& t) {
  const std::string bytes = io::read_file(path);
  const torch::Tensor c = t.detach().contiguous();
  for (const auto& e : io::read_zip_directory(path)) {
    if (e.size != c.nbytes()) continue;
    if (std::memcmp(bytes.data() + data_offset(path, e), c.data_ptr(), c.nbytes()) == 0) return e;
  }
  ADD_FAILURE() << "no entry holds the tensor";
  return {};
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

bool has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

TEST(CheckpointIntegrity, IntactCheckpointCarriesAPayloadRecord) {
  const std::string dir = test::make_temp_dir("ckpti_ok");
  Trained fresh;
  const std::string path = dir + "/a.ckpt";
  save_checkpoint(path, *fresh.model, fresh.opt.get(), CheckpointMeta{});
  EXPECT_TRUE(io::check_zip(path).empty());
  EXPECT_EQ(checkpoint_damage(path), "");
  const CheckpointMeta meta = read_checkpoint_meta(path);
  ASSERT_TRUE(meta.payload.is_object());
  EXPECT_EQ(meta.payload["algorithm"], "crc32");
  // weight, bias and the RNG state (no optimiser state before a step).
  const auto& per = meta.payload["tensors"];
  EXPECT_EQ(per.size(), 3u) << per.dump();
  // 128 floats of 0.5 (0x3f000000, little endian "00 00 00 3f").
  std::string weight_bytes;
  for (int i = 0; i < 128; ++i) weight_bytes += std::string("\x00\x00\x00\x3f", 4);
  char want[16];
  std::snprintf(want, sizeof(want), "%08x", io::crc32(weight_bytes.data(), weight_bytes.size()));
  EXPECT_EQ(per["weight"], want);
  EXPECT_TRUE(per.contains("rng_cpu"));
  // After a step AdamW's step / exp_avg / exp_avg_sq of both parameters too.
  Trained t;
  const std::string stepped = save_trained(t, dir + "/b.ckpt");
  const CheckpointMeta meta2 = read_checkpoint_meta(stepped);
  const auto& per2 = meta2.payload["tensors"];
  EXPECT_EQ(per2.size(), 3u + 6u) << per2.dump();
  EXPECT_TRUE(per2.contains("optimizer:weight.exp_avg"));
  Trained other;
  EXPECT_NO_THROW(load_checkpoint(stepped, *other.model, other.opt.get()));
  EXPECT_TRUE(torch::equal(other.model->weight, t.model->weight));
}

TEST(CheckpointIntegrity, FlippedTensorByteNamesTheEntryAndTheTensor) {
  const std::string dir = test::make_temp_dir("ckpti_tensor");
  Trained t;
  const std::string path = save_trained(t, dir + "/a.ckpt");
  const io::ZipEntry e = entry_holding(path, t.model->weight);
  ASSERT_FALSE(e.name.empty());
  flip_byte(path, data_offset(path, e) + 100);
  Trained other;
  const std::string err = error_of([&] { load_checkpoint(path, *other.model, other.opt.get()); });
  EXPECT_TRUE(
      has(err, path + ": damaged checkpoint: entry '" + e.name + "' (tensor 'weight'): CRC-32 0x"))
      << err;
  EXPECT_TRUE(has(err, ", stored 0x")) << err;
  // Nothing was copied into the model.
  EXPECT_TRUE(torch::equal(other.model->weight, torch::full({8, 16}, 0.5f)));
  // The eval / infer path (no optimiser) refuses it the same way.
  EXPECT_TRUE(has(error_of([&] { load_checkpoint(path, *other.model, nullptr, false); }),
                  "(tensor 'weight')"));
}

TEST(CheckpointIntegrity, FlippedJsonRecordByteNamesThePickledRecord) {
  const std::string dir = test::make_temp_dir("ckpti_json");
  Trained t;
  const std::string path = save_trained(t, dir + "/a.ckpt");
  const std::string bytes = io::read_file(path);
  const size_t at = bytes.find("cfg-hash-0123");
  ASSERT_NE(at, std::string::npos);
  flip_byte(path, at + 4);
  std::string pkl;
  for (const auto& e : io::read_zip_directory(path)) {
    if (e.name.size() > 9 && e.name.compare(e.name.size() - 9, 9, "/data.pkl") == 0) pkl = e.name;
  }
  ASSERT_FALSE(pkl.empty());
  const std::string err = error_of([&] { read_checkpoint_meta(path); });
  EXPECT_TRUE(has(err, path + ": damaged checkpoint: entry '" + pkl +
                           "' (the pickled record: tensor names and the JSON metadata): CRC-32 0x"))
      << err;
}

/// Offset of the central directory header of entry `name`.
uint64_t central_header(const std::string& path, const std::string& name) {
  const std::string bytes = io::read_file(path);
  for (size_t at = bytes.rfind(name); at != std::string::npos && at >= 46;
       at = bytes.rfind(name, at - 1)) {
    const size_t h = at - 46;
    const auto* u = reinterpret_cast<const unsigned char*>(bytes.data() + h);
    if (bytes.compare(h, 4, "PK\x01\x02") == 0 &&
        static_cast<size_t>(u[28] | u[29] << 8) == name.size()) {
      return h;
    }
  }
  ADD_FAILURE() << "no central header for " << name;
  return 0;
}

TEST(CheckpointIntegrity, FlippedZipHeaderByteNamesTheEntry) {
  const std::string dir = test::make_temp_dir("ckpti_header");
  Trained t;
  // A byte of the local header's file name.
  const std::string name = save_trained(t, dir + "/name.ckpt");
  const io::ZipEntry n = entry_holding(name, t.model->bias);
  flip_byte(name, n.header_offset + 30 + 2);
  std::string err = error_of([&] { load_checkpoint(name, *t.model, t.opt.get()); });
  EXPECT_TRUE(
      has(err, name + ": damaged checkpoint: entry '" + n.name + "': local header names it '"))
      << err;

  // The CRC-32 in the data descriptor libtorch writes after each entry.
  const std::string desc = save_trained(t, dir + "/desc.ckpt");
  const io::ZipEntry d = entry_holding(desc, t.model->bias);
  flip_byte(desc, data_offset(desc, d) + d.size + 4);
  err = error_of([&] { load_checkpoint(desc, *t.model, t.opt.get()); });
  EXPECT_TRUE(
      has(err, desc + ": damaged checkpoint: entry '" + d.name + "': data descriptor CRC-32 0x"))
      << err;

  // The CRC-32 stored in the central directory: the data no longer matches
  // it, and the (intact) data still names its tensor.
  const std::string central = save_trained(t, dir + "/central.ckpt");
  const io::ZipEntry c = entry_holding(central, t.model->bias);
  flip_byte(central, central_header(central, c.name) + 16);
  err = error_of([&] { load_checkpoint(central, *t.model, t.opt.get()); });
  EXPECT_TRUE(
      has(err, central + ": damaged checkpoint: entry '" + c.name + "' (tensor 'bias'): CRC-32 0x"))
      << err;

  // The end-of-central-directory signature: the file is not readable at all.
  const std::string end = save_trained(t, dir + "/end.ckpt");
  const auto size = fs::file_size(end);
  flip_byte(end, size - 22);
  err = error_of([&] { load_checkpoint(end, *t.model, t.opt.get()); });
  EXPECT_EQ(err, end +
                     ": not a readable checkpoint: damaged zip archive: no "
                     "end-of-central-directory record (truncated or not a zip archive)");
}

TEST(CheckpointIntegrity, DamagedOptimiserStateIsNamed) {
  const std::string dir = test::make_temp_dir("ckpti_opt");
  Trained t;
  const std::string path = save_trained(t, dir + "/a.ckpt");
  const auto* st = dynamic_cast<const torch::optim::AdamWParamState*>(
      t.opt->state().at(c10::guts::to_string(t.model->weight.unsafeGetTensorImpl())).get());
  ASSERT_NE(st, nullptr);
  const io::ZipEntry e = entry_holding(path, st->exp_avg_sq());
  flip_byte(path, data_offset(path, e) + 40);
  Trained other;
  EXPECT_TRUE(has(error_of([&] { load_checkpoint(path, *other.model, other.opt.get()); }),
                  "entry '" + e.name + "' (tensor 'optimizer:weight.exp_avg_sq'): CRC-32 0x"));
  // Without an optimiser (eval, infer) it is still refused.
  EXPECT_TRUE(
      has(error_of([&] { load_checkpoint(path, *other.model, nullptr, false); }),
          "entry '" + e.name + "' (not a model tensor: optimiser or RNG state): CRC-32 0x"));
}

TEST(CheckpointIntegrity, PayloadRecordNamesADifferingTensor) {
  // uint8 "123456789" has the CRC-32 check value.
  const auto digits = torch::arange(49, 58, torch::kUInt8);
  NamedTensors a{{"digits", digits}, {"zeros", torch::zeros({4})}};
  const nlohmann::json rec = payload_record(a);
  EXPECT_EQ(rec["tensors"]["digits"], "cbf43926");
  EXPECT_NO_THROW(verify_payload(rec, a, "x.ckpt"));
  NamedTensors b{{"digits", digits}, {"zeros", torch::tensor({0.f, 0.f, 1.f, 0.f})}};
  DTCL_EXPECT_THROW_CONTAINS(verify_payload(rec, b, "x.ckpt"),
                             "x.ckpt: damaged checkpoint: tensor 'zeros' has CRC-32 ");
  DTCL_EXPECT_THROW_WITH(verify_payload(rec, {{"extra", digits}}, "x.ckpt"),
                         "x.ckpt: damaged checkpoint: tensor 'extra' is not in the payload record");
  // The whole-payload CRC-32: both tensors' bytes in name order.
  const std::string zeros(16, '\0');
  char whole[16];
  std::snprintf(whole, sizeof(whole), "%08x", io::crc32(zeros.data(), 16, 0xCBF43926u));
  EXPECT_EQ(rec["crc32"], whole);
  nlohmann::json bad = rec;
  bad["crc32"] = "00000000";
  DTCL_EXPECT_THROW_WITH(verify_payload(bad, a, "x.ckpt"),
                         std::string("x.ckpt: damaged checkpoint: the payload's CRC-32 is ") +
                             whole + ", the record says 00000000");
  // Older checkpoints have no record: nothing to compare.
  EXPECT_NO_THROW(verify_payload(nullptr, b, "x.ckpt"));
}

TEST(CheckpointIntegrity, ResumeAutoSkipsDamagedNewestCheckpoints) {
  const std::string dir = test::make_temp_dir("ckpti_auto");
  CheckpointManager mgr(dir, 0);
  Trained t;
  t.step();
  CheckpointMeta meta;
  for (int64_t it : {1, 2, 3}) {
    meta.iter = it;
    mgr.save(*t.model, t.opt.get(), meta);
  }
  const std::string p2 = dir + "/iter_000000002.ckpt", p3 = dir + "/iter_000000003.ckpt";
  const io::ZipEntry e = entry_holding(p3, t.model->weight);
  flip_byte(p3, data_offset(p3, e) + 7);
  ASSERT_TRUE(mgr.latest_intact().has_value());
  EXPECT_EQ(*mgr.latest_intact(), p2);
  EXPECT_EQ(*mgr.latest(), p3);
  EXPECT_TRUE(has(checkpoint_damage(p3), "entry '" + e.name + "': CRC-32 0x"))
      << checkpoint_damage(p3);
  // A torn newest one is skipped the same way.
  const std::string bytes = io::read_file(p2);
  io::write_file_atomic(dir + "/iter_000000004.ckpt", bytes.substr(0, bytes.size() / 3));
  EXPECT_EQ(*mgr.latest_intact(), p2);
  // All damaged: an error naming the directory, not a silent fresh start.
  flip_byte(p2, data_offset(p2, entry_holding(p2, t.model->weight)) + 3);
  fs::remove(dir + "/iter_000000001.ckpt");
  DTCL_EXPECT_THROW_CONTAINS(mgr.latest_intact(false),
                             dir + ": resume auto: all 3 checkpoints are damaged");
  CheckpointManager empty(test::make_temp_dir("ckpti_none"), 0);
  EXPECT_FALSE(empty.latest_intact().has_value());
}

TEST(CheckpointIntegrity, WriteCutShortByAFileSizeLimitKeepsThePreviousCheckpoint) {
  const std::string dir = test::make_temp_dir("ckpti_full");
  CheckpointManager mgr(dir, 1);  // keep_last 1: a failed save must not prune the old one
  Trained t;
  t.step();
  CheckpointMeta meta;
  meta.iter = 1;
  const std::string first = mgr.save(*t.model, t.opt.get(), meta);
  const auto size = fs::file_size(first);
  const std::string second = dir + "/iter_000000002.ckpt";

  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // The child: a file-size limit below a checkpoint's size stands in for
    // a full disk (writes past it fail with EFBIG once SIGXFSZ is ignored).
    ::close(fds[0]);
    std::signal(SIGXFSZ, SIG_IGN);
    const rlim_t limit = static_cast<rlim_t>(size / 2);
    struct rlimit rl {
      limit, limit
    };
    ::setrlimit(RLIMIT_FSIZE, &rl);
    meta.iter = 2;
    std::string msg = "(no error)";
    try {
      mgr.save(*t.model, t.opt.get(), meta);
    } catch (const Error& e) {
      msg = std::string(error_kind_name(e.kind())) + "|" + e.what();
    }
    [[maybe_unused]] auto n = ::write(fds[1], msg.data(), msg.size());
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string msg;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof(buf))) > 0;)
    msg.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_TRUE(has(msg, "|" + second + ": ")) << msg;
  EXPECT_TRUE(has(msg, "disk full")) << msg;
  EXPECT_EQ(msg.substr(0, msg.find('|')), error_kind_name(ErrorKind::kIo)) << msg;
  // The previous checkpoint is untouched and is what --resume auto picks;
  // no partial file is left behind.
  EXPECT_FALSE(fs::exists(second));
  size_t files = 0;
  for (const auto& f : fs::directory_iterator(dir)) files += f.is_regular_file();
  EXPECT_EQ(files, 1u);
  EXPECT_EQ(fs::file_size(first), size);
  ASSERT_TRUE(mgr.latest_intact().has_value());
  EXPECT_EQ(*mgr.latest_intact(), first);
  Trained other;
  EXPECT_EQ(load_checkpoint(first, *other.model, other.opt.get()).iter, 1);
}

}  // namespace
}  // namespace dtcl::train
