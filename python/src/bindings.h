// Shared plumbing of the mcgim Python module (_mcgim): errors as Python exceptions, NumPy views and owned
// arrays, strings and paths, the wrapped types, and each concern's registration function.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <exception>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common.h"
#include "geometry_image.h"
#include "mesh.h"

namespace mcgim::python {
namespace py = pybind11;

// An mcgim Error on its way to Python, where the translator (bindErrors) raises the mcgim exception class of
// its code with exactly its one-line message.
class McgimException : public std::exception {
 public:
  explicit McgimException(Error error) : error_(std::move(error)) {}
  const Error& error() const { return error_; }
  const char* what() const noexcept override { return error_.message.c_str(); }

 private:
  Error error_;
};

// Throws McgimException for `error`.
[[noreturn]] inline void raise(Error error) { throw McgimException(std::move(error)); }
[[noreturn]] inline void raise(ErrorCode code, const std::string& message) { raise(makeError(code, message)); }

// The value of `result`, or McgimException with its error.
template <class T>
T unwrap(Result<T>&& result) {
  if (!result) raise(result.error());
  return std::move(result).value();
}
inline void unwrap(const Status& status) {
  if (!status) raise(status.error());
}

// `bytes` as a Python str, invalid UTF-8 (a corrupt file's names) replaced by U+FFFD: never an exception.
py::str text(const std::string& bytes);
// A path argument (str, bytes or os.PathLike) as the bytes the C++ side opens (os.fsencode).
std::string pathOf(py::handle path);
// A JSON value (json_report.h's figures) as Python objects: dict, list, int, float, bool, str, None.
py::object toPython(const nlohmann::json& value);

// The strides of a C-contiguous array of `shape` with elements of `itemsize` bytes.
std::vector<py::ssize_t> contiguousStrides(const std::vector<py::ssize_t>& shape, py::ssize_t itemsize);

// A read-only C-contiguous view of `shape` onto `data`, which `owner` keeps alive (the array's base).
template <class Scalar>
py::array readOnlyView(const Scalar* data, const std::vector<py::ssize_t>& shape, py::handle owner) {
  py::array view(py::dtype::of<Scalar>(), shape, contiguousStrides(shape, sizeof(Scalar)), data, owner);
  view.attr("setflags")(py::arg("write") = false);
  return view;
}

// `values` moved into a C-contiguous array of `shape` whose elements are Scalar (sizeof(T) a multiple of
// sizeof(Scalar)); a capsule owns the vector, nothing is copied.
template <class Scalar, class T>
py::array ownedArray(std::vector<T>&& values, const std::vector<py::ssize_t>& shape) {
  static_assert(sizeof(T) % sizeof(Scalar) == 0);
  auto* heap = new std::vector<T>(std::move(values));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array(py::dtype::of<Scalar>(), shape, contiguousStrides(shape, sizeof(Scalar)),
                   reinterpret_cast<const Scalar*>(heap->data()), owner);
}

// A mesh as Python sees it: immutable once made, so views onto its arrays stay valid while it lives.
struct PyMesh {
  Mesh mesh;
  std::optional<LoadReport> load;  // what clean-up did (load_mesh, or Mesh(..., clean=True))
  bool clean = false;              // cleanMesh's output: manifold, welded, oriented (what build requires)
};

// The images of `images`: one GeometryImage, or a sequence of them (finest first). BadUsage when empty or of
// another type.
std::vector<const GeometryImage*> imagesOf(py::handle images);
// Copies of imagesOf(images), for the C++ calls that take a std::vector<GeometryImage>.
std::vector<GeometryImage> imageCopies(py::handle images);
// `levels` moved into a Python list of GeometryImage objects.
py::list imageList(std::vector<GeometryImage>&& levels);

void bindErrors(py::module_& m);
void bindMesh(py::module_& m);
void bindImage(py::module_& m);
void bindFiles(py::module_& m);
void bindBuild(py::module_& m);
void bindAnalysis(py::module_& m);
void bindRender(py::module_& m);

}  // namespace mcgim::python
