// The bundle reader on inputs that need no writer: empty, tiny, wrong magic, newer
// major version, stale header CRC; and on small bundles written here (TestBundle) for the
// representation sets of format 1.2, one case per layout rule. Bundles of the Python
// writer are tested from pytest and fuzzed by prt_bundle_fuzz.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "prt/bundle_reader.h"

namespace prt {
namespace {

std::vector<std::uint8_t> header_only(std::uint16_t major) {
  std::vector<std::uint8_t> bytes(64, 0);
  BundleHeader h{};
  std::memcpy(h.magic, kBundleMagic, 8);
  h.major = major;
  h.header_size = 64;
  h.chunk_table_offset = 64;
  h.file_size = 64;
  h.chunk_table_crc = std::uint32_t(crc32_z(0, nullptr, 0));
  h.header_crc = std::uint32_t(crc32_z(0, reinterpret_cast<const Bytef*>(&h), sizeof(h)));
  std::memcpy(bytes.data(), &h, sizeof(h));
  return bytes;
}

BundleStatus status_of(const std::vector<std::uint8_t>& bytes) {
  BundleResult result;
  const auto reader = BundleReader::from_memory(bytes.data(), bytes.size(), &result);
  EXPECT_EQ(reader == nullptr, !result) << result.message;
  return result.status;
}

TEST(BundleReader, RefusesTinyAndForeignFiles) {
  EXPECT_EQ(status_of({}), BundleStatus::not_a_bundle);
  EXPECT_EQ(status_of(std::vector<std::uint8_t>(63, 0)), BundleStatus::not_a_bundle);
  EXPECT_EQ(status_of(std::vector<std::uint8_t>(200, 'x')), BundleStatus::not_a_bundle);
}

TEST(BundleReader, RefusesNewerMajorVersionBeforeChecksums) {
  std::vector<std::uint8_t> bytes = header_only(2);
  bytes[44] ^= 1;  // even with a stale CRC, the version is what gets reported
  BundleResult result;
  EXPECT_EQ(BundleReader::from_memory(bytes.data(), bytes.size(), &result), nullptr);
  EXPECT_EQ(result.status, BundleStatus::unsupported_version);
  EXPECT_NE(result.message.find("newer than this reader"), std::string::npos) << result.message;
}

TEST(BundleReader, ChecksHeaderCrcThenRequiredChunks) {
  std::vector<std::uint8_t> bytes = header_only(1);
  EXPECT_EQ(status_of(bytes), BundleStatus::missing_chunk);  // a valid header, an empty table
  bytes[50] ^= 1;
  EXPECT_EQ(status_of(bytes), BundleStatus::corrupt_header);
}

TEST(BundleReader, MissingFileIsAnIoError) {
  BundleResult result;
  EXPECT_EQ(BundleReader::open("/nonexistent/dir/scene.prtb", &result), nullptr);
  EXPECT_EQ(result.status, BundleStatus::io_error);
}

TEST(BundleReader, FourccNames) {
  EXPECT_EQ(fourcc_name(chunk::positions), "VPOS");
  EXPECT_EQ(fourcc_name(0x01020304u), "0x01020304");
}

// A bundle built in memory: chunks in order after a table at offset 64, each at the next
// multiple of 64, every CRC computed by bytes(). Tests edit records and rows, then write.
struct TestChunk {
  std::uint32_t fourcc;
  ElementType type;
  std::uint32_t columns;
  std::vector<std::uint8_t> data;

  std::uint64_t rows() const { return data.size() / (columns * element_size(std::uint16_t(type))); }
};

class TestBundle {
 public:
  std::uint16_t minor = 2;
  std::uint32_t flags = kFlagRepresentationSets;

  template <class T>
  void put(std::uint32_t fourcc, ElementType type, std::uint32_t columns, const std::vector<T>& values) {
    erase(fourcc);
    std::vector<std::uint8_t> data(values.size() * sizeof(T));
    if (!data.empty()) std::memcpy(data.data(), values.data(), data.size());
    chunks_.push_back(TestChunk{fourcc, type, columns, std::move(data)});
  }
  template <class Record>
  void put_records(std::uint32_t fourcc, const std::vector<Record>& records) {
    put(fourcc, ElementType::record, sizeof(Record), records);
  }
  // Zero rows (valid visibility, mask and page values) of `columns` elements.
  void put_zeros(std::uint32_t fourcc, ElementType type, std::uint32_t columns, std::uint64_t rows) {
    put(fourcc, type, columns, std::vector<std::uint8_t>(rows * columns * element_size(std::uint16_t(type)), 0));
  }
  void erase(std::uint32_t fourcc) {
    chunks_.erase(std::remove_if(chunks_.begin(), chunks_.end(), [&](const TestChunk& c) { return c.fourcc == fourcc; }),
                  chunks_.end());
  }
  TestChunk& at(std::uint32_t fourcc) {
    for (TestChunk& c : chunks_)
      if (c.fourcc == fourcc) return c;
    throw std::logic_error("no chunk " + fourcc_name(fourcc));
  }
  // Rows of the chunk, keeping its columns (new rows are zero).
  void resize(std::uint32_t fourcc, std::uint64_t rows) {
    TestChunk& c = at(fourcc);
    c.data.resize(rows * c.columns * element_size(std::uint16_t(c.type)), 0);
  }
  template <class Record>
  Record& record(std::uint32_t fourcc, std::size_t index) {
    TestChunk& c = at(fourcc);
    if ((index + 1) * sizeof(Record) > c.data.size()) throw std::logic_error("no such record");
    return reinterpret_cast<Record*>(c.data.data())[index];
  }
  RepresentationSetRecord& set(std::size_t index) { return record<RepresentationSetRecord>(chunk::representation_sets, index); }
  LightmapRecord& lightmap() { return record<LightmapRecord>(chunk::lightmap, 0); }

  std::vector<std::uint8_t> bytes() const {
    const std::uint64_t table_offset = kBundleHeaderSize;
    std::uint64_t end = table_offset + chunks_.size() * kChunkEntrySize;
    std::vector<ChunkEntry> table;
    for (const TestChunk& c : chunks_) {
      ChunkEntry e{};
      e.fourcc = c.fourcc;
      e.element_type = std::uint16_t(c.type);
      e.columns = c.columns;
      e.crc = crc(c.data.data(), c.data.size());
      e.rows = c.rows();
      e.offset = align_up(end);
      e.size = c.data.size();
      end = e.offset + e.size;
      table.push_back(e);
    }
    std::vector<std::uint8_t> out(align_up(end), 0);
    for (std::size_t i = 0; i < table.size(); ++i) {
      std::memcpy(out.data() + table_offset + i * kChunkEntrySize, &table[i], kChunkEntrySize);
      if (!chunks_[i].data.empty()) std::memcpy(out.data() + table[i].offset, chunks_[i].data.data(), table[i].size);
    }
    BundleHeader h{};
    std::memcpy(h.magic, kBundleMagic, 8);
    h.major = 1;
    h.minor = minor;
    h.flags = flags;
    h.header_size = kBundleHeaderSize;
    h.chunk_count = std::uint32_t(chunks_.size());
    h.chunk_table_offset = table_offset;
    h.file_size = out.size();
    h.chunk_table_crc = crc(out.data() + table_offset, table.size() * kChunkEntrySize);
    h.header_crc = crc(reinterpret_cast<const std::uint8_t*>(&h), sizeof(h));
    std::memcpy(out.data(), &h, sizeof(h));
    return out;
  }

 private:
  static std::uint32_t crc(const std::uint8_t* data, std::size_t size) {
    return std::uint32_t(crc32_z(0, size ? data : nullptr, size));
  }
  std::vector<TestChunk> chunks_;
};

// One triangle, one material, a submesh per set: the geometry every test bundle shares.
TestBundle geometry(std::uint32_t submeshes) {
  TestBundle b;
  const std::string meta = R"({"format": "prtb", "format_version": "1.2"})";
  b.put(chunk::metadata, ElementType::text, 1, std::vector<char>(meta.begin(), meta.end()));
  b.put(chunk::positions, ElementType::f32, 3, std::vector<float>{0, 0, 0, 1, 0, 0, 0, 0, 1});
  b.put(chunk::normals, ElementType::f32, 3, std::vector<float>{0, 1, 0, 0, 1, 0, 0, 1, 0});
  b.put(chunk::tangents, ElementType::f32, 4, std::vector<float>{1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1});
  b.put(chunk::uv0, ElementType::f32, 2, std::vector<float>{0, 0, 1, 0, 0, 1});
  b.put(chunk::uv1, ElementType::f32, 2, std::vector<float>{0, 0, 1, 0, 0, 1});
  b.put(chunk::indices, ElementType::u32, 3, std::vector<std::uint32_t>{0, 1, 2});
  std::vector<SubmeshRecord> records;
  for (std::uint32_t s = 0; s < submeshes; ++s) records.push_back({0, 1, 0, s});
  b.put_records(chunk::submeshes, records);
  b.put_records(chunk::materials, std::vector<MaterialRecord>{{{1, 1, 1, 1}, {1, 1}, {0, 0}, -1, -1, 1.0f, 0}});
  return b;
}

constexpr std::uint32_t kRaw = std::uint32_t(RepresentationKind::raw);
constexpr std::uint32_t kPca = std::uint32_t(RepresentationKind::pca);
constexpr std::uint32_t kNone = std::uint32_t(RepresentationKind::none);

// Three sets: raw order 3 on 4x4 x 1 page, PCA order 4 with 2 components on 2x2 x 2
// pages, none. Rows: VMSK 16 + 8, VISR 1 * L(9) * 16 = 48, PCAM 16, PCAB 2 * 16,
// PCAW 2 * L(2) * 4 = 8.
TestBundle three_sets() {
  TestBundle b = geometry(3);
  b.put_records(chunk::representation_sets,
                std::vector<RepresentationSetRecord>{{kRaw, 3, 0, 4, 4, 1, 0, 0},
                                                     {kPca, 4, 2, 2, 2, 2, 0, 0},
                                                     {kNone, 0, 0, 0, 0, 0, 0, 0}});
  b.put_records(chunk::lightmap, std::vector<LightmapRecord>{{0, 0, 4, 0}});
  b.put(chunk::vertex_pages, ElementType::u16, 1, std::vector<std::uint16_t>{0, 1, 1});
  b.put(chunk::validity, ElementType::u8, 1, std::vector<std::uint8_t>(24, 1));
  b.put_zeros(chunk::visibility_raw, ElementType::f16, 4, 48);
  b.put_zeros(chunk::pca_mean, ElementType::f32, 1, 16);
  b.put_zeros(chunk::pca_basis, ElementType::f32, 1, 32);
  b.put_zeros(chunk::pca_weights, ElementType::f16, 4, 8);
  return b;
}

// Set `index` becomes kind none; VMSK and LMAP follow (the other chunks are the test's).
void make_none(TestBundle& b, std::size_t index, std::uint64_t mask_rows, std::uint32_t largest_order) {
  b.set(index) = RepresentationSetRecord{kNone, 0, 0, 0, 0, 0, 0, 0};
  b.resize(chunk::validity, mask_rows);
  b.lightmap().visibility_order = largest_order;
}

std::unique_ptr<BundleReader> open_bytes(const std::vector<std::uint8_t>& bytes, BundleResult* result) {
  return BundleReader::from_memory(bytes.data(), bytes.size(), result);
}

TEST(BundleReaderSets, OpensAndPlacesEachSet) {
  const std::vector<std::uint8_t> bytes = three_sets().bytes();
  BundleResult result;
  const auto reader = open_bytes(bytes, &result);
  ASSERT_TRUE(reader) << result.message;
  ASSERT_TRUE(reader->validate_all()) << reader->validate_all().message;
  EXPECT_EQ(reader->version_minor(), 2);
  EXPECT_TRUE(reader->has_representation_sets());
  EXPECT_EQ(reader->page_count(), 2u);  // the most pages of any set
  const std::vector<RepresentationSet>& sets = reader->representation_sets();
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[0].record.kind, kRaw);
  EXPECT_EQ(sets[1].record.components, 2u);
  EXPECT_EQ(sets[1].record.pages, 2u);
  EXPECT_EQ(sets[2].record.kind, kNone);
  // mask, visibility, PCA mean, basis, weights: each after the earlier sets' rows.
  const std::uint64_t expected[3][5] = {{0, 0, 0, 0, 0}, {16, 48, 0, 0, 0}, {24, 48, 16, 32, 8}};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(sets[i].mask_row, expected[i][0]);
    EXPECT_EQ(sets[i].visibility_row, expected[i][1]);
    EXPECT_EQ(sets[i].pca_mean_row, expected[i][2]);
    EXPECT_EQ(sets[i].pca_basis_row, expected[i][3]);
    EXPECT_EQ(sets[i].pca_weights_row, expected[i][4]);
  }
}

TEST(BundleReaderSets, EverySetNoneIsABundle) {
  TestBundle b = geometry(1);
  b.put_records(chunk::representation_sets, std::vector<RepresentationSetRecord>{{kNone, 0, 0, 0, 0, 0, 0, 0}});
  b.put_records(chunk::lightmap, std::vector<LightmapRecord>{{0, 0, 0, 0}});
  b.put_zeros(chunk::vertex_pages, ElementType::u16, 1, 3);
  b.put_zeros(chunk::validity, ElementType::u8, 1, 0);
  const std::vector<std::uint8_t> bytes = b.bytes();
  BundleResult result;
  const auto reader = open_bytes(bytes, &result);
  ASSERT_TRUE(reader) << result.message;  // no VISR and no PCA chunks: unshadowed, not "neither"
  EXPECT_TRUE(reader->validate_all()) << reader->validate_all().message;
  EXPECT_EQ(reader->page_count(), 1u);
  ASSERT_EQ(reader->representation_sets().size(), 1u);
}

// The same writer without the flag: a 1.0 bundle reads as before, with no sets.
TEST(BundleReaderSets, WithoutTheFlagTheOldRulesHold) {
  TestBundle b = geometry(1);
  b.minor = 0;
  b.flags = 0;
  b.put_records(chunk::lightmap, std::vector<LightmapRecord>{{4, 4, 3, 0}});
  b.put(chunk::validity, ElementType::u8, 1, std::vector<std::uint8_t>(16, 1));
  b.put_zeros(chunk::visibility_raw, ElementType::f32, 4, 48);
  {
    const std::vector<std::uint8_t> bytes = b.bytes();
    BundleResult result;
    const auto reader = open_bytes(bytes, &result);
    ASSERT_TRUE(reader) << result.message;
    EXPECT_TRUE(reader->validate_all());
    EXPECT_FALSE(reader->has_representation_sets());
    EXPECT_TRUE(reader->representation_sets().empty());
    EXPECT_EQ(reader->page_count(), 1u);
  }
  b.record<SubmeshRecord>(chunk::submeshes, 0).reserved = 1;
  {
    const std::vector<std::uint8_t> bytes = b.bytes();
    BundleResult result;
    const auto reader = open_bytes(bytes, &result);
    ASSERT_TRUE(reader) << result.message;
    const BundleResult contents = reader->validate_all();
    EXPECT_EQ(contents.status, BundleStatus::invalid_contents);
    EXPECT_EQ(contents.message, "submesh 0 reserved field is not zero");
  }
}

struct LayoutCase {
  const char* what;
  std::function<void(TestBundle&)> mutate;
  BundleStatus status;
  std::string message;
};

void expect_refused_at_open(const std::vector<LayoutCase>& cases) {
  for (const LayoutCase& c : cases) {
    SCOPED_TRACE(c.what);
    TestBundle b = three_sets();
    c.mutate(b);
    const std::vector<std::uint8_t> bytes = b.bytes();
    BundleResult result;
    EXPECT_EQ(open_bytes(bytes, &result), nullptr);
    EXPECT_EQ(bundle_status_name(result.status), std::string(bundle_status_name(c.status)));
    EXPECT_EQ(result.message, c.message);
  }
}

TEST(BundleReaderSets, FlagsAndTheRepsChunk) {
  expect_refused_at_open({
      {"both flags", [](TestBundle& b) { b.flags |= kFlagPagedLightmap; }, BundleStatus::corrupt_header,
       "the paged-lightmap and representation-sets flags are exclusive"},
      {"flag without REPS", [](TestBundle& b) { b.erase(chunk::representation_sets); }, BundleStatus::missing_chunk,
       "the representation-sets flag needs chunk REPS"},
      {"REPS without flag", [](TestBundle& b) { b.flags = 0; }, BundleStatus::missing_chunk,
       "chunk REPS belongs to a bundle with representation sets only"},
      {"REPS of the wrong record size",
       [](TestBundle& b) { b.at(chunk::representation_sets).columns = 16; }, BundleStatus::bad_chunk,
       "chunk REPS has 16 columns, expected 32"},
      {"no records", [](TestBundle& b) { b.resize(chunk::representation_sets, 0); }, BundleStatus::bad_chunk,
       "chunk REPS must hold 1..4096 records"},
      {"4097 records", [](TestBundle& b) { b.resize(chunk::representation_sets, 4097); }, BundleStatus::bad_chunk,
       "chunk REPS must hold 1..4096 records"},
  });
}

TEST(BundleReaderSets, EachRecordOnItsOwn) {
  expect_refused_at_open({
      {"kind 0", [](TestBundle& b) { b.set(0).kind = 0; }, BundleStatus::invalid_contents,
       "representation set 0: kind 0 is not 1 (raw), 2 (PCA), 3 (none), 4 (CPCA) or 5 (vertex)"},
      {"kind 7", [](TestBundle& b) { b.set(1).kind = 7; }, BundleStatus::invalid_contents,
       "representation set 1: kind 7 is not 1 (raw), 2 (PCA), 3 (none), 4 (CPCA) or 5 (vertex)"},
      {"reserved", [](TestBundle& b) { b.set(2).reserved = 1; }, BundleStatus::invalid_contents,
       "representation set 2: reserved fields are not zero"},
      {"PCA with clusters", [](TestBundle& b) { b.set(1).clusters = 2; }, BundleStatus::invalid_contents,
       "representation set 1: only a CPCA set has clusters"},
      {"CPCA without clusters", [](TestBundle& b) { b.set(1).kind = 4; }, BundleStatus::invalid_contents,
       "representation set 1: 0 CPCA clusters outside 1..256"},
      {"CPCA with 257 clusters", [](TestBundle& b) { b.set(1).kind = 4, b.set(1).clusters = 257; },
       BundleStatus::invalid_contents, "representation set 1: 257 CPCA clusters outside 1..256"},
      {"none with texels", [](TestBundle& b) { b.set(2).width = 1; }, BundleStatus::invalid_contents,
       "representation set 2: a set of kind none has no order, components or texels"},
      {"none with an order", [](TestBundle& b) { b.set(2).visibility_order = 2; }, BundleStatus::invalid_contents,
       "representation set 2: a set of kind none has no order, components or texels"},
      {"order 1", [](TestBundle& b) { b.set(0).visibility_order = 1; }, BundleStatus::invalid_contents,
       "representation set 0: visibility order 1 outside 2..8"},
      {"order 9", [](TestBundle& b) { b.set(1).visibility_order = 9; }, BundleStatus::invalid_contents,
       "representation set 1: visibility order 9 outside 2..8"},
      {"raw with components", [](TestBundle& b) { b.set(0).components = 1; }, BundleStatus::invalid_contents,
       "representation set 0: only a PCA or CPCA set has components"},
      {"PCA without components", [](TestBundle& b) { b.set(1).components = 0; }, BundleStatus::invalid_contents,
       "representation set 1: 0 PCA components outside 1..64"},
      {"65 components", [](TestBundle& b) { b.set(1).components = 65; }, BundleStatus::invalid_contents,
       "representation set 1: 65 PCA components outside 1..64"},
      {"width 0", [](TestBundle& b) { b.set(0).width = 0; }, BundleStatus::invalid_contents,
       "representation set 0: lightmap 0x4 x 1 pages is invalid"},
      {"height 16385", [](TestBundle& b) { b.set(1).height = 16385; }, BundleStatus::invalid_contents,
       "representation set 1: lightmap 2x16385 x 2 pages is invalid"},
      {"no pages", [](TestBundle& b) { b.set(0).pages = 0; }, BundleStatus::invalid_contents,
       "representation set 0: lightmap 4x4 x 0 pages is invalid"},
      {"2049 pages", [](TestBundle& b) { b.set(1).pages = 2049; }, BundleStatus::invalid_contents,
       "representation set 1: lightmap 2x2 x 2049 pages is invalid"},
  });
}

TEST(BundleReaderSets, LightmapAndVertexPages) {
  const std::string lightmap = "chunk LMAP of a bundle with representation sets must have width, height and pages 0 "
                               "and the sets' largest order";
  expect_refused_at_open({
      {"LMAP width", [](TestBundle& b) { b.lightmap().width = 4; }, BundleStatus::invalid_contents, lightmap},
      {"LMAP pages", [](TestBundle& b) { b.lightmap().pages = 1; }, BundleStatus::invalid_contents, lightmap},
      {"LMAP order below the largest", [](TestBundle& b) { b.lightmap().visibility_order = 3; },
       BundleStatus::invalid_contents, lightmap},
      {"LMAP order 2 of sets all none", [](TestBundle& b) { make_none(b, 0, 8, 4); make_none(b, 1, 0, 2); },
       BundleStatus::invalid_contents, lightmap},
      {"no VPAG", [](TestBundle& b) { b.erase(chunk::vertex_pages); }, BundleStatus::missing_chunk,
       "a bundle with representation sets needs chunk VPAG"},
      {"VPAG short", [](TestBundle& b) { b.resize(chunk::vertex_pages, 2); }, BundleStatus::bad_chunk,
       "chunk VPAG has a different vertex count than VPOS"},
      {"VMSK short", [](TestBundle& b) { b.resize(chunk::validity, 23); }, BundleStatus::bad_chunk,
       "chunk VMSK does not match the lightmap size"},
      {"VMSK of one set", [](TestBundle& b) { b.resize(chunk::validity, 16); }, BundleStatus::bad_chunk,
       "chunk VMSK does not match the lightmap size"},
      // The largest sizes the records allow: the sums stay exact (no overflow to a match).
      {"largest set", [](TestBundle& b) { b.set(0) = {kRaw, 8, 0, 16384, 16384, 2048, 0, 0};
         b.lightmap().visibility_order = 8; }, BundleStatus::bad_chunk, "chunk VMSK does not match the lightmap size"},
  });
}

TEST(BundleReaderSets, VisibilityChunksFollowTheSets) {
  expect_refused_at_open({
      {"raw set without VISR", [](TestBundle& b) { b.erase(chunk::visibility_raw); }, BundleStatus::missing_chunk,
       "a raw representation set needs chunk VISR"},
      {"VISR without a raw set", [](TestBundle& b) { make_none(b, 0, 8, 4); }, BundleStatus::bad_chunk,
       "chunk VISR without a raw representation set"},
      {"VISR short", [](TestBundle& b) { b.resize(chunk::visibility_raw, 47); }, BundleStatus::bad_chunk,
       "chunk VISR does not match the representation sets"},
      {"VISR of order 4", [](TestBundle& b) { b.resize(chunk::visibility_raw, 64); }, BundleStatus::bad_chunk,
       "chunk VISR does not match the representation sets"},
      {"PCAB alone missing", [](TestBundle& b) { b.erase(chunk::pca_basis); }, BundleStatus::missing_chunk,
       "PCA visibility needs all of PCAM, PCAB and PCAW"},
      {"PCA set without PCA chunks",
       [](TestBundle& b) { b.erase(chunk::pca_mean); b.erase(chunk::pca_basis); b.erase(chunk::pca_weights); },
       BundleStatus::missing_chunk, "a PCA representation set needs chunks PCAM, PCAB and PCAW"},
      {"PCA chunks without a PCA set", [](TestBundle& b) { make_none(b, 1, 16, 3); }, BundleStatus::bad_chunk,
       "PCA chunks without a PCA representation set"},
      {"PCAM of one row", [](TestBundle& b) { b.at(chunk::pca_mean).columns = 16; }, BundleStatus::bad_chunk,
       "chunk PCAM must have one column in a bundle with representation sets"},
      {"PCAB of rows of N^2", [](TestBundle& b) { b.at(chunk::pca_basis).columns = 16; }, BundleStatus::bad_chunk,
       "chunk PCAB must have one column in a bundle with representation sets"},
      {"PCAM short", [](TestBundle& b) { b.resize(chunk::pca_mean, 15); }, BundleStatus::bad_chunk,
       "chunk PCAM does not match the representation sets"},
      {"PCAB short", [](TestBundle& b) { b.resize(chunk::pca_basis, 31); }, BundleStatus::bad_chunk,
       "chunk PCAB does not match the representation sets"},
      {"PCAW long", [](TestBundle& b) { b.resize(chunk::pca_weights, 9); }, BundleStatus::bad_chunk,
       "chunk PCAW does not match the representation sets"},
      {"PCAW of 2x2 x 1 page", [](TestBundle& b) { b.resize(chunk::pca_weights, 4); }, BundleStatus::bad_chunk,
       "chunk PCAW does not match the representation sets"},
  });
}

// Contents, on first access: each submesh names an existing set; VPAG stays below the
// most pages of any set.
TEST(BundleReaderSets, SubmeshSetsAndPagesOnAccess) {
  const auto contents_of = [](TestBundle b, std::uint32_t fourcc) {
    const std::vector<std::uint8_t> bytes = b.bytes();
    BundleResult result;
    const auto reader = open_bytes(bytes, &result);
    EXPECT_TRUE(reader) << result.message;
    ChunkView view;
    return reader ? reader->chunk(fourcc, &view) : result;
  };
  TestBundle b = three_sets();
  b.record<SubmeshRecord>(chunk::submeshes, 2).reserved = 3;
  BundleResult result = contents_of(b, chunk::submeshes);
  EXPECT_EQ(result.status, BundleStatus::invalid_contents);
  EXPECT_EQ(result.message, "submesh 2 names representation set 3, but there are 3");

  b = three_sets();
  b.record<std::uint16_t>(chunk::vertex_pages, 0) = 2;
  result = contents_of(b, chunk::vertex_pages);
  EXPECT_EQ(result.status, BundleStatus::invalid_contents);
  EXPECT_EQ(result.message, "chunk VPAG names page 2 of 2");
}

}  // namespace
}  // namespace prt
