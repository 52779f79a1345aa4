// `.pth` state dicts (model.backbone.pretrained, convert-weights) are
// checked against their zip CRC-32s: a flipped byte in a tensor names the
// entry and the state-dict key, one in the pickle names the pickled dict.
// The files are written by torch::pickle_save, torch.save's format.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstring>
#include <fstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/zip_check.h"
#include "models/state_dict_io.h"
#include "test_paths.h"

namespace dtcl::models {
namespace {

std::string write_pth(const std::string& path) {
  c10::Dict<std::string, at::Tensor> d;
  d.insert("conv.weight", torch::arange(48, torch::kFloat).reshape({4, 12}));
  d.insert("conv.bias", torch::full({4}, 2.5f));
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(d));
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

uint64_t data_offset(const std::string& bytes, const io::ZipEntry& e) {
  const auto* h = reinterpret_cast<const unsigned char*>(bytes.data() + e.header_offset);
  return e.header_offset + 30 + (h[26] | h[27] << 8) + (h[28] | h[29] << 8);
}

void flip(const std::string& path, uint64_t offset) {
  std::string bytes = io::read_file(path);
  bytes[offset] = static_cast<char>(bytes[offset] ^ 0x04);
  io::write_file_atomic(path, bytes);
}

std::string error_of(const std::string& path) {
  try {
    read_state_dict(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(StateDictIntegrity, IntactFileReads) {
  const std::string path = write_pth(test::make_temp_dir("sd_ok") + "/w.pth");
  const auto sd = read_state_dict(path);
  ASSERT_EQ(sd.size(), 2u);
  EXPECT_TRUE(torch::equal(sd.at("conv.bias"), torch::full({4}, 2.5f)));
}

TEST(StateDictIntegrity, FlippedTensorByteNamesTheKey) {
  const std::string path = write_pth(test::make_temp_dir("sd_tensor") + "/w.pth");
  const std::string bytes = io::read_file(path);
  const torch::Tensor w = torch::arange(48, torch::kFloat);
  io::ZipEntry hit;
  for (const auto& e : io::read_zip_directory(path)) {
    if (e.size == 192 && std::memcmp(bytes.data() + data_offset(bytes, e), w.data_ptr(), 192) == 0)
      hit = e;
  }
  ASSERT_FALSE(hit.name.empty());
  flip(path, data_offset(bytes, hit) + 77);
  const std::string err = error_of(path);
  EXPECT_NE(
      err.find(path + ": damaged file: entry '" + hit.name + "' (tensor 'conv.weight'): CRC-32 0x"),
      std::string::npos)
      << err;
}

TEST(StateDictIntegrity, FlippedPickleByteNamesThePickledDict) {
  const std::string path = write_pth(test::make_temp_dir("sd_pkl") + "/w.pth");
  const std::string bytes = io::read_file(path);
  const size_t at = bytes.find("conv.bias");
  ASSERT_NE(at, std::string::npos);
  flip(path, at + 2);
  const std::string err = error_of(path);
  EXPECT_NE(err.find("data.pkl' (the pickled dict: key names and tensor layouts): CRC-32 0x"),
            std::string::npos)
      << err;
  EXPECT_EQ(err.rfind(path + ": damaged file: entry '", 0), 0u) << err;
}

}  // namespace
}  // namespace dtcl::models
