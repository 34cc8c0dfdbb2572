#include "mesh.h"
namespace mcgim::detail {
Result<Mesh> readGltf(const std::string& path, LoadReport&) {
  return makeError(ErrorCode::BadInput, path + ": format not supported yet");
}
}  // namespace mcgim::detail
