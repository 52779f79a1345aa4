// Transparent huge pages for large, freshly allocated buffers.
//
// Reading a 300 MB JSON file touches ~1.3 GB of new memory (the file, the
// parser's index, tape and strings); on 4 KiB pages the page faults and TLB
// misses cost as much as the parsing. Linux backs a region marked
// MADV_HUGEPAGE with 2 MiB pages when the system's THP mode is `madvise`
// (Debian's default) or `always`.
//
//   std::vector<char> buf;  buf.reserve(n);
//   dtcl::advise_huge_pages(buf.data(), n);   // before first touching it
#pragma once

#include <cstddef>

namespace dtcl {

/// Marks the 2 MiB-aligned pages inside [p, p + bytes) MADV_HUGEPAGE. A
/// hint only: does nothing where the system does not support it, and never
/// touches memory outside the range.
void advise_huge_pages(void* p, size_t bytes);

}  // namespace dtcl
