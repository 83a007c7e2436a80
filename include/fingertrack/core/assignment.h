// One-to-one assignment of five markers to five fingers.
#pragma once
#include <array>

namespace ft {

/// finger_of[slot]: the assignment minimising sum cost[slot][finger] over the 120
/// permutations (exact: at once when each slot's cheapest finger differs, else a dynamic
/// programme over subsets; no allocation).
std::array<int, 5> best_assignment5(const std::array<std::array<float, 5>, 5>& cost) noexcept;

}  // namespace ft

#include <vector>

namespace ft {

/// Minimum-cost assignment for a rows x cols cost matrix (row-major), rows <= cols or not:
/// returns for each row its column or -1. Pairs costing more than max_cost are left
/// unassigned (as if a dummy column of cost max_cost existed for every row).
std::vector<int> hungarian(const std::vector<double>& cost, int rows, int cols, double max_cost);

}  // namespace ft
