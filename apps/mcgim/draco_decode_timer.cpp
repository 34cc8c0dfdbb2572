// mcgim-draco-decode FILE.drc REPETITIONS: decodes a Draco mesh from memory REPETITIONS times on one thread and
// prints "POINTS MILLISECONDS" (the fastest decode). The Draco anchor of `mcgim bench compress`, a program of its
// own because libdraco exports its own copy of tinygltf, whose symbols would take the place of the glTF loader's
// in a process that links both. Freed memory stays in the process (mallopt), as in the long-running mcgim
// process that times the .mcz decoder: neither decoder pays the kernel for fresh pages on every repetition.
#include <draco/compression/decode.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: mcgim-draco-decode FILE.drc REPETITIONS\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "mcgim-draco-decode: %s: cannot open\n", argv[1]);
    return 2;
  }
  const std::vector<char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  const int repetitions = std::max(1, std::atoi(argv[2]));
  double best = 1e300;
  size_t points = 0;
  for (int r = 0; r < repetitions; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    draco::DecoderBuffer buffer;
    buffer.Init(data.data(), data.size());
    draco::Decoder decoder;
    auto mesh = decoder.DecodeMeshFromBuffer(&buffer);
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (!mesh.ok()) {
      std::fprintf(stderr, "mcgim-draco-decode: %s: %s\n", argv[1], mesh.status().error_msg());
      return 2;
    }
    points = mesh.value()->num_points();
  }
  std::printf("%zu %.6f\n", points, best);
  return 0;
}
