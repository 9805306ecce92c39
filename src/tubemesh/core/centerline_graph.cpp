// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/core/centerline_graph.h"

#include <algorithm>
#include <numeric>
#include <set>

namespace tubemesh {

int branch_count(const CenterlineGraph& graph) {
  return static_cast<int>(std::set<int>(graph.edge_branch.begin(), graph.edge_branch.end()).size());
}

int node_count(const CenterlineGraph& graph, NodeType type) {
  return static_cast<int>(std::count_if(graph.nodes.begin(), graph.nodes.end(),
                                        [type](const CenterlineNode& n) { return n.type == type; }));
}

int loop_count(const CenterlineGraph& graph) {
  std::vector<int> parent(graph.nodes.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  int components = static_cast<int>(graph.nodes.size());
  for (const auto& [a, b] : graph.edges) {
    const int ra = find(a);
    const int rb = find(b);
    if (ra != rb) {
      parent[ra] = rb;
      --components;
    }
  }
  return static_cast<int>(graph.edges.size()) - static_cast<int>(graph.nodes.size()) + components;
}

}  // namespace tubemesh
