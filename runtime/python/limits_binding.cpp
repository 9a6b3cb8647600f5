// The shared limits (prt/limits.h) as module constants, so the Python bundle reader and
// writer and the cooker check the same ranges as the C++ code.
#include "prt/limits.h"

#include "bindings.h"

namespace prt::python {

void bind_limits(py::module_& m) {
  m.attr("MIN_VISIBILITY_ORDER") = kMinVisibilityOrder;
  m.attr("MAX_VISIBILITY_ORDER") = kMaxVisibilityOrder;
  m.attr("COSINE_ORDERS") = py::make_tuple(kCosineOrders[0], kCosineOrders[1], kCosineOrders[2]);
  m.attr("MAX_TEXTURE_SIZE") = kMaxTextureSize;
}

}  // namespace prt::python
