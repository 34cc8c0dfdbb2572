// libFuzzer harness for the whole builder on tiny fuzzed meshes (byte format: fuzz_build_input.h). The
// property: build() either returns an Error with a one-line message, or an MCGIM without NaN in its defined
// samples that is watertight against the cleaned input.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "fuzz_build_input.h"
#include "reconstruct.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto in = mcgim::fuzz::decodeBuildInput(data, size);
  if (!in) return 0;
  auto image = mcgim::build(in->mesh, in->options);
  if (!image) {
    if (image.error().message.empty() || image.error().message.find('\n') != std::string::npos) std::abort();
    return 0;
  }
  for (size_t i = 0; i < image->size(); ++i)
    if (image->defined(i))
      for (float c : image->position[i])
        if (!std::isfinite(c)) std::abort();
  if (!mcgim::measureWatertightness(*image, mcgim::measureMesh(in->mesh)).watertight) std::abort();
  return 0;
}
