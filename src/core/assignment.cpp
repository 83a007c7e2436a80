#include "fingertrack/core/assignment.h"

#include <algorithm>
#include <cstdint>
#include <limits>

namespace ft {

std::array<int, 5> best_assignment5(const std::array<std::array<float, 5>, 5>& cost) noexcept {
  // Dynamic programming over subsets of fingers: dp[mask] is the cheapest way to give the
  // first popcount(mask) slots the fingers in mask. 80 transitions instead of 120 x 5 sums.
  // When every slot's cheapest finger is a different one, that is the optimum (each term of
  // the sum is at its own minimum): the common case of a confident labeller, no search needed.
  {
    std::array<int, 5> best{};
    unsigned seen = 0;
    for (int s = 0; s < 5; ++s) {
      int b = 0;
      for (int f = 1; f < 5; ++f)
        if (cost[s][f] < cost[s][b]) b = f;
      best[s] = b;
      seen |= 1u << b;
    }
    if (seen == 31u) return best;
  }
  constexpr int kFull = 31;
  std::array<float, 32> dp;
  std::array<int8_t, 32> from_finger{};
  dp.fill(std::numeric_limits<float>::infinity());
  dp[0] = 0;
  for (int mask = 0; mask < kFull; ++mask) {
    const float base = dp[mask];
    if (base == std::numeric_limits<float>::infinity()) continue;
    const int slot = __builtin_popcount(static_cast<unsigned>(mask));
    for (int f = 0; f < 5; ++f) {
      if (mask & (1 << f)) continue;
      const int next = mask | (1 << f);
      const float c = base + cost[slot][f];
      if (c < dp[next]) dp[next] = c, from_finger[next] = static_cast<int8_t>(f);
    }
  }
  std::array<int, 5> out{};
  for (int mask = kFull, slot = 4; slot >= 0; --slot) {
    const int f = from_finger[mask];
    out[slot] = f;
    mask &= ~(1 << f);
  }
  return out;
}

}  // namespace ft

namespace ft {

std::vector<int> hungarian(const std::vector<double>& cost, int rows, int cols, double max_cost) {
  // Square problem: real columns plus one "unassigned" column per row (cost max_cost).
  const int n = std::max(rows, cols + rows);
  const double inf = std::numeric_limits<double>::infinity();
  auto c = [&](int r, int k) -> double {
    if (r >= rows) return 0.0;                     // dummy rows take what is left
    if (k < cols) return std::min(cost[static_cast<size_t>(r) * cols + k], 1e12);
    return max_cost;
  };
  // Jonker-Volgenant style O(n^3) Hungarian with potentials (1-based).
  std::vector<double> u(n + 1, 0), v(n + 1, 0), minv(n + 1);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  std::vector<char> used(n + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = c(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) u[p[j]] += delta, v[j] -= delta;
        else minv[j] -= delta;
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> out(static_cast<size_t>(rows), -1);
  for (int j = 1; j <= n; ++j)
    if (p[j] >= 1 && p[j] <= rows && j - 1 < cols && c(p[j] - 1, j - 1) < max_cost) out[static_cast<size_t>(p[j] - 1)] = j - 1;
  return out;
}

}  // namespace ft
