#pragma once
// Union-find over 0..n-1 with path halving. Each set's root is its smallest element, so roots
// (and anything numbered by them) do not depend on the order of the unions.

#include <numeric>
#include <utility>
#include <vector>

namespace cutflow {

class DisjointSets {
 public:
  explicit DisjointSets(int n) : parent_(static_cast<size_t>(n)) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent_[b] = a;
  }

 private:
  std::vector<int> parent_;
};

}  // namespace cutflow
