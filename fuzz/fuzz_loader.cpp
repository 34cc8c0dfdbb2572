// libFuzzer harness for one loader, chosen at compile time by MCGIM_FUZZ_EXT (".obj", ".ply", ".off", ".gltf",
// ".glb", ".exr", ".mcz"). The loaders read files, so each input is written to a private file first. The property:
// no crash, no sanitizer report, and a rejected input always carries a one-line message.
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mcgim_file.h"
#include "mcz.h"
#include "mesh.h"

namespace {

const std::string& scratchPath() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/mcgim_fuzz_" + std::to_string(getpid()) + MCGIM_FUZZ_EXT;
  }();
  return path;
}

void checkMessage(const mcgim::Error& e) {
  if (e.message.empty() || e.message.find('\n') != std::string::npos) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FILE* f = std::fopen(scratchPath().c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  const std::string ext = MCGIM_FUZZ_EXT;
  if (ext == ".exr") {
    auto image = mcgim::readMcgim(scratchPath());
    if (!image) checkMessage(image.error());
  } else if (ext == ".mcz") {
    // The file as it is (mostly refused by its checksum), then with the checksum made right, so that mutations
    // reach the header and stream parsers.
    auto check = [](const mcgim::Result<std::vector<mcgim::GeometryImage>>& levels) {
      if (!levels) return checkMessage(levels.error());
      for (const mcgim::GeometryImage& image : *levels)
        for (size_t i = 0; i < image.size(); ++i) {
          if (!image.defined(i)) continue;
          if (image.chart[i] >= image.chart_count) std::abort();
          for (float c : image.position[i])
            if (!std::isfinite(c)) std::abort();
        }
    };
    check(mcgim::readMcz(scratchPath()));
    if (size >= 4) {
      std::string bytes(reinterpret_cast<const char*>(data), size);
      const uint32_t crc = uint32_t(crc32_z(0L, reinterpret_cast<const Bytef*>(bytes.data()), size - 4));
      for (int k = 0; k < 4; ++k) bytes[size - 4 + size_t(k)] = char(uint8_t(crc >> (8 * k)));
      check(mcgim::decodeMcz(bytes, "fuzz.mcz"));
    }
  } else {
    auto mesh = mcgim::loadMesh(scratchPath());
    if (!mesh) {
      checkMessage(mesh.error());
    } else {
      for (const auto& p : mesh->positions)
        if (!mcgim::isFinite(p)) std::abort();
      for (const auto& face : mesh->faces)
        for (uint32_t v : face)
          if (v >= mesh->positions.size()) std::abort();
    }
  }
  return 0;
}
