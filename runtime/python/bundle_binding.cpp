#include "prt/bundle_reader.h"

#include <pybind11/stl.h>

#include "bindings.h"

namespace prt::python {

namespace {

std::uint32_t parse_fourcc(const std::string& name) {
  if (name.size() != 4) throw py::value_error("a four-cc has exactly 4 characters, got '" + name + "'");
  return std::uint32_t(std::uint8_t(name[0])) | std::uint32_t(std::uint8_t(name[1])) << 8 |
         std::uint32_t(std::uint8_t(name[2])) << 16 | std::uint32_t(std::uint8_t(name[3])) << 24;
}

py::dtype numpy_dtype(ElementType type) {
  switch (type) {
    case ElementType::u16: return py::dtype("<u2");
    case ElementType::u32: return py::dtype("<u4");
    case ElementType::i32: return py::dtype("<i4");
    case ElementType::f16: return py::dtype("<f2");
    case ElementType::f32: return py::dtype("<f4");
    case ElementType::f64: return py::dtype("<f8");
    default: return py::dtype("u1");
  }
}

// The kind as prt.bundle names it (the reader has validated it at open).
const char* representation_kind_name(std::uint32_t kind) {
  switch (RepresentationKind(kind)) {
    case RepresentationKind::raw: return "raw";
    case RepresentationKind::pca: return "pca";
    case RepresentationKind::cpca: return "cpca";
    case RepresentationKind::vertex: return "vertex";
    default: return "none";
  }
}

// Owns the reader and, for in-memory bundles, the bytes it reads.
class PyBundleReader {
 public:
  static std::shared_ptr<PyBundleReader> open(const std::string& path) {
    auto self = std::shared_ptr<PyBundleReader>(new PyBundleReader());
    self->name_ = path;
    BundleResult result;
    {
      py::gil_scoped_release release;
      self->reader_ = BundleReader::open(path, &result);
    }
    if (!result) raise_bundle_error(path + ": " + result.message);
    return self;
  }

  static std::shared_ptr<PyBundleReader> from_bytes(const py::bytes& data, const std::string& name) {
    auto self = std::shared_ptr<PyBundleReader>(new PyBundleReader());
    self->name_ = name;
    const std::string_view view(data);
    self->storage_.assign(view.begin(), view.end());
    BundleResult result;
    self->reader_ = BundleReader::from_memory(self->storage_.data(), self->storage_.size(), &result);
    if (!result) raise_bundle_error(name + ": " + result.message);
    return self;
  }

  const BundleReader& reader() const { return *reader_; }

  ChunkView view(const std::string& fourcc) const {
    ChunkView view;
    BundleResult result;
    {
      py::gil_scoped_release release;
      result = reader_->chunk(parse_fourcc(fourcc), &view);
    }
    if (!result) raise_bundle_error(name_ + ": " + result.message);
    return view;
  }

  void validate_all() const {
    BundleResult result;
    {
      py::gil_scoped_release release;
      result = reader_->validate_all();
    }
    if (!result) raise_bundle_error(name_ + ": " + result.message);
  }

 private:
  PyBundleReader() = default;
  std::string name_;
  std::vector<std::uint8_t> storage_;
  std::unique_ptr<BundleReader> reader_;
};

}  // namespace

void bind_bundle_reader(py::module_& m) {
  m.attr("BUNDLE_MAX_METADATA_NESTING") = kMaxMetadataNesting;
  m.attr("BUNDLE_UNIT_TOLERANCE") = kUnitTolerance;
  py::class_<PyBundleReader, std::shared_ptr<PyBundleReader>>(
      m, "BundleReader",
      "C++ bundle reader over a memory mapping (docs/bundle-format.md). Opening validates the\n"
      "layout; each chunk's CRC and contents are validated on first access. Arrays are\n"
      "zero-copy, read-only views that keep the mapping alive. Errors raise prt.bundle.BundleError.")
      .def(py::init(&PyBundleReader::open), py::arg("path"))
      .def_static("from_bytes", &PyBundleReader::from_bytes, py::arg("data"), py::arg("name") = "<bytes>",
                  "Read a bundle held in memory (a private copy of `data`).")
      .def_property_readonly("version", [](const PyBundleReader& self) {
        return py::make_tuple(self.reader().version_major(), self.reader().version_minor());
      })
      .def_property_readonly("file_size", [](const PyBundleReader& self) { return self.reader().file_size(); })
      .def_property_readonly("vertex_count", [](const PyBundleReader& self) { return self.reader().vertex_count(); })
      .def_property_readonly("triangle_count", [](const PyBundleReader& self) { return self.reader().triangle_count(); })
      .def_property_readonly("lightmap", [](const PyBundleReader& self) {
        const LightmapRecord& l = self.reader().lightmap();
        py::dict d;
        d["width"] = l.width;
        d["height"] = l.height;
        d["visibility_order"] = l.visibility_order;
        d["pages"] = self.reader().page_count();
        return d;
      })
      .def_property_readonly("representation_sets", [](const PyBundleReader& self) {
        py::list out;
        for (const RepresentationSet& set : self.reader().representation_sets()) {
          const RepresentationSetRecord& r = set.record;
          py::dict d;
          d["kind"] = representation_kind_name(r.kind);
          d["visibility_order"] = r.visibility_order;
          d["components"] = r.components;
          d["width"] = r.width;
          d["height"] = r.height;
          d["pages"] = r.pages;
          d["clusters"] = r.clusters;
          d["mask_row"] = set.mask_row;
          d["visibility_row"] = set.visibility_row;
          d["pca_mean_row"] = set.pca_mean_row;
          d["pca_basis_row"] = set.pca_basis_row;
          d["pca_weights_row"] = set.pca_weights_row;
          d["cluster_row"] = set.cluster_row;
          d["vertex_row"] = set.vertex_row;
          if (RepresentationKind(r.kind) == RepresentationKind::vertex) {  // 1.5: its record's vertex range
            d["first_vertex"] = r.width;
            d["vertex_count"] = r.height;
          }
          out.append(d);
        }
        return out;
      }, "Representation sets (format 1.2) as a list of dicts, each with the rows where its data starts\n"
         "in VMSK, VISR, PCAM, PCAB, PCAW, CLID and VTXV (a vertex set also names its first_vertex and\n"
         "vertex_count); empty for a bundle without them.")
      .def("chunks", [](const PyBundleReader& self) {
        py::list out;
        for (const ChunkEntry& e : self.reader().chunks()) {
          py::dict d;
          d["fourcc"] = fourcc_name(e.fourcc);
          d["element_type"] = e.element_type;
          d["columns"] = e.columns;
          d["rows"] = e.rows;
          d["offset"] = e.offset;
          d["size"] = e.size;
          out.append(d);
        }
        return out;
      }, "The chunk table as a list of dicts.")
      .def("has", [](const PyBundleReader& self, const std::string& fourcc) {
        return self.reader().has(parse_fourcc(fourcc));
      }, py::arg("fourcc"))
      .def("array", [](py::object self_object, const std::string& fourcc) {
        const PyBundleReader& self = self_object.cast<const PyBundleReader&>();
        const ChunkView view = self.view(fourcc);
        const py::dtype dtype = numpy_dtype(view.element_type);
        const py::ssize_t item = dtype.itemsize();
        std::vector<py::ssize_t> shape, strides;
        if (view.columns > 1) {
          shape = {py::ssize_t(view.rows), py::ssize_t(view.columns)};
          strides = {py::ssize_t(view.columns) * item, item};
        } else {
          shape = {py::ssize_t(view.rows)};
          strides = {item};
        }
        py::array array(dtype, shape, strides, view.data, self_object);
        // Views of a read-only mapping: numpy must not offer writes.
        array.attr("setflags")(py::arg("write") = false);
        return array;
      }, py::arg("fourcc"), "Zero-copy view of a chunk: (rows, columns), or (rows,) for one column.")
      .def("validate_all", &PyBundleReader::validate_all, "Check every chunk's CRC and contents now.");
}

}  // namespace prt::python
