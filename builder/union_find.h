// Union-find over 0..n-1 whose roots are the smallest members, so results do not depend on the order of
// unions (determinism). Path halving; no ranks.
#pragma once

#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace mcgim {

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent[a] = b;
  }
};

}  // namespace mcgim
