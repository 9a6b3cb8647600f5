#include "prt/bundle_reader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

namespace prt {
namespace {

BundleResult fail(BundleStatus status, std::string message) { return BundleResult{status, std::move(message)}; }

std::uint32_t crc_of(const std::uint8_t* data, std::uint64_t size) {
  return std::uint32_t(crc32_z(0, data, z_size_t(size)));
}

// offset + size <= limit without overflow.
bool fits(std::uint64_t offset, std::uint64_t size, std::uint64_t limit) {
  return size <= limit && offset <= limit - size;
}

struct KnownChunk {
  std::uint32_t fourcc;
  std::uint16_t types[2];  // allowed element types (0 = unused slot)
  std::uint32_t columns;   // 0: depends on the bundle
  bool required;
};

constexpr std::uint16_t t(ElementType type) { return std::uint16_t(type); }

// INDT (1.3): 3 colours x 9 order-3 SH coefficients per texel, for one unpaged lightmap.
constexpr std::uint64_t kIndirectCoefficients = 27;
constexpr const char* kIndirectNeedsOneLightmap =
    "indirect-light transfer needs one unpaged lightmap (no pages, no representation sets)";

const KnownChunk kKnownChunks[] = {
    {chunk::metadata, {t(ElementType::text), 0}, 1, true},
    {chunk::lightmap, {t(ElementType::record), 0}, sizeof(LightmapRecord), true},
    {chunk::positions, {t(ElementType::f32), 0}, 3, true},
    {chunk::normals, {t(ElementType::f32), 0}, 3, true},
    {chunk::tangents, {t(ElementType::f32), 0}, 4, true},
    {chunk::uv0, {t(ElementType::f32), 0}, 2, true},
    {chunk::uv1, {t(ElementType::f32), 0}, 2, true},
    {chunk::indices, {t(ElementType::u32), 0}, 3, true},
    {chunk::submeshes, {t(ElementType::record), 0}, sizeof(SubmeshRecord), true},
    {chunk::materials, {t(ElementType::record), 0}, sizeof(MaterialRecord), true},
    {chunk::textures, {t(ElementType::record), 0}, sizeof(TextureRecord), false},
    {chunk::texel_data, {t(ElementType::u8), 0}, 1, false},
    {chunk::validity, {t(ElementType::u8), 0}, 1, true},
    {chunk::visibility_raw, {t(ElementType::f16), t(ElementType::f32)}, 4, false},
    {chunk::pca_mean, {t(ElementType::f32), 0}, 0, false},
    {chunk::pca_basis, {t(ElementType::f32), 0}, 0, false},
    {chunk::pca_weights, {t(ElementType::f16), 0}, 4, false},
    {chunk::vertex_pages, {t(ElementType::u16), 0}, 1, false},
    // Required exactly when the representation-sets flag is set (validate_layout).
    {chunk::representation_sets, {t(ElementType::record), 0}, sizeof(RepresentationSetRecord), false},
    {chunk::cpca_clusters, {t(ElementType::u8), 0}, 1, false},
    {chunk::vertex_visibility, {t(ElementType::f16), t(ElementType::f32)}, 4, false},
    {chunk::indirect_transfer, {t(ElementType::f16), 0}, 4, false},
    {chunk::indirect_mean, {t(ElementType::f32), 0}, 27, false},
    {chunk::indirect_basis, {t(ElementType::f32), 0}, 27, false},
    {chunk::indirect_weights, {t(ElementType::f16), 0}, 4, false},
};

const KnownChunk* known_chunk(std::uint32_t fourcc) {
  for (const KnownChunk& known : kKnownChunks)
    if (known.fourcc == fourcc) return &known;
  return nullptr;
}

bool valid_utf8(const std::uint8_t* s, std::uint64_t n);

bool all_zero(const std::uint8_t* s, std::uint64_t n) {
  std::uint8_t any = 0;
  for (std::uint64_t i = 0; i < n; ++i) any |= s[i];
  return any == 0;
}

// The deepest nesting of arrays and objects outside strings (docs/bundle-format.md caps it).
int json_nesting(const std::uint8_t* s, std::uint64_t n) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint8_t c = s[i];
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

// META: UTF-8 without a byte-order mark, a strict JSON object (nlohmann's parser: no NaN,
// no overflowing numbers, no lone surrogates), nested at most kMaxMetadataNesting deep.
BundleResult check_metadata(const std::uint8_t* s, std::uint64_t n) {
  if (n >= 3 && s[0] == 0xEF && s[1] == 0xBB && s[2] == 0xBF)
    return fail(BundleStatus::invalid_contents, "metadata starts with a byte-order mark");
  if (!valid_utf8(s, n)) return fail(BundleStatus::invalid_contents, "metadata is not valid UTF-8");
  if (json_nesting(s, n) > kMaxMetadataNesting)
    return fail(BundleStatus::invalid_contents,
                "metadata nests deeper than " + std::to_string(kMaxMetadataNesting) + " levels");
  if (!nlohmann::json::accept(s, s + n)) return fail(BundleStatus::invalid_contents, "metadata is not valid JSON");
  std::uint64_t first = 0;
  while (first < n && (s[first] == ' ' || s[first] == '\t' || s[first] == '\n' || s[first] == '\r')) ++first;
  if (first == n || s[first] != '{') return fail(BundleStatus::invalid_contents, "metadata is not a JSON object");
  return BundleResult{};
}

bool valid_utf8(const std::uint8_t* s, std::uint64_t n) {
  std::uint64_t i = 0;
  while (i < n) {
    const std::uint8_t c = s[i];
    if (c < 0x80) { ++i; continue; }
    int extra;
    std::uint32_t code;
    if ((c & 0xE0) == 0xC0) { extra = 1; code = c & 0x1F; }
    else if ((c & 0xF0) == 0xE0) { extra = 2; code = c & 0x0F; }
    else if ((c & 0xF8) == 0xF0) { extra = 3; code = c & 0x07; }
    else return false;
    if (n - i <= std::uint64_t(extra)) return false;
    for (int k = 1; k <= extra; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return false;
      code = code << 6 | (s[i + k] & 0x3F);
    }
    static constexpr std::uint32_t kMinimum[4] = {0, 0x80, 0x800, 0x10000};
    if (code < kMinimum[extra] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    i += std::uint64_t(extra) + 1;
  }
  return true;
}

// Bytes from level 0's start to the end of the last level (docs/bundle-format.md).
std::uint64_t texture_data_size(std::uint32_t width, std::uint32_t height, std::uint32_t levels) {
  std::uint64_t offset = 0, end = 0;
  for (std::uint32_t level = 0; level < levels; ++level) {
    const std::uint64_t w = std::max<std::uint64_t>(1, width >> level), h = std::max<std::uint64_t>(1, height >> level);
    end = offset + w * h * 4;
    offset = align_up(end);
  }
  return end;
}

std::uint32_t mip_level_limit(std::uint32_t width, std::uint32_t height) {
  std::uint32_t largest = std::max(width, height), levels = 0;
  while (largest) { ++levels; largest >>= 1; }
  return levels;
}

}  // namespace

const char* bundle_status_name(BundleStatus status) {
  switch (status) {
    case BundleStatus::ok: return "ok";
    case BundleStatus::io_error: return "io_error";
    case BundleStatus::not_a_bundle: return "not_a_bundle";
    case BundleStatus::unsupported_version: return "unsupported_version";
    case BundleStatus::corrupt_header: return "corrupt_header";
    case BundleStatus::corrupt_table: return "corrupt_table";
    case BundleStatus::missing_chunk: return "missing_chunk";
    case BundleStatus::bad_chunk: return "bad_chunk";
    case BundleStatus::crc_mismatch: return "crc_mismatch";
    case BundleStatus::invalid_contents: return "invalid_contents";
  }
  return "unknown";
}

std::string fourcc_name(std::uint32_t fourcc) {
  std::string name;
  bool printable = true;
  for (int i = 0; i < 4; ++i) {
    const char c = char((fourcc >> (8 * i)) & 0xFF);
    printable = printable && c >= 0x20 && c < 0x7F;
    name.push_back(c);
  }
  if (printable) return name;
  char hex[16];
  std::snprintf(hex, sizeof(hex), "0x%08x", fourcc);
  return hex;
}

std::unique_ptr<BundleReader> BundleReader::open(const std::string& path, BundleResult* result) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer (fstat then refuses it).
  const int descriptor = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (descriptor < 0) {
    *result = fail(BundleStatus::io_error, "cannot open: " + std::string(std::strerror(errno)));
    return nullptr;
  }
  struct stat status {};
  if (::fstat(descriptor, &status) != 0 || !S_ISREG(status.st_mode)) {
    ::close(descriptor);
    *result = fail(BundleStatus::io_error, "not a regular file");
    return nullptr;
  }
  const std::size_t size = std::size_t(status.st_size);
  if (size < kBundleHeaderSize) {
    ::close(descriptor);
    *result = fail(BundleStatus::not_a_bundle, "file is " + std::to_string(size) + " bytes, too small for a bundle");
    return nullptr;
  }
  void* mapping = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, descriptor, 0);
  ::close(descriptor);
  if (mapping == MAP_FAILED) {
    *result = fail(BundleStatus::io_error, "cannot map: " + std::string(std::strerror(errno)));
    return nullptr;
  }
  std::unique_ptr<BundleReader> reader(new BundleReader());
  reader->data_ = static_cast<const std::uint8_t*>(mapping);
  reader->size_ = size;
  reader->mapped_ = true;
  *result = reader->validate_layout();
  if (!*result) return nullptr;
  return reader;
}

std::unique_ptr<BundleReader> BundleReader::from_memory(const std::uint8_t* data, std::size_t size,
                                                        BundleResult* result) {
  std::unique_ptr<BundleReader> reader(new BundleReader());
  reader->data_ = data;
  reader->size_ = size;
  *result = reader->validate_layout();
  if (!*result) return nullptr;
  return reader;
}

BundleReader::~BundleReader() {
  if (mapped_ && data_) ::munmap(const_cast<std::uint8_t*>(data_), size_);
}

int BundleReader::find(std::uint32_t fourcc) const {
  for (std::size_t i = 0; i < entries_.size(); ++i)
    if (entries_[i].fourcc == fourcc) return int(i);
  return -1;
}

ChunkView BundleReader::view_of(std::size_t index) const {
  const ChunkEntry& e = entries_[index];
  ChunkView view;
  view.fourcc = e.fourcc;
  view.element_type = ElementType(e.element_type);
  view.columns = e.columns;
  view.rows = e.rows;
  view.data = data_ + e.offset;
  view.size = e.size;
  return view;
}

BundleResult BundleReader::validate_layout() {
  if (size_ < kBundleHeaderSize)
    return fail(BundleStatus::not_a_bundle, "file is " + std::to_string(size_) + " bytes, too small for a bundle");
  std::memcpy(&header_, data_, sizeof(header_));
  if (std::memcmp(header_.magic, kBundleMagic, sizeof(kBundleMagic)) != 0)
    return fail(BundleStatus::not_a_bundle, "not a PRT bundle (bad magic)");
  const std::string version = std::to_string(header_.major) + "." + std::to_string(header_.minor);
  if (header_.major > kBundleVersionMajor)
    return fail(BundleStatus::unsupported_version, "format version " + version + " is newer than this reader (" +
                                                       std::to_string(kBundleVersionMajor) + "." +
                                                       std::to_string(kBundleVersionMinor) + ")");
  if (header_.major == 0) return fail(BundleStatus::unsupported_version, "format version " + version + " is not supported");
  std::uint8_t header_bytes[kBundleHeaderSize];
  std::memcpy(header_bytes, data_, kBundleHeaderSize);
  std::memset(header_bytes + offsetof(BundleHeader, header_crc), 0, sizeof(std::uint32_t));
  if (crc_of(header_bytes, kBundleHeaderSize) != header_.header_crc)
    return fail(BundleStatus::corrupt_header, "header CRC mismatch (corrupt header)");
  if (!all_zero(header_.reserved, sizeof(header_.reserved)))
    return fail(BundleStatus::corrupt_header, "header reserved bytes are not zero");
  if (header_.flags & kRequiredFlagsMask & ~kKnownRequiredFlags)
    return fail(BundleStatus::unsupported_version, "bundle requires features this reader does not know (flags)");
  if ((header_.flags & kFlagPagedLightmap) && (header_.flags & kFlagRepresentationSets))
    return fail(BundleStatus::corrupt_header, "the paged-lightmap and representation-sets flags are exclusive");
  if (header_.header_size < kBundleHeaderSize)
    return fail(BundleStatus::corrupt_header, "header size " + std::to_string(header_.header_size) + " is below 64");
  if (header_.file_size != size_)
    return fail(BundleStatus::corrupt_header, "file is " + std::to_string(size_) + " bytes but its header says " +
                                                  std::to_string(header_.file_size) + " (truncated or padded)");
  if (header_.chunk_count > kMaxChunks)
    return fail(BundleStatus::corrupt_table, "chunk count " + std::to_string(header_.chunk_count) + " exceeds 4096");
  if (header_.chunk_table_offset % kChunkAlignment || header_.chunk_table_offset < header_.header_size)
    return fail(BundleStatus::corrupt_table, "chunk table offset is misaligned or inside the header");
  const std::uint64_t table_size = std::uint64_t(header_.chunk_count) * kChunkEntrySize;
  if (!fits(header_.chunk_table_offset, table_size, size_))
    return fail(BundleStatus::corrupt_table, "chunk table extends past the end of the file");
  const std::uint8_t* table = data_ + header_.chunk_table_offset;
  if (crc_of(table, table_size) != header_.chunk_table_crc)
    return fail(BundleStatus::corrupt_table, "chunk table CRC mismatch (corrupt table)");

  entries_.resize(header_.chunk_count);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> spans;
  spans.emplace_back(0, header_.chunk_table_offset + table_size);
  for (std::uint32_t i = 0; i < header_.chunk_count; ++i) {
    ChunkEntry& e = entries_[i];
    std::memcpy(&e, table + std::uint64_t(i) * kChunkEntrySize, sizeof(e));
    const std::string name = "chunk " + fourcc_name(e.fourcc);
    if (e.reserved0 != 0 || e.reserved1 != 0) return fail(BundleStatus::corrupt_table, name + " reserved fields are not zero");
    if (e.offset % kChunkAlignment) return fail(BundleStatus::corrupt_table, name + " offset is not a multiple of 64");
    if (!fits(e.offset, e.size, size_)) return fail(BundleStatus::corrupt_table, name + " extends past the end of the file");
    const std::size_t element = element_size(e.element_type);
    const KnownChunk* known = known_chunk(e.fourcc);
    if (element == 0) {
      if (known) return fail(BundleStatus::bad_chunk, name + " has unknown element type " + std::to_string(e.element_type));
    } else {
      std::uint64_t elements = 0, bytes = 0;
      if (__builtin_mul_overflow(e.rows, std::uint64_t(e.columns), &elements) ||
          __builtin_mul_overflow(elements, std::uint64_t(element), &bytes) || bytes != e.size)
        return fail(BundleStatus::corrupt_table, name + " size does not match rows x columns x element size");
    }
    if (known) {
      if (e.element_type != known->types[0] && (known->types[1] == 0 || e.element_type != known->types[1]))
        return fail(BundleStatus::bad_chunk, name + " has the wrong element type " + std::to_string(e.element_type));
      if (known->columns != 0 && e.columns != known->columns)
        return fail(BundleStatus::bad_chunk, name + " has " + std::to_string(e.columns) + " columns, expected " +
                                                 std::to_string(known->columns));
    }
    spans.emplace_back(e.offset, e.offset + e.size);
  }
  std::vector<std::uint32_t> names;
  for (const ChunkEntry& e : entries_) names.push_back(e.fourcc);
  std::sort(names.begin(), names.end());
  for (std::size_t i = 1; i < names.size(); ++i)
    if (names[i] == names[i - 1]) return fail(BundleStatus::corrupt_table, "chunk " + fourcc_name(names[i]) + " appears twice");
  std::sort(spans.begin(), spans.end());
  for (std::size_t i = 1; i < spans.size(); ++i)
    if (spans[i].first < spans[i - 1].second)
      return fail(BundleStatus::corrupt_table, "chunks overlap each other or the header");
  // Gaps are alignment padding: zero, and the file ends within 64 bytes of its last chunk.
  std::uint64_t last_end = 0;
  for (std::size_t i = 0; i < spans.size(); ++i) {
    if (i > 0 && !all_zero(data_ + spans[i - 1].second, spans[i].first - spans[i - 1].second))
      return fail(BundleStatus::corrupt_table, "bytes between chunks are not zero");
    last_end = std::max(last_end, spans[i].second);
  }
  if (size_ - last_end >= kChunkAlignment)
    return fail(BundleStatus::corrupt_table, "file has " + std::to_string(size_ - last_end) + " bytes after its last chunk");
  if (!all_zero(data_ + last_end, size_ - last_end))
    return fail(BundleStatus::corrupt_table, "bytes between chunks are not zero");
  for (const KnownChunk& known : kKnownChunks)
    if (known.required && find(known.fourcc) < 0)
      return fail(BundleStatus::missing_chunk, "required chunk " + fourcc_name(known.fourcc) + " is missing");

  // REPS is required exactly when the flag is set, and belongs to such a bundle only.
  const bool sets = (header_.flags & kFlagRepresentationSets) != 0;
  if (has(chunk::representation_sets) != sets)
    return fail(BundleStatus::missing_chunk, sets ? "the representation-sets flag needs chunk REPS"
                                                  : "chunk REPS belongs to a bundle with representation sets only");

  checked_once_.reset(new std::once_flag[entries_.size()]);
  checked_.assign(entries_.size(), BundleResult{});

  // The lightmap record (and with representation sets, the REPS records) sizes everything else.
  const int lightmap_index = find(chunk::lightmap);
  if (entries_[lightmap_index].rows != 1) return fail(BundleStatus::bad_chunk, "chunk LMAP must hold exactly one record");
  ChunkView view;
  if (BundleResult r = chunk(chunk::lightmap, &view); !r) return r;
  std::memcpy(&lightmap_, view.data, sizeof(lightmap_));
  if (BundleResult r = sets ? read_representation_sets() : validate_lightmap(); !r) return r;

  const ChunkEntry& positions = entries_[find(chunk::positions)];
  vertex_count_ = positions.rows;
  triangle_count_ = entries_[find(chunk::indices)].rows;
  if (vertex_count_ == 0 || triangle_count_ == 0) return fail(BundleStatus::bad_chunk, "bundle has no vertices or triangles");
  for (std::uint32_t attribute : {chunk::normals, chunk::tangents, chunk::uv0, chunk::uv1})
    if (entries_[find(attribute)].rows != vertex_count_)
      return fail(BundleStatus::bad_chunk, "chunk " + fourcc_name(attribute) + " has a different vertex count than VPOS");
  if (entries_[find(chunk::submeshes)].rows == 0 || entries_[find(chunk::materials)].rows == 0)
    return fail(BundleStatus::bad_chunk, "bundle needs at least one submesh and one material");
  if (has(chunk::textures) != has(chunk::texel_data))
    return fail(BundleStatus::missing_chunk, "chunks TXTR and TXDT must come together");
  return sets ? validate_set_chunks() : validate_visibility();
}

// LMAP of a 1.0/1.1 bundle: one lightmap, its pages agreeing with the paged flag.
BundleResult BundleReader::validate_lightmap() {
  const bool paged = (header_.flags & kFlagPagedLightmap) != 0;
  if (paged != (lightmap_.pages > 1))
    return fail(BundleStatus::invalid_contents, paged ? "paged-lightmap flag set but chunk LMAP has one page"
                                                      : "chunk LMAP has several pages but the paged-lightmap flag is clear");
  if (lightmap_.pages > kMaxLightmapPages)
    return fail(BundleStatus::invalid_contents, "chunk LMAP has " + std::to_string(lightmap_.pages) + " pages, more than " +
                                                    std::to_string(kMaxLightmapPages));
  const int order = int(lightmap_.visibility_order);
  if (lightmap_.visibility_order < std::uint32_t(kMinVisibilityOrder) || order > kMaxVisibilityOrder)
    return fail(BundleStatus::invalid_contents, "visibility order " + std::to_string(lightmap_.visibility_order) +
                                                    " outside 2..8");
  const std::uint64_t page_texels = std::uint64_t(lightmap_.width) * lightmap_.height;
  if (page_texels == 0 || page_texels > (std::uint64_t(1) << 32))
    return fail(BundleStatus::invalid_contents, "lightmap size " + std::to_string(lightmap_.width) + "x" +
                                                    std::to_string(lightmap_.height) + " is invalid");
  return BundleResult{};
}

// VPAG, VMSK and the visibility chunks of a 1.0/1.1 bundle against its one lightmap.
BundleResult BundleReader::validate_visibility() {
  const bool paged = (header_.flags & kFlagPagedLightmap) != 0;
  const std::uint64_t page_texels = std::uint64_t(lightmap_.width) * lightmap_.height;
  const std::uint64_t texels = page_texels * page_count();  // every page, page-major (< 2^43)
  if (has(chunk::vertex_pages) != paged)
    return fail(BundleStatus::missing_chunk, paged ? "a paged lightmap needs chunk VPAG"
                                                   : "chunk VPAG belongs to a paged lightmap only");
  if (paged && entries_[find(chunk::vertex_pages)].rows != vertex_count_)
    return fail(BundleStatus::bad_chunk, "chunk VPAG has a different vertex count than VPOS");
  if (entries_[find(chunk::validity)].rows != texels)
    return fail(BundleStatus::bad_chunk, "chunk VMSK does not match the lightmap size");

  const std::uint64_t order = lightmap_.visibility_order;
  const std::uint64_t coefficients = order * order;
  const bool raw = has(chunk::visibility_raw);
  if (raw && entries_[find(chunk::visibility_raw)].rows != layer_count(coefficients) * texels)
    return fail(BundleStatus::bad_chunk, "chunk VISR does not match the lightmap size and visibility order");
  const int pca_present = int(has(chunk::pca_mean)) + int(has(chunk::pca_basis)) + int(has(chunk::pca_weights));
  if (pca_present != 0 && pca_present != 3)
    return fail(BundleStatus::missing_chunk, "PCA visibility needs all of PCAM, PCAB and PCAW");
  if (pca_present == 3) {
    const ChunkEntry& mean = entries_[find(chunk::pca_mean)];
    const ChunkEntry& basis = entries_[find(chunk::pca_basis)];
    const ChunkEntry& weights = entries_[find(chunk::pca_weights)];
    if (mean.columns != coefficients || mean.rows != 1)
      return fail(BundleStatus::bad_chunk, "chunk PCAM must be one row of order^2 values");
    if (basis.columns != coefficients || basis.rows == 0 || basis.rows > 65536)
      return fail(BundleStatus::bad_chunk, "chunk PCAB must have 1..65536 rows of order^2 values");
    if (weights.rows != layer_count(basis.rows) * texels)
      return fail(BundleStatus::bad_chunk, "chunk PCAW does not match the lightmap size and component count");
  }
  if (!raw && pca_present == 0)
    return fail(BundleStatus::missing_chunk, "bundle has neither raw (VISR) nor PCA visibility");
  return validate_indirect(paged, texels);
}

// INDT, or INDM + INDB + INDW (format 1.3), against the one unpaged lightmap.
BundleResult BundleReader::validate_indirect(bool paged, std::uint64_t texels) const {
  const int pca_present =
      int(has(chunk::indirect_mean)) + int(has(chunk::indirect_basis)) + int(has(chunk::indirect_weights));
  const bool raw = has(chunk::indirect_transfer);
  if (!raw && pca_present == 0) return BundleResult{};
  if (paged) return fail(BundleStatus::bad_chunk, kIndirectNeedsOneLightmap);
  if (pca_present != 0 && pca_present != 3)
    return fail(BundleStatus::missing_chunk, "PCA-compressed indirect light needs all of INDM, INDB and INDW");
  if (raw && pca_present == 3)
    return fail(BundleStatus::bad_chunk,
                "indirect-light transfer is stored raw (INDT) or PCA-compressed (INDM, INDB, INDW), not both");
  if (raw) {
    if (entries_[find(chunk::indirect_transfer)].rows != layer_count(kIndirectCoefficients) * texels)
      return fail(BundleStatus::bad_chunk, "chunk INDT does not match the lightmap size");
    return BundleResult{};
  }
  if (entries_[find(chunk::indirect_mean)].rows != 1)
    return fail(BundleStatus::bad_chunk, "chunk INDM must be one row of 27 values");
  const std::uint64_t components = entries_[find(chunk::indirect_basis)].rows;
  if (components < 1 || components > kIndirectCoefficients)
    return fail(BundleStatus::bad_chunk, "chunk INDB must have 1..27 rows of 27 values");
  if (entries_[find(chunk::indirect_weights)].rows != layer_count(components) * texels)
    return fail(BundleStatus::bad_chunk, "chunk INDW does not match the lightmap size and component count");
  return BundleResult{};
}

namespace {

// A REPS record on its own (docs/bundle-format.md, "Representation set record").
BundleResult check_set_record(std::size_t index, const RepresentationSetRecord& r) {
  const std::string which = "representation set " + std::to_string(index) + ": ";
  if (r.kind < std::uint32_t(RepresentationKind::raw) || r.kind > std::uint32_t(RepresentationKind::vertex))
    return fail(BundleStatus::invalid_contents, which + "kind " + std::to_string(r.kind) +
                                                    " is not 1 (raw), 2 (PCA), 3 (none), 4 (CPCA) or 5 (vertex)");
  if (r.reserved != 0) return fail(BundleStatus::invalid_contents, which + "reserved fields are not zero");
  const RepresentationKind kind = RepresentationKind(r.kind);
  if (kind == RepresentationKind::cpca && (r.clusters < 1 || r.clusters > kMaxCpcaClusters))
    return fail(BundleStatus::invalid_contents, which + std::to_string(r.clusters) + " CPCA clusters outside 1.." +
                                                    std::to_string(kMaxCpcaClusters));
  if (kind != RepresentationKind::cpca && r.clusters != 0)
    return fail(BundleStatus::invalid_contents, which + "only a CPCA set has clusters");
  if (kind == RepresentationKind::none) {
    if (r.visibility_order | r.components | r.width | r.height | r.pages)
      return fail(BundleStatus::invalid_contents, which + "a set of kind none has no order, components or texels");
    return BundleResult{};
  }
  if (kind == RepresentationKind::vertex) {  // width and height hold its first vertex and vertex count
    if (r.visibility_order < std::uint32_t(kMinVisibilityOrder) || r.visibility_order > kMaxVertexVisibilityOrder)
      return fail(BundleStatus::invalid_contents, which + "visibility order " + std::to_string(r.visibility_order) +
                                                      " outside 2.." + std::to_string(kMaxVertexVisibilityOrder) +
                                                      " for a vertex set");
    if (r.components != 0 || r.pages != 0)
      return fail(BundleStatus::invalid_contents, which + "a vertex set has no components or pages");
    if (r.height < 1) return fail(BundleStatus::invalid_contents, which + "a vertex set has at least one vertex");
    return BundleResult{};
  }
  if (r.visibility_order < std::uint32_t(kMinVisibilityOrder) || r.visibility_order > std::uint32_t(kMaxVisibilityOrder))
    return fail(BundleStatus::invalid_contents,
                which + "visibility order " + std::to_string(r.visibility_order) + " outside 2..8");
  if (kind == RepresentationKind::raw && r.components != 0)
    return fail(BundleStatus::invalid_contents, which + "only a PCA or CPCA set has components");
  if (kind != RepresentationKind::raw && (r.components < 1 || r.components > kMaxPcaSetComponents))
    return fail(BundleStatus::invalid_contents,
                which + std::to_string(r.components) + " PCA components outside 1.." + std::to_string(kMaxPcaSetComponents));
  const std::uint32_t size_limit = std::uint32_t(kMaxTextureSize);
  if (r.width < 1 || r.width > size_limit || r.height < 1 || r.height > size_limit || r.pages < 1 ||
      r.pages > kMaxLightmapPages)
    return fail(BundleStatus::invalid_contents, which + "lightmap " + std::to_string(r.width) + "x" +
                                                    std::to_string(r.height) + " x " + std::to_string(r.pages) +
                                                    " pages is invalid");
  return BundleResult{};
}

// Rows a valid set holds in each chunk. With the record limits one set holds at most
// 2048 pages x 16384^2 texels x 16 layers = 2^43 rows, and 4096 sets 2^55: no overflow.
// (A CPCA set of 256 clusters adds 256 x 64 x 64 basis rows: still far below 2^64.)
struct SetRows {
  std::uint64_t mask = 0, visibility = 0, mean = 0, basis = 0, weights = 0, clusters = 0, vertex = 0;

  SetRows& operator+=(const SetRows& o) {
    mask += o.mask, visibility += o.visibility, mean += o.mean, basis += o.basis, weights += o.weights;
    clusters += o.clusters, vertex += o.vertex;
    return *this;
  }
};

SetRows set_rows(const RepresentationSetRecord& r) {
  SetRows rows;
  if (RepresentationKind(r.kind) == RepresentationKind::none) return rows;
  if (RepresentationKind(r.kind) == RepresentationKind::vertex) {  // no texels: L(N^2) rows a vertex
    rows.vertex = layer_count(std::uint64_t(r.visibility_order) * r.visibility_order) * r.height;
    return rows;
  }
  const std::uint64_t texels = std::uint64_t(r.pages) * r.width * r.height;
  const std::uint64_t coefficients = std::uint64_t(r.visibility_order) * r.visibility_order;
  rows.mask = texels;
  if (RepresentationKind(r.kind) == RepresentationKind::raw) {
    rows.visibility = layer_count(coefficients) * texels;
  } else {  // PCA: one mean and basis; CPCA: one per cluster
    const std::uint64_t bases = RepresentationKind(r.kind) == RepresentationKind::cpca ? r.clusters : 1;
    rows.mean = bases * coefficients;
    rows.basis = bases * r.components * coefficients;
    rows.weights = layer_count(r.components) * texels;
    if (RepresentationKind(r.kind) == RepresentationKind::cpca) rows.clusters = texels;
  }
  return rows;
}

}  // namespace

// REPS (read at open, like LMAP): every record valid, each set's rows placed after the
// earlier sets', and LMAP a placeholder that names the sets' largest order.
BundleResult BundleReader::read_representation_sets() {
  const std::uint64_t count = entries_[find(chunk::representation_sets)].rows;
  if (count == 0 || count > kMaxRepresentationSets)
    return fail(BundleStatus::bad_chunk, "chunk REPS must hold 1.." + std::to_string(kMaxRepresentationSets) + " records");
  ChunkView view;
  if (BundleResult r = chunk(chunk::representation_sets, &view); !r) return r;
  std::vector<RepresentationSet> sets(count);
  SetRows before;
  std::uint32_t largest_order = 0, most_pages = 1;
  for (std::uint64_t i = 0; i < count; ++i) {
    RepresentationSet& set = sets[i];
    std::memcpy(&set.record, view.data + i * sizeof(set.record), sizeof(set.record));
    if (BundleResult r = check_set_record(std::size_t(i), set.record); !r) return r;
    set.mask_row = before.mask;
    set.visibility_row = before.visibility;
    set.pca_mean_row = before.mean;
    set.pca_basis_row = before.basis;
    set.pca_weights_row = before.weights;
    set.cluster_row = before.clusters;
    set.vertex_row = before.vertex;
    before += set_rows(set.record);
    largest_order = std::max(largest_order, set.record.visibility_order);
    most_pages = std::max(most_pages, set.record.pages);
  }
  if (lightmap_.width != 0 || lightmap_.height != 0 || lightmap_.pages != 0 || lightmap_.visibility_order != largest_order)
    return fail(BundleStatus::invalid_contents, "chunk LMAP of a bundle with representation sets must have width, height "
                                                "and pages 0 and the sets' largest order");
  sets_ = std::move(sets);
  set_pages_ = most_pages;
  return BundleResult{};
}

// VTXV (1.5): present exactly with a vertex set, its rows the vertex sets' rows; each vertex
// set's range among the bundle's vertices. (That its submeshes use only its vertices is a
// content rule of SUBM, checked with INDX.)
BundleResult BundleReader::validate_vertex_sets(std::uint64_t rows) const {
  bool vertex = false;
  for (std::size_t i = 0; i < sets_.size(); ++i) {
    const RepresentationSetRecord& r = sets_[i].record;
    if (RepresentationKind(r.kind) != RepresentationKind::vertex) continue;
    vertex = true;
    if (std::uint64_t(r.width) + r.height > vertex_count_)
      return fail(BundleStatus::invalid_contents, "representation set " + std::to_string(i) + ": vertices " +
                                                      std::to_string(r.width) + ".." +
                                                      std::to_string(std::uint64_t(r.width) + r.height - 1) +
                                                      " are not among the bundle's " + std::to_string(vertex_count_));
  }
  if (vertex && !has(chunk::vertex_visibility))
    return fail(BundleStatus::missing_chunk, "a vertex representation set needs chunk VTXV");
  if (!vertex && has(chunk::vertex_visibility))
    return fail(BundleStatus::bad_chunk, "chunk VTXV without a vertex representation set");
  if (vertex && entries_[find(chunk::vertex_visibility)].rows != rows)
    return fail(BundleStatus::bad_chunk, "chunk VTXV does not match the representation sets");
  return BundleResult{};
}

// VPAG, VMSK and the visibility chunks of a bundle with representation sets: each chunk
// present exactly when some set needs it, its rows the sum of the sets' rows.
BundleResult BundleReader::validate_set_chunks() {
  if (!has(chunk::vertex_pages))
    return fail(BundleStatus::missing_chunk, "a bundle with representation sets needs chunk VPAG");
  if (entries_[find(chunk::vertex_pages)].rows != vertex_count_)
    return fail(BundleStatus::bad_chunk, "chunk VPAG has a different vertex count than VPOS");
  SetRows total;
  bool raw = false, pca = false, cpca = false;
  for (const RepresentationSet& set : sets_) {
    total += set_rows(set.record);
    raw = raw || RepresentationKind(set.record.kind) == RepresentationKind::raw;
    cpca = cpca || RepresentationKind(set.record.kind) == RepresentationKind::cpca;
    pca = pca || RepresentationKind(set.record.kind) == RepresentationKind::pca || cpca;
  }
  if (entries_[find(chunk::validity)].rows != total.mask)
    return fail(BundleStatus::bad_chunk, "chunk VMSK does not match the lightmap size");
  if (BundleResult r = validate_vertex_sets(total.vertex); !r) return r;

  const bool has_raw = has(chunk::visibility_raw);
  if (has(chunk::indirect_transfer) || has(chunk::indirect_mean) || has(chunk::indirect_basis) ||
      has(chunk::indirect_weights))
    return fail(BundleStatus::bad_chunk, kIndirectNeedsOneLightmap);
  if (raw && !has_raw) return fail(BundleStatus::missing_chunk, "a raw representation set needs chunk VISR");
  if (has_raw && !raw) return fail(BundleStatus::bad_chunk, "chunk VISR without a raw representation set");
  if (has_raw && entries_[find(chunk::visibility_raw)].rows != total.visibility)
    return fail(BundleStatus::bad_chunk, "chunk VISR does not match the representation sets");

  const int pca_present = int(has(chunk::pca_mean)) + int(has(chunk::pca_basis)) + int(has(chunk::pca_weights));
  if (pca_present != 0 && pca_present != 3)
    return fail(BundleStatus::missing_chunk, "PCA visibility needs all of PCAM, PCAB and PCAW");
  if (pca && pca_present == 0)
    return fail(BundleStatus::missing_chunk, "a PCA representation set needs chunks PCAM, PCAB and PCAW");
  if (cpca && !has(chunk::cpca_clusters))
    return fail(BundleStatus::missing_chunk, "a CPCA representation set needs chunk CLID");
  if (!cpca && has(chunk::cpca_clusters))
    return fail(BundleStatus::bad_chunk, "chunk CLID without a CPCA representation set");
  if (pca_present == 0) return BundleResult{};
  if (!pca) return fail(BundleStatus::bad_chunk, "PCA chunks without a PCA representation set");
  const ChunkEntry& mean = entries_[find(chunk::pca_mean)];
  const ChunkEntry& basis = entries_[find(chunk::pca_basis)];
  const ChunkEntry& weights = entries_[find(chunk::pca_weights)];
  // One value per row: the sets' means and bases have different lengths (N^2 of each).
  if (mean.columns != 1)
    return fail(BundleStatus::bad_chunk, "chunk PCAM must have one column in a bundle with representation sets");
  if (basis.columns != 1)
    return fail(BundleStatus::bad_chunk, "chunk PCAB must have one column in a bundle with representation sets");
  if (mean.rows != total.mean) return fail(BundleStatus::bad_chunk, "chunk PCAM does not match the representation sets");
  if (basis.rows != total.basis) return fail(BundleStatus::bad_chunk, "chunk PCAB does not match the representation sets");
  if (weights.rows != total.weights)
    return fail(BundleStatus::bad_chunk, "chunk PCAW does not match the representation sets");
  if (cpca && entries_[find(chunk::cpca_clusters)].rows != total.clusters)
    return fail(BundleStatus::bad_chunk, "chunk CLID does not match the representation sets");
  return BundleResult{};
}

namespace {

// IEEE 754: a value is NaN or infinite exactly when its exponent bits are all ones. The
// loops accumulate instead of returning early so they vectorise (a 256 MiB chunk is read
// once, beside its CRC).
template <class Bits>
bool exponents_finite(const std::uint8_t* data, std::uint64_t count, Bits exponent) {
  Bits non_finite = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    Bits bits;
    std::memcpy(&bits, data + i * sizeof(Bits), sizeof(Bits));
    non_finite |= Bits((bits & exponent) == exponent);
  }
  return non_finite == 0;
}

bool all_finite(const std::uint8_t* data, std::uint64_t size, std::uint16_t type) {
  switch (ElementType(type)) {
    case ElementType::f16: return exponents_finite<std::uint16_t>(data, size / 2, 0x7C00u);
    case ElementType::f32: return exponents_finite<std::uint32_t>(data, size / 4, 0x7F800000u);
    case ElementType::f64: return exponents_finite<std::uint64_t>(data, size / 8, 0x7FF0000000000000ull);
    default: return true;
  }
}

}  // namespace

namespace {

// Unit normals and tangents (squared length within kUnitTolerance of 1), tangent
// handedness exactly +1 or -1, lightmap UVs inside [0, 1].
BundleResult check_vertex_attribute(std::uint32_t fourcc, const std::uint8_t* data, std::uint64_t rows) {
  const int columns = fourcc == chunk::tangents ? 4 : fourcc == chunk::normals ? 3 : 2;
  for (std::uint64_t v = 0; v < rows; ++v) {
    float x[4] = {0, 0, 0, 0};
    std::memcpy(x, data + v * std::uint64_t(columns) * sizeof(float), std::size_t(columns) * sizeof(float));
    if (fourcc == chunk::uv1) {
      if (!(x[0] >= 0.0f && x[0] <= 1.0f && x[1] >= 0.0f && x[1] <= 1.0f))
        return fail(BundleStatus::invalid_contents, "chunk VUV1 has lightmap UVs outside [0, 1]");
      continue;
    }
    const double length2 = double(x[0]) * x[0] + double(x[1]) * x[1] + double(x[2]) * x[2];
    if (!(std::fabs(length2 - 1.0) <= kUnitTolerance))
      return fail(BundleStatus::invalid_contents, fourcc == chunk::normals
                                                      ? "chunk VNRM has normals that are not unit length"
                                                      : "chunk VTAN has tangents that are not unit length");
  }
  if (fourcc == chunk::tangents)
    for (std::uint64_t v = 0; v < rows; ++v) {
      float w;
      std::memcpy(&w, data + (v * 4 + 3) * sizeof(float), sizeof(float));
      if (w != 1.0f && w != -1.0f)
        return fail(BundleStatus::invalid_contents, "chunk VTAN has a handedness other than +1 or -1");
    }
  return BundleResult{};
}

}  // namespace

BundleResult BundleReader::check_contents(std::size_t index) const {
  const ChunkEntry& e = entries_[index];
  const std::string name = "chunk " + fourcc_name(e.fourcc);
  const std::uint8_t* data = data_ + e.offset;
  if (crc_of(data, e.size) != e.crc) return fail(BundleStatus::crc_mismatch, name + " CRC mismatch (corrupt data)");

  switch (e.fourcc) {
    case chunk::metadata:
      if (BundleResult r = check_metadata(data, e.size); !r) return r;
      break;
    case chunk::indices: {
      for (std::uint64_t i = 0; i < e.rows * 3; ++i) {
        std::uint32_t value;
        std::memcpy(&value, data + 4 * i, 4);
        if (value >= vertex_count_)
          return fail(BundleStatus::invalid_contents, "index " + std::to_string(value) + " is out of range for " +
                                                          std::to_string(vertex_count_) + " vertices");
      }
      break;
    }
    case chunk::submeshes: {
      const std::uint64_t materials = entries_[find(chunk::materials)].rows;
      for (std::uint64_t i = 0; i < e.rows; ++i) {
        SubmeshRecord s;
        std::memcpy(&s, data + i * sizeof(s), sizeof(s));
        if (std::uint64_t(s.first_triangle) + s.triangle_count > triangle_count_)
          return fail(BundleStatus::invalid_contents, "submesh " + std::to_string(i) + " runs past the last triangle");
        if (s.material >= materials)
          return fail(BundleStatus::invalid_contents, "submesh " + std::to_string(i) + " uses a missing material");
        if (has_representation_sets()) {
          if (s.reserved >= sets_.size())  // 1.2: the set index
            return fail(BundleStatus::invalid_contents, "submesh " + std::to_string(i) + " names representation set " +
                                                            std::to_string(s.reserved) + ", but there are " +
                                                            std::to_string(sets_.size()));
          if (BundleResult r = check_vertex_set_indices(i, s); !r) return r;
        } else if (s.reserved != 0) {
          return fail(BundleStatus::invalid_contents, "submesh " + std::to_string(i) + " reserved field is not zero");
        }
      }
      break;
    }
    case chunk::textures: {
      const std::uint64_t texel_bytes = entries_[find(chunk::texel_data)].size;
      for (std::uint64_t i = 0; i < e.rows; ++i) {
        TextureRecord r;
        std::memcpy(&r, data + i * sizeof(r), sizeof(r));
        const std::string which = "texture " + std::to_string(i);
        if (r.format != std::uint32_t(TextureFormat::albedo_srgb8) && r.format != std::uint32_t(TextureFormat::normal_rgba8))
          return fail(BundleStatus::invalid_contents, which + " has an unknown format");
        if (r.width < 1 || r.width > std::uint32_t(kMaxTextureSize) || r.height < 1 || r.height > std::uint32_t(kMaxTextureSize))
          return fail(BundleStatus::invalid_contents, which + " has an invalid size");
        if (r.levels < 1 || r.levels > mip_level_limit(r.width, r.height))
          return fail(BundleStatus::invalid_contents, which + " has an invalid mip level count");
        if (r.data_offset % kChunkAlignment || r.data_size != texture_data_size(r.width, r.height, r.levels) ||
            !fits(r.data_offset, r.data_size, texel_bytes))
          return fail(BundleStatus::invalid_contents, which + " data range is invalid");
      }
      break;
    }
    case chunk::materials: {
      const int textures_index = find(chunk::textures);
      const std::uint64_t textures = textures_index < 0 ? 0 : entries_[textures_index].rows;
      ChunkView texture_view;
      if (textures > 0)
        if (BundleResult r = chunk(chunk::textures, &texture_view); !r) return r;
      for (std::uint64_t i = 0; i < e.rows; ++i) {
        MaterialRecord m;
        std::memcpy(&m, data + i * sizeof(m), sizeof(m));
        const std::string which = "material " + std::to_string(i);
        const float values[] = {m.albedo[0], m.albedo[1], m.albedo[2], m.albedo[3], m.uv_scale[0], m.uv_scale[1],
                                m.uv_offset[0], m.uv_offset[1], m.normal_strength};
        for (float v : values)
          if (!std::isfinite(v)) return fail(BundleStatus::invalid_contents, which + " has non-finite values");
        if (m.reserved != 0) return fail(BundleStatus::invalid_contents, which + " reserved field is not zero");
        const std::pair<std::int32_t, TextureFormat> slots[] = {{m.albedo_texture, TextureFormat::albedo_srgb8},
                                                               {m.normal_texture, TextureFormat::normal_rgba8}};
        for (const auto& [texture, format] : slots) {
          if (texture == -1) continue;
          if (texture < 0 || std::uint64_t(texture) >= textures)
            return fail(BundleStatus::invalid_contents, which + " refers to a missing texture");
          TextureRecord r;
          std::memcpy(&r, texture_view.data + std::uint64_t(texture) * sizeof(r), sizeof(r));
          if (r.format != std::uint32_t(format))
            return fail(BundleStatus::invalid_contents, which + " uses a texture of the wrong format");
        }
      }
      break;
    }
    case chunk::normals:
    case chunk::tangents:
    case chunk::uv1:
      if (!all_finite(data, e.size, e.element_type)) return fail(BundleStatus::invalid_contents, name + " has non-finite values");
      return check_vertex_attribute(e.fourcc, data, e.rows);
    case chunk::positions:
    case chunk::uv0:
    case chunk::visibility_raw:
    case chunk::pca_mean:
    case chunk::pca_basis:
    case chunk::pca_weights:
    case chunk::indirect_transfer:
    case chunk::indirect_mean:
    case chunk::indirect_basis:
    case chunk::indirect_weights:
    case chunk::vertex_visibility:
      if (!all_finite(data, e.size, e.element_type)) return fail(BundleStatus::invalid_contents, name + " has non-finite values");
      break;
    case chunk::cpca_clusters:
      // each CPCA set's slice names its own clusters only (the first set that does not is reported)
      for (const RepresentationSet& set : sets_) {
        if (RepresentationKind(set.record.kind) != RepresentationKind::cpca) continue;
        const std::uint64_t texels = std::uint64_t(set.record.pages) * set.record.width * set.record.height;
        std::uint8_t largest = 0;
        for (std::uint64_t i = 0; i < texels; ++i) largest = std::max(largest, data[set.cluster_row + i]);
        if (largest >= set.record.clusters)
          return fail(BundleStatus::invalid_contents, "chunk CLID names cluster " + std::to_string(largest) +
                                                          " of a set with " + std::to_string(set.record.clusters));
      }
      break;
    case chunk::validity:
      for (std::uint64_t i = 0; i < e.size; ++i)
        if (data[i] > 1) return fail(BundleStatus::invalid_contents, "chunk VMSK holds values other than 0 and 1");
      break;
    case chunk::vertex_pages:
      for (std::uint64_t v = 0; v < e.rows; ++v) {
        std::uint16_t page;
        std::memcpy(&page, data + 2 * v, 2);
        if (page >= page_count())
          return fail(BundleStatus::invalid_contents, "chunk VPAG names page " + std::to_string(page) + " of " +
                                                          std::to_string(page_count()));
      }
      break;
    default:
      break;
  }
  return BundleResult{};
}

// A submesh of a vertex set uses that set's vertices only: the renderer looks each vertex's
// coefficients up by its number, so an index outside the range would read past the set's rows.
BundleResult BundleReader::check_vertex_set_indices(std::uint64_t submesh, const SubmeshRecord& s) const {
  const RepresentationSetRecord& set = sets_[s.reserved].record;
  if (RepresentationKind(set.kind) != RepresentationKind::vertex || s.triangle_count == 0) return BundleResult{};
  ChunkView indices;
  if (BundleResult r = chunk(chunk::indices, &indices); !r) return r;
  const std::uint64_t first = set.width, end = first + set.height;
  for (std::uint64_t i = 3 * std::uint64_t(s.first_triangle); i < 3 * (std::uint64_t(s.first_triangle) + s.triangle_count); ++i) {
    std::uint32_t value;
    std::memcpy(&value, indices.data + 4 * i, 4);
    if (value < first || value >= end)
      return fail(BundleStatus::invalid_contents, "submesh " + std::to_string(submesh) +
                                                      " uses a vertex outside the vertices " + std::to_string(first) +
                                                      ".." + std::to_string(end - 1) + " of its vertex set");
  }
  return BundleResult{};
}

BundleResult BundleReader::chunk(std::uint32_t fourcc, ChunkView* view) const {
  const int index = find(fourcc);
  if (index < 0) return fail(BundleStatus::missing_chunk, "chunk " + fourcc_name(fourcc) + " is missing");
  std::call_once(checked_once_[index], [&] { checked_[index] = check_contents(std::size_t(index)); });
  if (!checked_[index]) return checked_[index];
  *view = view_of(std::size_t(index));
  return BundleResult{};
}

BundleResult BundleReader::validate_all() const {
  for (const ChunkEntry& e : entries_) {
    ChunkView view;
    if (BundleResult r = chunk(e.fourcc, &view); !r) return r;
  }
  return BundleResult{};
}

}  // namespace prt
