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

// Reads a nav2 Route Server GeoJSON graph, as GraphToGeoJson writes it or as
// another system exports it. Strict: a FeatureCollection whose features are
// Points (nodes: properties.id an integer unique across the file, optional
// properties.frame, properties.metadata.kind one of junction, turn,
// endpoint) and LineStrings or MultiLineStrings (edges: properties.startid
// and .endid naming distinct nodes). Node ids may be any integers; nodes
// keep their order of appearance and get ids 0..n-1. nav2's two directed
// edges of a pair become one undirected edge (in the order of the first);
// an edge's length is the straight distance between its nodes (geometry and
// cost are not read). A node without a kind gets it from its degree
// (1 endpoint, 2 turn, otherwise junction). Errors name `source` and the
// feature: "graph.geojson: features[12].properties.endid = 99: no such node".
Result<Graph> GraphFromGeoJson(const nlohmann::json& j,
                               std::string_view source);

}  // namespace gist::topology
