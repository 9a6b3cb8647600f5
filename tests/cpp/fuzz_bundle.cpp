// Structure-aware fuzzer of the C++ bundle reader.
//
//   prt_bundle_fuzz [--cases N] [--seed S] SEED.prtb [SEED.prtb ...]
//
// Each case copies a seed bundle into a heap buffer of exactly its (mutated) size, so
// that AddressSanitizer catches any read past the end, applies one mutation, and runs
// the reader: open, validate_all and, when the bundle is accepted, every access a
// renderer would make (every chunk byte, every index into the vertex arrays, every
// submesh's triangles, every texture level, every representation set's slice of the mask
// and visibility chunks). Mutations:
//   truncate        cut the file at a random length
//   flip            flip 1-16 random bytes anywhere (CRCs left stale)
//   chunk-flip      flip bytes inside one chunk and fix its CRC (content checks run)
//   table-field     set one chunk-table field to a hostile value, fix the table CRC
//   header-field    set one header field to a hostile value, fix the header CRC
//   record-field    set one field of an LMAP/REPS/SUBM/MATL/TXTR record or an index to a
//                   hostile value (REPS: kind, order, components, size and pages near
//                   their limits), fix CRCs
//   duplicate       copy one table entry over another, fix CRCs
// Deterministic for a given --seed. Exit status 0 unless a seed is not a valid bundle;
// a crash or sanitizer report is the failure this program exists to find.
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "prt/bundle_reader.h"
#include "prt/scene_view.h"

namespace {

using Bytes = std::vector<std::uint8_t>;
using prt::BundleHeader;
using prt::ChunkEntry;

std::uint32_t crc(const std::uint8_t* data, std::size_t size) { return std::uint32_t(crc32_z(0, data, size)); }

BundleHeader header_of(const Bytes& b) {
  BundleHeader h;
  std::memcpy(&h, b.data(), sizeof(h));
  return h;
}

void fix_header_crc(Bytes& b) {
  BundleHeader h = header_of(b);
  h.header_crc = 0;
  h.header_crc = crc(reinterpret_cast<const std::uint8_t*>(&h), sizeof(h));
  std::memcpy(b.data(), &h, sizeof(h));
}

// Recompute the table CRC (and the header's) from the table as it now stands.
void fix_table_crc(Bytes& b) {
  BundleHeader h = header_of(b);
  const std::uint64_t size = std::uint64_t(h.chunk_count) * sizeof(ChunkEntry);
  if (h.chunk_table_offset + size <= b.size()) {
    h.chunk_table_crc = crc(b.data() + h.chunk_table_offset, size);
    std::memcpy(b.data(), &h, sizeof(h));
  }
  fix_header_crc(b);
}

std::vector<ChunkEntry> table_of(const Bytes& b) {
  const BundleHeader h = header_of(b);
  std::vector<ChunkEntry> table(h.chunk_count);
  std::memcpy(table.data(), b.data() + h.chunk_table_offset, table.size() * sizeof(ChunkEntry));
  return table;
}

void store_entry(Bytes& b, std::size_t index, const ChunkEntry& e) {
  std::memcpy(b.data() + header_of(b).chunk_table_offset + index * sizeof(ChunkEntry), &e, sizeof(e));
}

void fix_chunk_crc(Bytes& b, std::size_t index) {
  ChunkEntry e = table_of(b)[index];
  e.crc = crc(b.data() + e.offset, e.size);
  store_entry(b, index, e);
  fix_table_crc(b);
}

int find_chunk(const Bytes& b, std::uint32_t fourcc) {
  const std::vector<ChunkEntry> table = table_of(b);
  for (std::size_t i = 0; i < table.size(); ++i)
    if (table[i].fourcc == fourcc) return int(i);
  return -1;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::uint64_t below(std::uint64_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::uint64_t>(0, n - 1)(rng_); }

  std::uint64_t hostile(std::uint64_t typical) {
    const std::uint64_t values[] = {0, 1, 3, 4, 63, 64, 65, typical - 1, typical + 1, typical * 2,
                                    0x7FFFFFFFull, 0xFFFFFFFFull, 0x100000000ull, 0x7FFFFFFFFFFFFFFFull,
                                    0xFFFFFFFFFFFFFFFFull, 0xFFFFFFFFFFFFFFC0ull, rng_()};
    return values[below(std::size(values))];
  }

  // Applies one mutation; returns its name.
  const char* mutate(Bytes& b) {
    const std::vector<ChunkEntry> table = table_of(b);
    switch (below(7)) {
      case 0:
        b.resize(below(b.size()));
        return "truncate";
      case 1: {
        const std::uint64_t flips = 1 + below(16);
        for (std::uint64_t i = 0; i < flips; ++i) b[below(b.size())] ^= std::uint8_t(1 + below(255));
        return "flip";
      }
      case 2: {
        const std::size_t index = below(table.size());
        if (table[index].size == 0) return "chunk-flip";
        const std::uint64_t flips = 1 + below(4);
        for (std::uint64_t i = 0; i < flips; ++i)
          b[table[index].offset + below(table[index].size)] ^= std::uint8_t(1 + below(255));
        fix_chunk_crc(b, index);
        return "chunk-flip";
      }
      case 3: {
        const std::size_t index = below(table.size());
        ChunkEntry e = table[index];
        switch (below(6)) {
          case 0: e.offset = hostile(e.offset); break;
          case 1: e.size = hostile(e.size); break;
          case 2: e.rows = hostile(e.rows); break;
          case 3: e.columns = std::uint32_t(hostile(e.columns)); break;
          case 4: e.element_type = std::uint16_t(below(12)); break;
          default: e.fourcc = table[below(table.size())].fourcc; break;
        }
        store_entry(b, index, e);
        fix_table_crc(b);
        return "table-field";
      }
      case 4: {
        BundleHeader h = header_of(b);
        switch (below(6)) {
          case 0: h.chunk_count = std::uint32_t(hostile(h.chunk_count)); break;
          case 1: h.chunk_table_offset = hostile(h.chunk_table_offset); break;
          case 2: h.file_size = hostile(h.file_size); break;
          case 3: h.header_size = std::uint32_t(hostile(h.header_size)); break;
          case 4: h.major = std::uint16_t(below(4)); h.minor = std::uint16_t(below(4)); break;
          default: h.flags = std::uint32_t(rng_()); break;
        }
        std::memcpy(b.data(), &h, sizeof(h));
        fix_header_crc(b);
        return "header-field";
      }
      case 5: {
        const std::uint32_t targets[] = {prt::chunk::lightmap, prt::chunk::submeshes, prt::chunk::materials,
                                         prt::chunk::textures, prt::chunk::indices, prt::chunk::representation_sets};
        const int index = find_chunk(b, targets[below(std::size(targets))]);
        if (index < 0 || table[index].size < 4) return "record-field";
        if (table[index].fourcc == prt::chunk::representation_sets) {
          mutate_set_record(b, table[index]);
          fix_chunk_crc(b, std::size_t(index));
          return "record-field";
        }
        // Overwrite one aligned 4- or 8-byte field with a hostile value.
        const bool wide = table[index].size >= 8 && below(2) == 0;
        const std::uint64_t width = wide ? 8 : 4;
        const std::uint64_t at = table[index].offset + below(table[index].size / width) * width;
        const std::uint64_t value = hostile(0x40);
        std::memcpy(b.data() + at, &value, width);
        fix_chunk_crc(b, std::size_t(index));
        return "record-field";
      }
      default: {
        const std::size_t from = below(table.size()), to = below(table.size());
        store_entry(b, to, table[from]);
        fix_table_crc(b);
        return "duplicate";
      }
    }
  }

 private:
  // One u32 field of one REPS record (kind, order, components, size, pages, clusters, reserved):
  // kinds 0..5 and values at the edges of the order, component, cluster, size and page limits, so
  // that each record rule is crossed from both sides.
  void mutate_set_record(Bytes& b, const ChunkEntry& e) {
    const std::uint64_t records = e.size / sizeof(prt::RepresentationSetRecord);
    if (records == 0) return;
    const std::uint64_t at = e.offset + below(records) * sizeof(prt::RepresentationSetRecord) +
                             below(sizeof(prt::RepresentationSetRecord) / 4) * 4;
    const std::uint32_t edges[] = {0, 1, 2, 3, 4, 5, 7, 8, 9, 63, 64, 65, 255, 256, 257, 2047, 2048, 2049, 16383, 16384, 16385,
                                   0xFFFFFFFFu, std::uint32_t(rng_())};
    const std::uint32_t value = edges[below(std::size(edges))];
    std::memcpy(b.data() + at, &value, 4);
  }

  std::mt19937_64 rng_;
};

volatile std::uint64_t g_sink = 0;

// The bytes of rows [row, row + rows) of a chunk, which must lie inside it: a set's
// slice as the renderer uploads it.
std::uint64_t slice_sum(const prt::BundleReader& reader, std::uint32_t fourcc, std::uint64_t row, std::uint64_t rows) {
  if (rows == 0) return 0;
  prt::ChunkView view;
  if (!reader.chunk(fourcc, &view)) std::abort();  // a set with rows here needs the chunk
  if (row > view.rows || rows > view.rows - row) std::abort();  // the reader placed a slice outside its chunk
  const std::uint64_t row_bytes = std::uint64_t(view.columns) * prt::element_size(std::uint16_t(view.element_type));
  std::uint64_t sum = 0;
  for (std::uint64_t i = row * row_bytes; i < (row + rows) * row_bytes; ++i) sum += view.data[i];
  return sum;
}

// Each representation set's mask, visibility and PCA slices (their lengths derived here
// from the record, independently of the reader's offsets).
std::uint64_t consume_sets(const prt::BundleReader& reader) {
  std::uint64_t sum = 0;
  for (const prt::RepresentationSet& set : reader.representation_sets()) {
    const prt::RepresentationSetRecord& r = set.record;
    const auto kind = prt::RepresentationKind(r.kind);
    if (kind == prt::RepresentationKind::none) continue;
    const std::uint64_t coefficients = std::uint64_t(r.visibility_order) * r.visibility_order;
    if (kind == prt::RepresentationKind::vertex) {
      // the renderer reads vertex v's groups at row (v - first) L: every index of the set's
      // submeshes must fall inside its range, and the range inside VPOS
      sum += slice_sum(reader, prt::chunk::vertex_visibility, set.vertex_row, prt::layer_count(coefficients) * r.height);
      if (std::uint64_t(r.width) + r.height > reader.vertex_count()) std::abort();
      prt::ChunkView submeshes, indices;
      if (!reader.chunk(prt::chunk::submeshes, &submeshes) || !reader.chunk(prt::chunk::indices, &indices)) std::abort();
      const std::uint64_t number = std::uint64_t(&set - reader.representation_sets().data());
      for (std::uint64_t s = 0; s < submeshes.rows; ++s) {
        const prt::SubmeshRecord& record = submeshes.as<prt::SubmeshRecord>()[s];
        if (record.reserved != number) continue;
        for (std::uint64_t i = 3 * std::uint64_t(record.first_triangle);
             i < 3 * (std::uint64_t(record.first_triangle) + record.triangle_count); ++i) {
          const std::uint32_t index = indices.as<std::uint32_t>()[i];
          if (index < r.width || index >= std::uint64_t(r.width) + r.height) std::abort();
        }
      }
      continue;
    }
    const std::uint64_t texels = std::uint64_t(r.pages) * r.width * r.height;
    sum += slice_sum(reader, prt::chunk::validity, set.mask_row, texels);
    if (kind == prt::RepresentationKind::raw) {
      sum += slice_sum(reader, prt::chunk::visibility_raw, set.visibility_row, prt::layer_count(coefficients) * texels);
    } else {  // PCA: one mean and basis; CPCA: one per cluster, and a cluster number a texel
      const std::uint64_t bases = kind == prt::RepresentationKind::cpca ? r.clusters : 1;
      sum += slice_sum(reader, prt::chunk::pca_mean, set.pca_mean_row, bases * coefficients);
      sum += slice_sum(reader, prt::chunk::pca_basis, set.pca_basis_row, bases * r.components * coefficients);
      sum += slice_sum(reader, prt::chunk::pca_weights, set.pca_weights_row, prt::layer_count(r.components) * texels);
      if (kind == prt::RepresentationKind::cpca) {
        sum += slice_sum(reader, prt::chunk::cpca_clusters, set.cluster_row, texels);
        prt::ChunkView clusters;
        if (!reader.chunk(prt::chunk::cpca_clusters, &clusters)) std::abort();
        for (std::uint64_t i = 0; i < texels; ++i)  // the renderer indexes the set's bases with them
          if (clusters.data[set.cluster_row + i] >= r.clusters) std::abort();
      }
    }
  }
  return sum;
}

// Everything a renderer reads from an accepted bundle.
void consume(const prt::BundleReader& reader) {
  std::uint64_t sum = 0;
  prt::ChunkView view;
  for (const ChunkEntry& e : reader.chunks()) {
    if (!reader.chunk(e.fourcc, &view)) std::abort();  // validate_all accepted it
    for (std::uint64_t i = 0; i < view.size; ++i) sum += view.data[i];
  }
  prt::ChunkView positions, indices, submeshes, materials, textures, texel_data;
  reader.chunk(prt::chunk::positions, &positions);
  reader.chunk(prt::chunk::indices, &indices);
  reader.chunk(prt::chunk::submeshes, &submeshes);
  reader.chunk(prt::chunk::materials, &materials);
  for (std::uint64_t s = 0; s < submeshes.rows; ++s) {
    const prt::SubmeshRecord& submesh = submeshes.as<prt::SubmeshRecord>()[s];
    for (std::uint64_t t = submesh.first_triangle; t < std::uint64_t(submesh.first_triangle) + submesh.triangle_count; ++t)
      for (int corner = 0; corner < 3; ++corner) {
        const std::uint32_t vertex = indices.as<std::uint32_t>()[3 * t + corner];
        float p;
        std::memcpy(&p, positions.data + (std::uint64_t(vertex) * 3 + 2) * 4, 4);
        sum += std::uint64_t(p != p);
      }
    if (reader.has_representation_sets()) {  // the submesh draws from its set
      if (submesh.reserved >= reader.representation_sets().size()) std::abort();
      sum += reader.representation_sets()[submesh.reserved].record.kind;
    }
    const prt::MaterialRecord& material = materials.as<prt::MaterialRecord>()[submesh.material];
    for (std::int32_t texture : {material.albedo_texture, material.normal_texture}) {
      if (texture < 0) continue;
      reader.chunk(prt::chunk::textures, &textures);
      reader.chunk(prt::chunk::texel_data, &texel_data);
      const prt::TextureRecord& record = textures.as<prt::TextureRecord>()[texture];
      sum += texel_data.data[record.data_offset + record.data_size - 1];
    }
  }
  sum += consume_sets(reader);
  // The viewers' camera: JSON metadata and vertex bounds, whatever they hold.
  const prt::OrbitView orbit = prt::bundle_view(reader, 1.5f);
  const prt::Camera camera = prt::orbit_camera(orbit, orbit.yaw, orbit.pitch);
  sum += std::uint64_t(camera.eye[0] != camera.eye[0]) + orbit.note.size();
  g_sink = g_sink + sum;
}

Bytes read_file(const char* path) {
  std::ifstream stream(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>());
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t cases = 10000, seed = 1;
  std::vector<Bytes> seeds;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--cases" && i + 1 < argc) cases = std::stoull(argv[++i]);
    else if (argument == "--seed" && i + 1 < argc) seed = std::stoull(argv[++i]);
    else {
      seeds.push_back(read_file(argv[i]));
      prt::BundleResult result;
      auto reader = prt::BundleReader::from_memory(seeds.back().data(), seeds.back().size(), &result);
      if (!reader || !(result = reader->validate_all())) {
        std::fprintf(stderr, "prt_bundle_fuzz: seed %s is not a valid bundle: %s\n", argv[i], result.message.c_str());
        return 2;
      }
    }
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "usage: prt_bundle_fuzz [--cases N] [--seed S] SEED.prtb [SEED.prtb ...]\n");
    return 2;
  }
  Mutator mutator(seed);
  std::map<std::string, std::uint64_t> by_status, by_mutation_accepted, by_mutation;
  for (std::uint64_t c = 0; c < cases; ++c) {
    Bytes bytes = seeds[mutator.below(seeds.size())];
    const char* mutation = mutator.mutate(bytes);
    // Exact-size heap copy: one byte past the end is outside the allocation.
    std::unique_ptr<std::uint8_t[]> exact(new std::uint8_t[bytes.size() ? bytes.size() : 1]);
    std::memcpy(exact.get(), bytes.data(), bytes.size());
    prt::BundleResult result;
    auto reader = prt::BundleReader::from_memory(exact.get(), bytes.size(), &result);
    if (reader) result = reader->validate_all();
    if (reader && result) {
      consume(*reader);
      ++by_mutation_accepted[mutation];
    }
    ++by_status[prt::bundle_status_name(result.status)];
    ++by_mutation[mutation];
  }
  std::printf("prt_bundle_fuzz: %llu cases over %zu seeds, seed %llu\n", static_cast<unsigned long long>(cases),
              seeds.size(), static_cast<unsigned long long>(seed));
  for (const auto& [status, count] : by_status)
    std::printf("  %-20s %llu\n", status.c_str(), static_cast<unsigned long long>(count));
  std::printf("  accepted per mutation:");
  for (const auto& [mutation, count] : by_mutation)
    std::printf(" %s %llu/%llu", mutation.c_str(), static_cast<unsigned long long>(by_mutation_accepted[mutation]),
                static_cast<unsigned long long>(count));
  std::printf("\n");
  return 0;
}
