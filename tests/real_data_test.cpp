// SPDX-License-Identifier: GPL-3.0-or-later
// Every file of ../shared/data/real against what MANIFEST.tsv expects of it (skipped when the
// folder is absent, as on a user's fresh clone).
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "test_support.h"
#include "tubemesh/io/read_surface.h"
#include "tubemesh/repair/repair.h"

namespace tubemesh {
namespace {

TEST(RealData, RepairFindsEveryVesselEndOfTheManifest) {
  TUBEMESH_REQUIRE_REAL_DATA();
  int checked = 0;
  for (const testing::ManifestRow& row : testing::manifest()) {
    if (row["expect"].rfind("mesh", 0) != 0) continue;
    SCOPED_TRACE(row["file"]);
    const RepairResult r = repair_surface(read_polygon_soup(testing::real_data_dir() / row["file"]));
    int open = 0;
    int caps = 0;
    for (const VesselEnd& end : r.ends) (end.kind == VesselEnd::Kind::open ? open : caps)++;
    EXPECT_EQ(open, std::stoi(row["open_ends"]));
    EXPECT_EQ(open + caps, std::stoi(row["vessel_ends"]));
    EXPECT_EQ(r.genus, static_cast<int>(std::stod(row["genus"])));
    for (const VesselEnd& end : r.ends) {
      EXPECT_GT(end.radius, 1e-4 * r.bbox_diagonal);
      EXPECT_LT(end.radius, 0.5 * r.bbox_diagonal);
      EXPECT_NEAR(end.normal.norm(), 1.0, 1e-9);
    }
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

TEST(RealData, UnmergedVerticesAreRepairedAndReported) {
  TUBEMESH_REQUIRE_REAL_DATA();
  const auto dir = testing::fresh_temp_dir("real_unmerged");
  const auto r = testing::run_cli("mesh '" + (testing::real_data_dir() / "sv_mel_bifurcation_aneurysm.vtp").string() +
                                  "' -o '" + dir.string() + "' --stop-after repair");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("warning: repair:"), std::string::npos) << r.stderr_text;
  std::ifstream in(dir / "report.json");
  const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("drop_unused_points"), std::string::npos) << report;
}

TEST(RealData, RefusedFilesExitWithTheManifestsReason) {
  TUBEMESH_REQUIRE_REAL_DATA();
  const std::map<std::string, std::pair<int, std::string>> expected = {
      {"xray_XCAT_coronary_original.stl", {2, "10 connected components"}},
      {"vmtk_fixture.stl", {3, "not a tubular structure"}}};
  int refused = 0;
  for (const testing::ManifestRow& row : testing::manifest()) {
    if (row["expect"].rfind("refuse", 0) != 0) continue;
    SCOPED_TRACE(row["file"]);
    ASSERT_TRUE(expected.count(row["file"])) << "a new refuse file in the manifest: add its reason here";
    const auto dir = testing::fresh_temp_dir("real_refuse");
    const auto r = testing::run_cli("mesh '" + (testing::real_data_dir() / row["file"]).string() + "' -o '" +
                                    dir.string() + "' --stop-after repair -q");
    EXPECT_EQ(r.exit_code, expected.at(row["file"]).first) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find(expected.at(row["file"]).second), std::string::npos) << r.stderr_text;
    EXPECT_FALSE(std::filesystem::exists(dir / "report.json"));
    ++refused;
  }
  EXPECT_EQ(refused, 2);
}

}  // namespace
}  // namespace tubemesh
