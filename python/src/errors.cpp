// mcgim errors as Python exceptions, and the conversions every binding shares.
#include <array>

#include "bindings.h"

namespace mcgim::python {
namespace {

// One exception class per ErrorCode, each a subclass of mcgim.Error and of the built-in exception that fits.
struct ErrorClass {
  ErrorCode code;
  const char* name;  // the class's name in the mcgim package
  const char* code_name;
  PyObject* builtin;  // the second base
};
const std::array<ErrorClass, 7>& errorClasses() {
  static const std::array<ErrorClass, 7> classes = {{
      {ErrorCode::BadUsage, "UsageError", "bad_usage", PyExc_ValueError},
      {ErrorCode::BadInput, "InputError", "bad_input", PyExc_ValueError},
      {ErrorCode::Budget, "BudgetError", "budget", PyExc_ValueError},
      {ErrorCode::Topology, "TopologyError", "topology", PyExc_RuntimeError},
      {ErrorCode::Io, "FileError", "io", PyExc_OSError},
      {ErrorCode::Vulkan, "VulkanError", "vulkan", PyExc_RuntimeError},
      {ErrorCode::Internal, "InternalError", "internal", PyExc_RuntimeError},
  }};
  return classes;
}

// The classes made by bindErrors, by ErrorCode; they live as long as the process (the module is never unloaded).
std::array<PyObject*, 7> error_types{};

// Raises the Python exception of `error`: its message as the only argument, `code` (ErrorClass::code_name),
// `exit_code` (the CLI's) and `smallest_budget` (None unless a budget error names one) as attributes.
void setPythonError(const Error& error) {
  const size_t k = size_t(error.code) < error_types.size() ? size_t(error.code) : size_t(ErrorCode::Internal);
  py::handle type(error_types[k]);
  py::object exception = type(text(oneLine(error.message)));
  exception.attr("code") = errorClasses()[k].code_name;
  exception.attr("exit_code") = exitCode(error.code);
  exception.attr("smallest_budget") =
      error.smallest_budget > 0 ? py::object(py::int_(error.smallest_budget)) : py::none();
  PyErr_SetObject(type.ptr(), exception.ptr());
}

}  // namespace

void bindErrors(py::module_& m) {
  PyObject* base = PyErr_NewExceptionWithDoc(
      "mcgim.Error", "An mcgim operation refused its input; str(e) is the one-line message the CLI prints.", nullptr,
      nullptr);
  if (!base) throw py::error_already_set();
  m.add_object("Error", py::handle(base));
  for (const ErrorClass& c : errorClasses()) {
    py::tuple bases = py::make_tuple(py::handle(base), py::handle(c.builtin));
    const std::string qualified = std::string("mcgim.") + c.name;
    PyObject* type = PyErr_NewException(qualified.c_str(), bases.ptr(), nullptr);
    if (!type) throw py::error_already_set();
    error_types[size_t(c.code)] = type;
    m.add_object(c.name, py::handle(type));
  }
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const McgimException& e) {
      setPythonError(e.error());
    }
  });
}

py::str text(const std::string& bytes) {
  PyObject* s = PyUnicode_DecodeUTF8(bytes.data(), py::ssize_t(bytes.size()), "replace");
  if (!s) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(s);
}

std::string pathOf(py::handle path) {
  py::bytes encoded = py::module_::import("os").attr("fsencode")(path);
  return std::string(encoded);
}

py::object toPython(const nlohmann::json& value) {
  using Type = nlohmann::json::value_t;
  switch (value.type()) {
    case Type::boolean:
      return py::bool_(value.get<bool>());
    case Type::number_integer:
      return py::int_(value.get<int64_t>());
    case Type::number_unsigned:
      return py::int_(value.get<uint64_t>());
    case Type::number_float:
      return py::float_(value.get<double>());
    case Type::string:
      return text(value.get_ref<const std::string&>());
    case Type::array: {
      py::list list;
      for (const auto& element : value) list.append(toPython(element));
      return list;
    }
    case Type::object: {
      py::dict dict;
      for (const auto& [key, element] : value.items()) dict[text(key)] = toPython(element);
      return dict;
    }
    default:
      return py::none();
  }
}

std::vector<py::ssize_t> contiguousStrides(const std::vector<py::ssize_t>& shape, py::ssize_t itemsize) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = itemsize;
  for (size_t k = shape.size(); k-- > 0;) {
    strides[k] = stride;
    stride *= shape[k];
  }
  return strides;
}

}  // namespace mcgim::python
