#include "solver/dentin_admissibility.h"

#include <gtest/gtest.h>

#include "data/scene_parameters.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

// Enamel sphere of radius 3, dentin sphere of radius 1.5 with one mode that stretches it along x
// by 50 % per unit weight: the dentin reaches the enamel at weight 2 (1.5 x 2 = 3).
Scene StretchableSphereTooth() {
  Scene scene;
  const Medium m = testing::MakeMedium(Rgb::Ones(), Rgb::Constant(0.9));
  scene.teeth.push_back(testing::MakeSphereTooth(3, 1.5, m, m));
  Tooth& tooth = scene.teeth[0];
  TriangleMesh mode = tooth.dentin_mesh;
  for (Eigen::Vector3d& p : mode.positions) p.x() *= 1.5;
  tooth.dentin_modes.push_back(mode);
  return scene;
}

TEST(DentinAdmissibilityTest, TheDentinMustStayInsideTheEnamel) {
  const Scene scene = StretchableSphereTooth();
  const ParameterLayout layout = LayoutOf(scene);
  const DentinAdmissibility admissibility(scene, layout);
  ASSERT_FALSE(admissibility.empty());
  std::vector<double> u = ToUnconstrained(PackParameters(scene, layout), layout);
  const int w = layout.ToothDentinWeights(0);
  std::string why;
  for (double c : {0.0, 1.0, 1.9, -0.5}) {
    u[w] = c;
    EXPECT_TRUE(admissibility.Admissible(u, &why)) << c << ": " << why;
  }
  // The weights of absent modes do nothing.
  u[w] = 0;
  u[w + 1] = u[w + 2] = 50;
  EXPECT_TRUE(admissibility.Admissible(u, &why)) << why;
  u[w] = 2.1;
  ASSERT_FALSE(admissibility.Admissible(u, &why));
  EXPECT_NE(why.find("tooth sphere"), std::string::npos) << why;
  EXPECT_NE(why.find("outside the enamel"), std::string::npos) << why;
}

TEST(DentinAdmissibilityTest, TeethWithoutModesAreAlwaysAdmissible) {
  Scene scene = StretchableSphereTooth();
  scene.teeth[0].dentin_modes.clear();
  const ParameterLayout layout = LayoutOf(scene);
  EXPECT_TRUE(DentinAdmissibility(scene, layout).empty());
}

}  // namespace
}  // namespace ivory
