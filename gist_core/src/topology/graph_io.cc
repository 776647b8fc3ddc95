#include "gist/topology/graph_io.h"

#include <map>
#include <optional>
#include <set>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"

namespace gist::topology {
namespace {

Result<NodeKind> ParseKind(const std::string& name) {
  for (NodeKind k :
       {NodeKind::kJunction, NodeKind::kTurn, NodeKind::kEndpoint}) {
    if (NodeKindName(k) == name) return k;
  }
  return InvalidArgument("unknown node kind \"" + name +
                         "\" (junction, turn, endpoint)");
}

}  // namespace

nlohmann::json GraphToJson(const Graph& graph) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const Node& n : graph.nodes()) {
    nodes.push_back({{"id", n.id},
                     {"x", n.position_m.x()},
                     {"y", n.position_m.y()},
                     {"kind", NodeKindName(n.kind)}});
  }
  nlohmann::json edges = nlohmann::json::array();
  for (const Edge& e : graph.edges()) {
    edges.push_back(
        {{"id", e.id}, {"a", e.a}, {"b", e.b}, {"length_m", e.length_m}});
  }
  return {{"nodes", std::move(nodes)}, {"edges", std::move(edges)}};
}

Result<Graph> GraphFromJson(const nlohmann::json& j, std::string_view source) {
  const std::string root(source);
  if (!j.is_object() || !j.contains("nodes") || !j.contains("edges") ||
      !j["nodes"].is_array() || !j["edges"].is_array()) {
    return ParseError(root +
                      ": expected an object with arrays \"nodes\" and "
                      "\"edges\"");
  }
  Graph graph;
  for (size_t i = 0; i < j["nodes"].size(); ++i) {
    const std::string where = StrFormat("%s.nodes[%zu]", root.c_str(), i);
    int64_t id = -1;
    double x = 0, y = 0;
    std::string kind;
    JsonReader r(j["nodes"][i], where);
    r.Required("id", id);
    r.Required("x", x);
    r.Required("y", y);
    r.Required("kind", kind);
    GIST_RETURN_IF_ERROR(r.Finish());
    if (id != static_cast<int64_t>(i)) {
      return ParseError(where + ".id = " + std::to_string(id) + ": must be " +
                        std::to_string(i) + " (ids are positions)");
    }
    if (!std::isfinite(x) || !std::isfinite(y)) {
      return ParseError(where + ": position is not finite");
    }
    auto k = ParseKind(kind);
    if (!k) return std::unexpected(k.error().WithContext(where + ".kind"));
    graph.AddNode({x, y}, *k);
  }
  for (size_t i = 0; i < j["edges"].size(); ++i) {
    const std::string where = StrFormat("%s.edges[%zu]", root.c_str(), i);
    int64_t id = -1, a = -1, b = -1;
    double length_m = 0;
    JsonReader r(j["edges"][i], where);
    r.Required("id", id);
    r.Required("a", a);
    r.Required("b", b);
    r.Optional("length_m", length_m);
    GIST_RETURN_IF_ERROR(r.Finish());
    if (id != static_cast<int64_t>(i)) {
      return ParseError(where + ".id = " + std::to_string(id) + ": must be " +
                        std::to_string(i) + " (ids are positions)");
    }
    const int64_t n = graph.num_nodes();
    if (a < 0 || b < 0 || a >= n || b >= n || a == b) {
      return ParseError(StrFormat(
          "%s: joins nodes %lld and %lld: must be distinct nodes in [0, %lld)",
          where.c_str(),
          static_cast<long long>(a),
          static_cast<long long>(b),
          static_cast<long long>(n)));
    }
    graph.AddEdge(static_cast<int>(a), static_cast<int>(b));
  }
  return graph;
}

nlohmann::json GraphToGeoJson(const Graph& graph, std::string_view frame) {
  nlohmann::json features = nlohmann::json::array();
  for (const Node& n : graph.nodes()) {
    features.push_back(
        {{"type", "Feature"},
         {"properties",
          {{"id", n.id},
           {"frame", frame},
           {"metadata", {{"kind", NodeKindName(n.kind)}}}}},
         {"geometry",
          {{"type", "Point"},
           {"coordinates", {n.position_m.x(), n.position_m.y()}}}}});
  }
  int next_id = graph.num_nodes();
  for (const Edge& e : graph.edges()) {
    for (const auto& [from, to] : {std::pair{e.a, e.b}, std::pair{e.b, e.a}}) {
      const Eigen::Vector2d& p = graph.node(from).position_m;
      const Eigen::Vector2d& q = graph.node(to).position_m;
      nlohmann::json line = nlohmann::json::array();
      line.push_back({p.x(), p.y()});
      line.push_back({q.x(), q.y()});
      nlohmann::json geometry = {{"type", "MultiLineString"},
                                 {"coordinates", nlohmann::json::array()}};
      geometry["coordinates"].push_back(std::move(line));
      nlohmann::json properties = {
          {"id", next_id++},
          {"startid", from},
          {"endid", to},
          {"cost", e.length_m},
          {"overridable", true},
          {"metadata", {{"edge", e.id}, {"length_m", e.length_m}}}};
      features.push_back({{"type", "Feature"},
                          {"properties", std::move(properties)},
                          {"geometry", std::move(geometry)}});
    }
  }
  return {{"type", "FeatureCollection"},
          {"name", "graph"},
          {"crs",
           {{"type", "name"},
            {"properties", {{"name", "urn:ogc:def:crs:EPSG::3857"}}}}},
          {"features", std::move(features)}};
}

Result<Graph> GraphFromGeoJson(const nlohmann::json& j,
                               std::string_view source) {
  const std::string root(source);
  if (!j.is_object() || j.value("type", std::string()) != "FeatureCollection" ||
      !j.contains("features") || !j["features"].is_array()) {
    return ParseError(root +
                      ": expected a GeoJSON FeatureCollection with an array "
                      "\"features\"");
  }
  struct PendingNode {
    Eigen::Vector2d p_m;
    std::optional<NodeKind> kind;
  };
  std::vector<PendingNode> nodes;
  std::map<int64_t, int> index_of;  // file id → position
  std::set<int64_t> ids;            // every feature id (nodes and edges)
  struct PendingEdge {
    int64_t start = 0, end = 0;
    std::string where;
  };
  std::vector<PendingEdge> edges;
  const nlohmann::json& features = j["features"];
  for (size_t i = 0; i < features.size(); ++i) {
    const std::string where = StrFormat("%s: features[%zu]", root.c_str(), i);
    const nlohmann::json& f = features[i];
    if (!f.is_object() || !f.contains("geometry") ||
        !f.contains("properties") || !f["geometry"].is_object() ||
        !f["properties"].is_object()) {
      return ParseError(where +
                        ": expected a Feature with objects \"geometry\" and "
                        "\"properties\"");
    }
    const nlohmann::json& g = f["geometry"];
    const nlohmann::json& props = f["properties"];
    const std::string type = g.value("type", std::string());
    int64_t id = 0;
    if (!props.contains("id") || !props["id"].is_number_integer())
      return ParseError(where + ".properties.id: must be an integer");
    id = props["id"].get<int64_t>();
    if (!ids.insert(id).second) {
      return ParseError(StrFormat(
          "%s.properties.id = %lld: repeated (ids are unique across nodes and "
          "edges)",
          where.c_str(),
          static_cast<long long>(id)));
    }
    if (type == "Point") {
      const nlohmann::json& c = g.value("coordinates", nlohmann::json());
      if (!c.is_array() || c.size() < 2 || !c[0].is_number() ||
          !c[1].is_number()) {
        return ParseError(where +
                          ".geometry.coordinates: expected [x, y] in metres");
      }
      const Eigen::Vector2d p(c[0].get<double>(), c[1].get<double>());
      if (!p.allFinite())
        return ParseError(where + ".geometry.coordinates: not finite");
      PendingNode n{p, std::nullopt};
      if (props.contains("frame") &&
          (!props["frame"].is_string() || props["frame"] != "map")) {
        return ParseError(where +
                          ".properties.frame = " + props["frame"].dump() +
                          ": expected \"map\" (nodes in metres in the map "
                          "frame)");
      }
      if (props.contains("metadata")) {
        const nlohmann::json& m = props["metadata"];
        if (!m.is_object())
          return ParseError(where + ".properties.metadata: must be an object");
        if (m.contains("kind")) {
          if (!m["kind"].is_string())
            return ParseError(where +
                              ".properties.metadata.kind: must be a string");
          auto k = ParseKind(m["kind"].get<std::string>());
          if (!k) {
            return std::unexpected(
                k.error().WithContext(where + ".properties.metadata.kind"));
          }
          n.kind = *k;
        }
      }
      index_of[id] = static_cast<int>(nodes.size());
      nodes.push_back(n);
    } else if (type == "LineString" || type == "MultiLineString") {
      PendingEdge e;
      e.where = where;
      for (const char* key : {"startid", "endid"}) {
        if (!props.contains(key) || !props[key].is_number_integer()) {
          return ParseError(where + ".properties." + key +
                            ": must be an integer (a node's id)");
        }
      }
      e.start = props["startid"].get<int64_t>();
      e.end = props["endid"].get<int64_t>();
      edges.push_back(std::move(e));
    } else {
      return ParseError(where + ".geometry.type = \"" + type +
                        "\": expected Point (a node), LineString or "
                        "MultiLineString (an edge)");
    }
  }
  // Edges after every node: nav2 files may list them in any order.
  std::vector<std::pair<int, int>> pairs;
  std::set<std::pair<int, int>> seen;
  std::vector<int> degree(nodes.size(), 0);
  for (const PendingEdge& e : edges) {
    int ends[2];
    for (int k = 0; k < 2; ++k) {
      const int64_t id = k == 0 ? e.start : e.end;
      const auto it = index_of.find(id);
      if (it == index_of.end()) {
        return ParseError(StrFormat("%s.properties.%s = %lld: no such node",
                                    e.where.c_str(),
                                    k == 0 ? "startid" : "endid",
                                    static_cast<long long>(id)));
      }
      ends[k] = it->second;
    }
    if (ends[0] == ends[1]) {
      return ParseError(e.where + ": an edge from a node to itself");
    }
    const std::pair<int, int> key{std::min(ends[0], ends[1]),
                                  std::max(ends[0], ends[1])};
    if (!seen.insert(key).second) continue;  // the reverse of an earlier one
    pairs.emplace_back(ends[0], ends[1]);
    ++degree[ends[0]];
    ++degree[ends[1]];
  }
  Graph graph;
  for (size_t i = 0; i < nodes.size(); ++i) {
    const NodeKind kind = nodes[i].kind    ? *nodes[i].kind
                          : degree[i] == 1 ? NodeKind::kEndpoint
                          : degree[i] == 2 ? NodeKind::kTurn
                                           : NodeKind::kJunction;
    graph.AddNode(nodes[i].p_m, kind);
  }
  for (const auto& [a, b] : pairs) graph.AddEdge(a, b);
  return graph;
}

std::string GraphToGraphMl(const Graph& graph) {
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">\n"
      "  <key id=\"x\" for=\"node\" attr.name=\"x\" attr.type=\"double\"/>\n"
      "  <key id=\"y\" for=\"node\" attr.name=\"y\" attr.type=\"double\"/>\n"
      "  <key id=\"kind\" for=\"node\" attr.name=\"kind\" "
      "attr.type=\"string\"/>\n"
      "  <key id=\"len\" for=\"edge\" attr.name=\"length_m\" "
      "attr.type=\"double\"/>\n"
      "  <graph id=\"G\" edgedefault=\"undirected\">\n";
  for (const Node& n : graph.nodes()) {
    out += StrFormat(
        "    <node id=\"n%d\"><data key=\"x\">%.4f</data><data "
        "key=\"y\">%.4f</data><data key=\"kind\">%s</data></node>\n",
        n.id,
        n.position_m.x(),
        n.position_m.y(),
        std::string(NodeKindName(n.kind)).c_str());
  }
  for (const Edge& e : graph.edges()) {
    out += StrFormat(
        "    <edge id=\"e%d\" source=\"n%d\" target=\"n%d\"><data "
        "key=\"len\">%.4f</data></edge>\n",
        e.id,
        e.a,
        e.b,
        e.length_m);
  }
  out += "  </graph>\n</graphml>\n";
  return out;
}

}  // namespace gist::topology
