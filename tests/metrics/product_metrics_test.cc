#include "gist/metrics/product_metrics.h"

#include <gtest/gtest.h>

namespace gist::metrics {
namespace {

using Eigen::Vector2d;

scenes::Sku ChanaDal() {
  scenes::Sku s;
  s.id = "sku-1";
  s.name = "Laxmi Chana Dal";
  s.brand = "Laxmi";
  s.product_type = "Chana Dal";
  s.category = "lentils";
  s.zone = "lentils_beans_pulses";
  return s;
}

scenes::Scene TwoPlacementScene() {
  scenes::Scene scene;
  scenes::Zone z;
  z.id = "lentils_beans_pulses";
  z.name = "Lentils, beans & pulses";
  scene.zones.push_back(z);
  scenes::Fixture f;
  f.id = "F0";
  scenes::ShelfFace face;
  face.a = {0, 2};
  face.b = {4, 2};
  face.normal = {0, -1};  // the aisle is below the shelf (y < 2)
  f.faces.push_back(face);
  scene.fixtures.push_back(f);
  for (int i = 0; i < 2; ++i) {
    scenes::Placement p;
    p.sku_id = i == 0 ? "sku-1" : "sku-2";
    p.fixture_id = "F0";
    p.level = i == 0 ? 0 : 2;
    p.position_m = {1.0 + 2.0 * i, 2.0, 0.3 + 0.6 * i};
    scene.placements.push_back(p);
  }
  return scene;
}

semantic::ProductLabel Label(std::string name,
                             std::string brand,
                             std::string category) {
  semantic::ProductLabel l;
  l.name = std::move(name);
  l.brand = std::move(brand);
  l.category = std::move(category);
  return l;
}

TEST(MatchLabel, ReadsFreeTextLeniently) {
  const scenes::Scene scene = TwoPlacementScene();
  const scenes::Sku sku = ChanaDal();
  EXPECT_EQ(
      MatchLabel(
          Label("LAXMI chana-dal (2 lb)", "Laxmi", "Lentils"), sku, scene),
      LabelMatch::kExact);
  EXPECT_EQ(MatchLabel(Label("Laxmi Toor Dal", "laxmi", "dal"), sku, scene),
            LabelMatch::kBrandOnly);
  EXPECT_EQ(MatchLabel(Label("", "", "Pulses"), sku, scene),
            LabelMatch::kCategoryOnly);
  EXPECT_EQ(MatchLabel(Label("", "", "dals"), sku, scene),
            LabelMatch::kCategoryOnly);
  EXPECT_EQ(
      MatchLabel(Label("Swad Soya Wadi", "Swad", "Soy & goods"), sku, scene),
      LabelMatch::kWrong);
  EXPECT_EQ(MatchLabel(Label("Chana", "", "and"), sku, scene),
            LabelMatch::kWrong);
}

TEST(ScoreProducts, CountsRecallLabelsErrorsAndSides) {
  const scenes::Scene scene = TwoPlacementScene();
  scenes::Catalogue catalogue;
  catalogue.skus.push_back(ChanaDal());
  scenes::Sku other = ChanaDal();
  other.id = "sku-2";
  other.name = "Swad Soya Wadi";
  other.brand = "Swad";
  catalogue.skus.push_back(other);

  topology::Graph graph;  // along y = 1, heading +x: the shelf is on the left
  graph.AddEdge(graph.AddNode({0, 1}, topology::NodeKind::kEndpoint),
                graph.AddNode({4, 1}, topology::NodeKind::kEndpoint));

  semantic::ProductMap map;
  // Crops 0 and 1 saw placement 0; crop 2 saw nothing (background).
  CropTruth truth{{0, 0, -1}};
  for (int c = 0; c < 3; ++c) {
    semantic::Observation o;
    o.crop = c;
    o.has_depth = true;
    o.product = c < 2 ? 0 : 1;
    map.observations.push_back(o);
  }
  semantic::Product a;
  a.id = 0;
  a.label = Label("Laxmi Chana Dal", "Laxmi", "dal");
  a.sharp = true;
  a.raw_position_m = {1.0, 2.4};  // 0.4 m off before the snap
  a.position_m = {1.1, 2.0};      // 0.1 m after
  a.observations = {0, 1};
  semantic::Product b;
  b.id = 1;
  b.label = Label("Cart", "", "");
  b.observations = {2};
  map.products = {a, b};
  semantic::BindProducts(
      graph, map::OccupancyGrid(80, 60, 0.05, {0, 0}, map::Cell::kFree), &map);

  const ProductScore s = ScoreProducts(map, graph, truth, scene, catalogue);
  EXPECT_EQ(s.products, 2);
  EXPECT_EQ(s.products_true, 1);
  EXPECT_EQ(s.products_background, 1);
  EXPECT_EQ(s.placements, 2);
  EXPECT_EQ(s.placements_found, 1);
  ASSERT_EQ(s.by_level.size(), 2u);
  EXPECT_EQ(s.by_level[0].level, 0);
  EXPECT_EQ(s.by_level[0].found_exact, 1);
  EXPECT_EQ(s.by_level[1].found, 0);
  EXPECT_EQ(s.label_exact, 1);
  EXPECT_NEAR(s.error_raw.median_m, 0.4, 1e-9);
  EXPECT_NEAR(s.error_snapped.median_m, 0.1, 1e-9);
  EXPECT_EQ(s.side_checked, 1);
  EXPECT_EQ(s.side_correct, 1);
  EXPECT_EQ(s.edge_near_truth, 1);
  EXPECT_EQ(s.sharp_exact, 1);
}

}  // namespace
}  // namespace gist::metrics
