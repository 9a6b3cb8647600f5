// The .prtb bundle format, version 1.5: constants and record layouts.
//
// docs/bundle-format.md is the specification; this header and
// pipeline/prt/bundle/format.py are its two encodings. All fields are little-endian and
// the structs below are the exact on-disk layouts (their sizes are asserted).
#pragma once

#include <cstddef>
#include <cstdint>

#include "prt/limits.h"  // visibility orders, texture size

namespace prt {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the bundle reader maps little-endian data directly");

inline constexpr unsigned char kBundleMagic[8] = {'P', 'R', 'T', 'B', '\r', '\n', 0x1a, '\n'};
inline constexpr std::uint16_t kBundleVersionMajor = 1;
inline constexpr std::uint16_t kBundleVersionMinor = 5;
inline constexpr std::size_t kBundleHeaderSize = 64;
inline constexpr std::size_t kChunkEntrySize = 48;
inline constexpr std::uint64_t kChunkAlignment = 64;
inline constexpr std::uint32_t kMaxChunks = 4096;
inline constexpr std::uint32_t kRequiredFlagsMask = 0x0000FFFFu;  // unknown required bits: refuse
// Required flag of 1.1: the lightmap has several pages (LMAP pages > 1, VPAG present).
inline constexpr std::uint32_t kFlagPagedLightmap = 1u << 0;
// Required flag of 1.2: several lightmaps, one per representation set (REPS present);
// exclusive with the paged-lightmap flag (each set has its own pages).
inline constexpr std::uint32_t kFlagRepresentationSets = 1u << 1;
inline constexpr std::uint32_t kKnownRequiredFlags = kFlagPagedLightmap | kFlagRepresentationSets;
// Pages of a lightmap at most (a texture array of pages x layers slices; GL 4.5 guarantees 2048).
inline constexpr std::uint32_t kMaxLightmapPages = 2048;
// Records of REPS at most, and PCA components of one set at most (the renderer's limit).
inline constexpr std::uint32_t kMaxRepresentationSets = 4096;
inline constexpr std::uint32_t kMaxPcaSetComponents = 64;
// Content rules (docs/bundle-format.md): META nests arrays and objects at most this deep;
// normals and tangent xyz have a squared length within this of 1.
inline constexpr int kMaxMetadataNesting = 64;
inline constexpr double kUnitTolerance = 1e-3;

enum class ElementType : std::uint16_t {
  u8 = 1, u16 = 2, u32 = 3, i32 = 4, f16 = 5, f32 = 6, f64 = 7, text = 8, record = 9,
};

// Bytes per element, 0 for an unknown type.
constexpr std::size_t element_size(std::uint16_t type) {
  switch (type) {
    case 1: case 8: case 9: return 1;
    case 2: case 5: return 2;
    case 3: case 4: case 6: return 4;
    case 7: return 8;
    default: return 0;
  }
}

constexpr std::uint32_t make_fourcc(const char (&name)[5]) {
  return std::uint32_t(std::uint8_t(name[0])) | std::uint32_t(std::uint8_t(name[1])) << 8 |
         std::uint32_t(std::uint8_t(name[2])) << 16 | std::uint32_t(std::uint8_t(name[3])) << 24;
}

namespace chunk {
inline constexpr std::uint32_t metadata = make_fourcc("META");
inline constexpr std::uint32_t lightmap = make_fourcc("LMAP");
inline constexpr std::uint32_t positions = make_fourcc("VPOS");
inline constexpr std::uint32_t normals = make_fourcc("VNRM");
inline constexpr std::uint32_t tangents = make_fourcc("VTAN");
inline constexpr std::uint32_t uv0 = make_fourcc("VUV0");
inline constexpr std::uint32_t uv1 = make_fourcc("VUV1");
inline constexpr std::uint32_t indices = make_fourcc("INDX");
inline constexpr std::uint32_t submeshes = make_fourcc("SUBM");
inline constexpr std::uint32_t materials = make_fourcc("MATL");
inline constexpr std::uint32_t textures = make_fourcc("TXTR");
inline constexpr std::uint32_t texel_data = make_fourcc("TXDT");
inline constexpr std::uint32_t validity = make_fourcc("VMSK");
inline constexpr std::uint32_t visibility_raw = make_fourcc("VISR");
inline constexpr std::uint32_t pca_mean = make_fourcc("PCAM");
inline constexpr std::uint32_t pca_basis = make_fourcc("PCAB");
inline constexpr std::uint32_t pca_weights = make_fourcc("PCAW");
inline constexpr std::uint32_t vertex_pages = make_fourcc("VPAG");
inline constexpr std::uint32_t representation_sets = make_fourcc("REPS");
inline constexpr std::uint32_t cpca_clusters = make_fourcc("CLID");  // 1.4: a CPCA set's cluster a texel
inline constexpr std::uint32_t vertex_visibility = make_fourcc("VTXV");  // 1.5: a vertex set's coefficients a vertex
inline constexpr std::uint32_t indirect_transfer = make_fourcc("INDT");  // 1.3: bounced light, 27 float16 a texel
inline constexpr std::uint32_t indirect_mean = make_fourcc("INDM");      // 1.3: or PCA-compressed: mean,
inline constexpr std::uint32_t indirect_basis = make_fourcc("INDB");     // basis (M x 27)
inline constexpr std::uint32_t indirect_weights = make_fourcc("INDW");   // and weights (M float16 a texel)
}  // namespace chunk

struct BundleHeader {
  unsigned char magic[8];
  std::uint16_t major, minor;
  std::uint32_t flags;
  std::uint32_t header_size;
  std::uint32_t chunk_count;
  std::uint64_t chunk_table_offset;
  std::uint64_t file_size;
  std::uint32_t chunk_table_crc;
  std::uint32_t header_crc;  // CRC-32 of the 64 header bytes with this field zero
  unsigned char reserved[16];
};

struct ChunkEntry {
  std::uint32_t fourcc;
  std::uint16_t element_type;
  std::uint16_t reserved0;
  std::uint32_t columns;
  std::uint32_t crc;
  std::uint64_t rows;
  std::uint64_t offset;
  std::uint64_t size;
  std::uint64_t reserved1;
};

struct LightmapRecord {
  std::uint32_t width, height, visibility_order;
  std::uint32_t pages;  // 1.1: lightmap pages (0 in 1.0 files: one page)
};

struct SubmeshRecord {
  std::uint32_t first_triangle, triangle_count, material;
  std::uint32_t reserved;  // 1.2 with representation sets: the submesh's set index
};

enum class RepresentationKind : std::uint32_t { raw = 1, pca = 2, none = 3, cpca = 4, vertex = 5 };

// A CPCA cluster number is one byte a texel (chunk CLID).
inline constexpr std::uint32_t kMaxCpcaClusters = 256;
// A vertex set's coefficients reach the fragment shader as interpolated vertex outputs: order 6
// is 36 of the 64 components OpenGL 4.5 guarantees, beside the 16 the other attributes use.
inline constexpr std::uint32_t kMaxVertexVisibilityOrder = 6;

// One record of REPS (1.2): a lightmap of its own with raw, PCA, clustered PCA (1.4) or no
// visibility, or raw visibility a vertex of a range of the bundle's vertices (1.5).
struct RepresentationSetRecord {
  std::uint32_t kind;              // RepresentationKind
  std::uint32_t visibility_order;  // 2..8 for raw, PCA and CPCA, 2..6 for vertex, 0 for none
  std::uint32_t components;        // 1..64 for PCA and CPCA, 0 otherwise
  std::uint32_t width, height;     // 1..16384 for raw, PCA and CPCA, 0 for none; vertex: first vertex, vertex count
  std::uint32_t pages;             // 1..2048 for raw, PCA and CPCA, 0 for none and vertex
  std::uint32_t clusters;          // 1..256 for CPCA (1.4; reserved zero before), 0 otherwise
  std::uint32_t reserved;
};

struct MaterialRecord {
  float albedo[4];
  float uv_scale[2];
  float uv_offset[2];
  std::int32_t albedo_texture;  // -1: none
  std::int32_t normal_texture;  // -1: none
  float normal_strength;
  std::uint32_t reserved;
};

enum class TextureFormat : std::uint32_t { albedo_srgb8 = 1, normal_rgba8 = 2 };

struct TextureRecord {
  std::uint32_t width, height, levels, format;
  std::uint64_t data_offset;  // inside TXDT, multiple of 64
  std::uint64_t data_size;
};

static_assert(sizeof(BundleHeader) == kBundleHeaderSize);
static_assert(sizeof(ChunkEntry) == kChunkEntrySize);
static_assert(sizeof(LightmapRecord) == 16 && sizeof(SubmeshRecord) == 16);
static_assert(sizeof(MaterialRecord) == 48 && sizeof(TextureRecord) == 32);
static_assert(sizeof(RepresentationSetRecord) == 32);

// Coefficient layers of four (one RGBA texture-array slice each).
constexpr std::uint64_t layer_count(std::uint64_t coefficients) { return (coefficients + 3) / 4; }

constexpr std::uint64_t align_up(std::uint64_t value, std::uint64_t alignment = kChunkAlignment) {
  return (value + alignment - 1) / alignment * alignment;
}

}  // namespace prt
