// Inputs found by fuzz/state_dict_fuzz.cpp (docs/reliability.md), reduced by
// hand: each once crashed or misbehaved in the torch.save reader and must
// now give dtcl::Error naming the file.
#include <caffe2/serialize/inline_container.h>
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "models/state_dict_io.h"
#include "test_paths.h"

namespace dtcl::models {
namespace {

// A well-formed torch.save archive around `pkl` (its data.pkl), as the fuzz
// target builds one, with an empty storage record data/0 when asked.
std::string write_archive(const std::string& name, const std::string& pkl,
                          bool empty_storage = false) {
  const std::string path = test::make_temp_dir("fuzz_state_dict") + "/" + name;
  caffe2::serialize::PyTorchStreamWriter w(path);
  w.writeRecord("data.pkl", pkl.data(), pkl.size());
  if (empty_storage) w.writeRecord("data/0", "", 0);
  w.writeEndOfFile();
  return path;
}

// LONG1 with a 9-byte integer: the reader shifted a 64-bit value by 64
// (undefined behaviour, UBSan: "shift exponent 64 is too large").
TEST(StateDictFuzzRegressions, Long1WiderThan64BitsIsRefused) {
  const std::string pkl("\x80\x02\x8a\x09\x01\x02\x03\x04\x05\x06\x07\x08\x09.", 14);
  const std::string path = write_archive("long1.pth", pkl);
  DTCL_EXPECT_THROW_WITH(read_state_dict(path),
                         path + ": malformed data.pkl: LONG1 integer wider than 64 bits");
}

// An empty tensor (torch.save of OrderedDict(e=torch.empty(0)), its
// data.pkl verbatim): the reader passed the empty storage's null buffer to
// memcpy (UBSan: "null pointer passed as argument 1").
TEST(StateDictFuzzRegressions, EmptyTensorIsRead) {
  const std::string pkl(
      "\x80\x02\x63\x63\x6f\x6c\x6c\x65\x63\x74\x69\x6f\x6e\x73\x0a\x4f\x72\x64\x65\x72\x65\x64\x44"
      "\x69\x63\x74\x0a\x71\x00\x29\x52\x71\x01\x58\x01\x00\x00\x00\x65\x71\x02\x63\x74\x6f\x72\x63"
      "\x68\x2e\x5f\x75\x74\x69\x6c\x73\x0a\x5f\x72\x65\x62\x75\x69\x6c\x64\x5f\x74\x65\x6e\x73\x6f"
      "\x72\x5f\x76\x32\x0a\x71\x03\x28\x28\x58\x07\x00\x00\x00\x73\x74\x6f\x72\x61\x67\x65\x71\x04"
      "\x63\x74\x6f\x72\x63\x68\x0a\x46\x6c\x6f\x61\x74\x53\x74\x6f\x72\x61\x67\x65\x0a\x71\x05\x58"
      "\x01\x00\x00\x00\x30\x71\x06\x58\x03\x00\x00\x00\x63\x70\x75\x71\x07\x4b\x00\x74\x71\x08\x51"
      "\x4b\x00\x4b\x00\x85\x71\x09\x4b\x01\x85\x71\x0a\x89\x68\x00\x29\x52\x71\x0b\x74\x71\x0c\x52"
      "\x71\x0d\x73\x2e",
      165);
  const auto sd = read_state_dict(write_archive("empty.pth", pkl, /*empty_storage=*/true));
  ASSERT_EQ(sd.size(), 1u);
  EXPECT_EQ(sd.at("e").sizes(), torch::IntArrayRef({0}));
  EXPECT_EQ(sd.at("e").scalar_type(), torch::kFloat);
}

}  // namespace
}  // namespace dtcl::models
