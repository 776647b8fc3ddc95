// The navigation graph in three files:
//   - our JSON (inside map.json): {"nodes": [{"id", "x", "y", "kind"}],
//     "edges": [{"id", "a", "b", "length_m"}]}, map-frame metres;
//   - nav2 Route Server GeoJSON (graph.geojson): one Point feature per node
//     and two directed MultiLineString features per edge (nav2 edges are
//     directional), ids unique across both, coordinates in map metres under
//     the EPSG:3857 label nav2's sample graphs carry;
//   - GraphML (graph.graphml) for networkx, Gephi and yEd.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "gist/common/status.h"
#include "gist/topology/graph.h"

namespace gist::topology {

nlohmann::json GraphToJson(const Graph& graph);
// Strict: ids must be 0..n-1 in order, edges must join existing distinct
// nodes; errors name `source` and the offending entry.
Result<Graph> GraphFromJson(const nlohmann::json& j, std::string_view source);

// `frame` is the nav2 node frame ("map").
nlohmann::json GraphToGeoJson(const Graph& graph, std::string_view frame);
std::string GraphToGraphMl(const Graph& graph);

}  // namespace gist::topology
