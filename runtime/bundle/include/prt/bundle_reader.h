// Reader of .prtb bundles over a memory mapping: validates everything before exposing it.
//
// open() maps the file and checks, without touching chunk contents: magic, version
// (a newer major is refused by name), header CRC, flags, file size, the chunk table's
// bounds and CRC, every entry's alignment, bounds (overflow-safe), size = rows x columns
// x element size, no overlaps, no duplicates, the required chunks, each known chunk's
// element type and columns, and every shape relation (vertex counts agree, lightmap
// size against the mask and visibility rows, PCA shapes). The small LMAP record is read
// then, and with representation sets (1.2) the REPS records, whose kinds and sizes place
// every set's rows in VMSK, VISR, the PCA chunks and VTXV. Each chunk's CRC and contents (index
// ranges, submesh ranges and sets, texture records and references, mask values, UTF-8
// metadata) are verified on first access, once, so opening a large bundle costs
// microseconds and nothing is copied.
//
// Errors are values (BundleResult) with a message naming the problem; nothing here
// throws except std::bad_alloc. A corrupt file never makes the reader read out of
// bounds: tests/cpp/fuzz_bundle.cpp checks that under AddressSanitizer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "prt/bundle_format.h"

namespace prt {

enum class BundleStatus {
  ok,
  io_error,             // cannot open or map the file
  not_a_bundle,         // too small, bad magic
  unsupported_version,  // newer major (or major 0)
  corrupt_header,       // header CRC, flags, sizes
  corrupt_table,        // table bounds, CRC, entries
  missing_chunk,
  bad_chunk,            // wrong type/columns/shape for a known chunk
  crc_mismatch,         // chunk contents
  invalid_contents,     // values that break a rule (index out of range, ...)
};

struct BundleResult {
  BundleStatus status = BundleStatus::ok;
  std::string message;
  explicit operator bool() const { return status == BundleStatus::ok; }
};

const char* bundle_status_name(BundleStatus status);

struct ChunkView {
  std::uint32_t fourcc = 0;
  ElementType element_type = ElementType::u8;
  std::uint32_t columns = 0;
  std::uint64_t rows = 0;
  const std::uint8_t* data = nullptr;
  std::uint64_t size = 0;

  template <class T>
  const T* as() const { return reinterpret_cast<const T*>(data); }
};

// A representation set (1.2): its record and where its data starts, in rows, inside each
// chunk. A set's data follows that of the earlier sets that have data in the same chunk
// (docs/bundle-format.md), so each offset is the sum over the earlier sets of their rows
// in that chunk, also for a set with none there (it then holds zero rows from that row).
struct RepresentationSet {
  RepresentationSetRecord record{};
  std::uint64_t mask_row = 0;         // VMSK: P * W * H per set with pages
  std::uint64_t visibility_row = 0;   // VISR: P * L(N^2) * H * W per raw set
  std::uint64_t pca_mean_row = 0;     // PCAM: N^2 per PCA set, K * N^2 per CPCA set
  std::uint64_t pca_basis_row = 0;    // PCAB: M * N^2 per PCA set, K * M * N^2 per CPCA set
  std::uint64_t pca_weights_row = 0;  // PCAW: P * L(M) * H * W per PCA or CPCA set
  std::uint64_t cluster_row = 0;      // CLID: P * H * W per CPCA set
  std::uint64_t vertex_row = 0;       // VTXV: C * L(N^2) per vertex set (1.5)
};

// The four-cc as printable text ("VPOS", or hex for unprintable bytes).
std::string fourcc_name(std::uint32_t fourcc);

class BundleReader {
 public:
  // Maps and validates the layout of `path`. On failure returns null and fills `result`.
  static std::unique_ptr<BundleReader> open(const std::string& path, BundleResult* result);
  // Same over caller memory, which must outlive the reader (used by the fuzzer).
  static std::unique_ptr<BundleReader> from_memory(const std::uint8_t* data, std::size_t size, BundleResult* result);

  ~BundleReader();
  BundleReader(const BundleReader&) = delete;
  BundleReader& operator=(const BundleReader&) = delete;

  std::uint16_t version_major() const { return header_.major; }
  std::uint16_t version_minor() const { return header_.minor; }
  std::uint64_t file_size() const { return size_; }
  const std::vector<ChunkEntry>& chunks() const { return entries_; }
  bool has(std::uint32_t fourcc) const { return find(fourcc) >= 0; }

  // Lightmap record (validated at open).
  const LightmapRecord& lightmap() const { return lightmap_; }
  // Lightmap pages (1 for 1.0 files); every page is width x height texels. With
  // representation sets: the most pages of any set (1 when no set has pages), the bound
  // of VPAG.
  std::uint32_t page_count() const {
    if (has_representation_sets()) return set_pages_;
    return lightmap_.pages > 1 ? lightmap_.pages : 1;
  }
  // Representation sets (1.2, validated at open); empty without the flag.
  bool has_representation_sets() const { return !sets_.empty(); }
  const std::vector<RepresentationSet>& representation_sets() const { return sets_; }
  std::uint64_t vertex_count() const { return vertex_count_; }
  std::uint64_t triangle_count() const { return triangle_count_; }

  // A chunk's view after its CRC and content checks (first access does the work;
  // thread-safe). Unknown chunks get the CRC check only.
  BundleResult chunk(std::uint32_t fourcc, ChunkView* view) const;

  // Every chunk, every check: what `prt-cook info` and the tests use.
  BundleResult validate_all() const;

 private:
  BundleReader() = default;
  BundleResult validate_layout();
  BundleResult validate_lightmap();
  BundleResult validate_visibility();
  BundleResult validate_indirect(bool paged, std::uint64_t texels) const;
  BundleResult read_representation_sets();
  BundleResult validate_set_chunks();
  BundleResult validate_vertex_sets(std::uint64_t rows) const;
  BundleResult check_vertex_set_indices(std::uint64_t submesh, const SubmeshRecord& record) const;
  BundleResult check_contents(std::size_t index) const;
  int find(std::uint32_t fourcc) const;
  ChunkView view_of(std::size_t index) const;

  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
  BundleHeader header_{};
  std::vector<ChunkEntry> entries_;
  LightmapRecord lightmap_{};
  std::vector<RepresentationSet> sets_;
  std::uint32_t set_pages_ = 1;
  std::uint64_t vertex_count_ = 0, triangle_count_ = 0;

  // Per-chunk first-access checks.
  std::unique_ptr<std::once_flag[]> checked_once_;
  mutable std::vector<BundleResult> checked_;
};

}  // namespace prt
