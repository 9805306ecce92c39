// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <vector>

#include "tubemesh/core/types.h"

namespace tubemesh {

/// \brief Role of a centerline node; the values are those of the `NodeType` array in files.
enum class NodeType : int {
  regular = 0,     ///< inside a branch
  vessel_end = 1,  ///< at an open end or a flat cap
  junction = 2,    ///< where three or more branches meet
  blind_end = 3,   ///< a centerline end inside a closed dome (aneurysm, closed stub)
};

struct CenterlineNode {
  Vec3 position;
  double radius = 0.0;
  NodeType type = NodeType::regular;
};

/// \brief Centerline as a graph of nodes joined by edges, each edge labelled with its branch.
///
/// A branch is the chain of edges between two non-regular nodes.  `vertex_to_node` maps every
/// input surface vertex to its node; it is empty for a synthetic true centerline.
struct CenterlineGraph {
  std::vector<CenterlineNode> nodes;
  std::vector<std::array<int, 2>> edges;
  std::vector<int> edge_branch;
  std::vector<int> vertex_to_node;
};

/// \brief Number of distinct branch ids in `graph.edge_branch`.
[[nodiscard]] int branch_count(const CenterlineGraph& graph);

/// \brief Number of nodes of the given type.
[[nodiscard]] int node_count(const CenterlineGraph& graph, NodeType type);

/// \brief Independent cycles of the graph: edges - nodes + components.
[[nodiscard]] int loop_count(const CenterlineGraph& graph);

}  // namespace tubemesh
