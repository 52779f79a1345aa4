#include "writers/npy_writer.h"

#include <ATen/ATen.h>

#include <cstdint>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dtcl::writers {
namespace {

const char* descr(at::ScalarType s) {
  switch (s) {
    case at::kFloat: return "<f4";
    case at::kDouble: return "<f8";
    case at::kLong: return "<i8";
    case at::kInt: return "<i4";
    case at::kByte: return "|u1";
    case at::kBool: return "|b1";
    default: return nullptr;
  }
}

}  // namespace

std::string npy_bytes(const at::Tensor& tensor) {
  static_assert(sizeof(float) == 4 && sizeof(double) == 8, "npy: IEEE float sizes");
  const char* d = descr(tensor.scalar_type());
  DTCL_CHECK(d != nullptr, ErrorKind::kData, "npy", "cannot write dtype ", tensor.scalar_type());
  const at::Tensor t = tensor.detach().to(at::kCPU).contiguous();
  std::string shape = "(";
  for (int64_t i = 0; i < t.dim(); ++i) shape += std::to_string(t.size(i)) + ", ";
  if (t.dim() > 1) shape.resize(shape.size() - 2);  // "(a, b)"; a 1-tuple keeps "(a,)"
  if (t.dim() == 1) shape.resize(shape.size() - 1);
  shape += ")";
  std::string header =
      std::string("{'descr': '") + d + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // Magic (6) + version (2) + length (2) + header, padded with spaces to a
  // multiple of 64 and ended by '\n'.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  const uint16_t len = static_cast<uint16_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  out += header;
  // libtorch stores little-endian on every platform it builds for.
  out.append(static_cast<const char*>(t.data_ptr()), t.numel() * t.element_size());
  return out;
}

void write_npy(const std::string& path, const at::Tensor& t) {
  io::write_file_atomic(path, npy_bytes(t));
}

}  // namespace dtcl::writers
