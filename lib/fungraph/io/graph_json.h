#pragma once
// Scene graphs on disk (docs/graph-format.md).
//
//   <dir>/graph.json      versioned graph in networkx node-link shape:
//                         {"format": "fungraph-graph", "version": 1, "directed": true,
//                          "multigraph": false, "graph": {...}, "nodes": [...], "links": [...]}
//   <dir>/graph_points.ply  every node's points, concatenated in node order; node i owns vertices
//                         [point_offset, point_offset + num_points) (both stored on the node in
//                         graph.json), so any PLY reader can split them. Vertices are coloured
//                         per node for viewing.
//   <dir>/graph_llm.json  the compact graph the paper gives the LLM: per node id, label, center,
//                         extent, affordance and relations (CompactGraphJson).
//
// networkx reads graph.json with `networkx.node_link_graph(json.load(f), edges="links")`.

#include <filesystem>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>

#include "fungraph/core/scene_graph.h"

namespace fungraph::io {

inline constexpr const char* kGraphFormat = "fungraph-graph";
inline constexpr int kGraphFormatVersion = 1;
inline constexpr const char* kGraphJsonName = "graph.json";
inline constexpr const char* kGraphPointsName = "graph_points.ply";
inline constexpr const char* kGraphLlmJsonName = "graph_llm.json";

// Writes graph.json, graph_points.ply and graph_llm.json into `dir` (created if needed), each
// atomically. Throws a kOutput Error naming the file when one cannot be written.
void WriteSceneGraph(const std::filesystem::path& dir, const SceneGraph& graph);

// Reads `graph_json` (a graph.json path, or a folder holding one) and the point cloud it names,
// points included. Throws kMissingInput / kBadInput naming the file, the value and what was
// expected (unknown format or version, bad kind or affordance, edges to unknown nodes, point
// ranges outside the PLY).
SceneGraph ReadSceneGraph(const std::filesystem::path& graph_json);

// The node-link JSON without points (nodes carry point_offset / num_points as laid out by
// WriteSceneGraph, i.e. offsets are the running sum of points in node order).
nlohmann::json SceneGraphToJson(const SceneGraph& graph,
                                const std::string& points_file = kGraphPointsName);
// Parses node-link JSON; node points stay empty. `source` names the input in error messages.
SceneGraph SceneGraphFromJson(const nlohmann::json& j, const std::string& source);

// Compact JSON for an LLM prompt (paper Sec. III-D): {"scene_id", "objects": [{"id", "label",
// "center", "extent", "relations": [{"relation", "target"}], "parts": [{"id", "label",
// "affordance", "center", "extent"}]}], "orphan_elements": [...]}. Coordinates rounded to
// millimetres so the prompt stays short.
nlohmann::json CompactGraphJson(const SceneGraph& graph);

// "object" / "element" and back (throws kBadInput naming `source` for other spellings).
std::string NodeKindName(NodeKind kind);
NodeKind ParseNodeKind(const std::string& name, const std::string& source);

}  // namespace fungraph::io
