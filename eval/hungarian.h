#pragma once
// Optimal assignment (Kuhn 1955, Munkres 1957) on a rectangular cost matrix, O(n^2 m) with
// potentials (the shortest-augmenting-path form). Used to pair run maps with ground-truth classes.
#include <vector>

namespace jr::eval {

// cost[r][c] for r < rows, c < cols (all rows the same length). Returns, per row, the column it
// is assigned to or -1; min(rows, cols) rows are assigned and the total cost is minimal.
std::vector<int> SolveAssignmentMinCost(const std::vector<std::vector<double>>& cost);

// The same, maximising the total of score[r][c].
std::vector<int> SolveAssignmentMaxScore(const std::vector<std::vector<double>>& score);

}  // namespace jr::eval
