#include "model/literature.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model/henyey_greenstein.h"
#include "model/surface.h"

namespace ivory {
namespace {

// Valid ranges of docs scene-format.md: sigma_t > 0; 0 <= albedo <= 1; 0 <= beta <= 1;
// -1 < g < 1.
void ExpectValidMedium(const Medium& m, const char* name) {
  for (int c = 0; c < 3; ++c) {
    EXPECT_TRUE(std::isfinite(m.sigma_t[c])) << name;
    EXPECT_GT(m.sigma_t[c], 0.0) << name;
    EXPECT_GE(m.albedo[c], 0.0) << name;
    EXPECT_LE(m.albedo[c], 1.0) << name;
    EXPECT_GE(m.phase.beta[c], 0.0) << name;
    EXPECT_LE(m.phase.beta[c], 1.0) << name;
    // Also inside the optimiser's reach, |g| < 0.99 (parameter_transforms.h).
    EXPECT_LT(std::abs(m.phase.g1[c]), 0.99) << name;
    EXPECT_LT(std::abs(m.phase.g2[c]), 0.99) << name;
  }
}

Rgb ReducedScattering(const Medium& m) {
  return m.albedo * m.sigma_t * (1.0 - TwoLobeMeanCosine(m.phase));
}
Rgb Absorption(const Medium& m) { return (1.0 - m.albedo) * m.sigma_t; }

TEST(LiteratureTest, AllMediaValid) {
  ExpectValidMedium(LiteratureEnamel(), "enamel");
  ExpectValidMedium(LiteratureDentin(), "dentin");
  ExpectValidMedium(LiteratureGums(), "gums");
  const Rgb cavity = LiteratureCavityAlbedo();
  EXPECT_GT(cavity.minCoeff(), 0.0);
  EXPECT_LT(cavity.maxCoeff(), 1.0);
}

TEST(LiteratureTest, EnamelIsMoreTranslucentThanDentin) {
  const Medium e = LiteratureEnamel(), d = LiteratureDentin();
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(1.0 / e.sigma_t[c], 1.0 / d.sigma_t[c]) << c;  // longer mean free path
    EXPECT_LT(ReducedScattering(e)[c], ReducedScattering(d)[c]) << c;
    EXPECT_LT(Absorption(e)[c], Absorption(d)[c]) << c;
    EXPECT_GT(e.albedo[c], d.albedo[c]) << c;
    EXPECT_GT(e.albedo[c], 0.95) << c;  // enamel absorbs very little
  }
}

TEST(LiteratureTest, DentinIsYellowerThanEnamel) {
  const Medium e = LiteratureEnamel(), d = LiteratureDentin();
  EXPECT_LT(d.albedo[2], d.albedo[0]);  // blue absorbed more than red
  EXPECT_LT(d.albedo[2], d.albedo[1]);
  EXPECT_LT(d.albedo[2] / d.albedo[0], e.albedo[2] / e.albedo[0]);
  // Enamel scatters blue most (its bluish opalescence).
  EXPECT_GT(e.sigma_t[2], e.sigma_t[1]);
  EXPECT_GT(e.sigma_t[1], e.sigma_t[0]);
}

TEST(LiteratureTest, PhaseIsStronglyForward) {
  for (const Medium& m : {LiteratureEnamel(), LiteratureDentin(), LiteratureGums()}) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_GT(m.phase.g1[c], 0.5);
      EXPECT_LT(m.phase.g2[c], 0.0);  // the second lobe carries the back-scattering
      EXPECT_GT(m.phase.beta[c], 0.5);
      EXPECT_GT(TwoLobeMeanCosine(m.phase)[c], 0.5);
    }
  }
  // Mean cosine matches Zijp et al. 1995's g = 0.68 for enamel at 633 nm.
  EXPECT_NEAR(TwoLobeMeanCosine(LiteratureEnamel().phase)[0], 0.68, 0.01);
}

// The similarity mapping must preserve what it claims to: mu_s' and mu_a.
TEST(LiteratureTest, SimilarMediumPreservesReducedScatteringAndAbsorption) {
  TwoLobePhase phase;
  phase.beta = Rgb(0.7, 0.8, 0.9);
  phase.g1 = Rgb(0.5, 0.8, 0.9);
  phase.g2 = Rgb(-0.2, 0.0, -0.5);
  const Rgb reduced(0.4, 1.5, 3.0), absorption(0.01, 0.2, 1.0);
  const Medium m = SimilarMedium(reduced, absorption, phase);
  EXPECT_LT((ReducedScattering(m) - reduced).abs().maxCoeff(), 1e-12);
  EXPECT_LT((Absorption(m) - absorption).abs().maxCoeff(), 1e-12);
  EXPECT_LT((ReducedAlbedo(m) - reduced / (reduced + absorption)).abs().maxCoeff(), 1e-12);
  // Hand check, channel 0: gbar = 0.7 * 0.5 - 0.3 * 0.2 = 0.29, mu_s = 0.4 / 0.71.
  EXPECT_NEAR(m.sigma_t[0], 0.4 / 0.71 + 0.01, 1e-12);
}

TEST(LiteratureTest, EnamelReproducesFriedReducedScattering) {
  // Fried et al. 1995 at 543 nm: mu_s = 10.5 /mm, g = 0.96 -> mu_s' = 0.42 /mm; dentin
  // 26 /mm, g = 0.93 -> 1.82 /mm.
  EXPECT_NEAR(ReducedScattering(LiteratureEnamel())[1], 0.42, 1e-12);
  EXPECT_NEAR(ReducedScattering(LiteratureDentin())[1], 1.82, 1e-12);
}

TEST(LiteratureTest, GumsArePinkRed) {
  const Medium g = LiteratureGums();
  // Haemoglobin: green absorbed most, red least.
  EXPECT_GT(Absorption(g)[1], Absorption(g)[2]);
  EXPECT_GT(Absorption(g)[2], Absorption(g)[0]);
  EXPECT_GT(g.albedo[0], g.albedo[1]);
  // Hand-computed: 2% blood, S = 0.8, 150 g/L Hb at 540 nm:
  // ln10 (0.8 * 53236 + 0.2 * 46592) * 150 / 64500 = 278.0 /cm -> 0.556 /mm, + 0.01 baseline.
  EXPECT_NEAR(Absorption(g)[1], 0.566, 1e-3);
  // Reduced scattering in the 1-3 /mm soft-tissue range, falling with wavelength.
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(ReducedScattering(g)[c], 1.0);
    EXPECT_LT(ReducedScattering(g)[c], 3.0);
  }
  EXPECT_LT(ReducedScattering(g)[0], ReducedScattering(g)[2]);
}

TEST(LiteratureTest, DiffusionReflectance) {
  EXPECT_EQ(DiffusionReflectance(0.0, 1.33), 0.0);
  // Hand-computed with F_dr(1.33) = 0.472357, A = 2.790444:
  //   alpha' = 0.9: s = 0.547723, R_d = 0.45 (1 + e^{-2.037853}) e^{-0.547723} = 0.294128.
  //   alpha' = 0.5: R_d = 0.074229.
  EXPECT_NEAR(DiffusionReflectance(0.9, 1.33), 0.294128, 1e-6);
  EXPECT_NEAR(DiffusionReflectance(0.5, 1.33), 0.074229, 1e-6);
  // Matched boundary: F_dr(1) = 0.0016, A = 1.0032; alpha' = 0.99 -> 0.746469.
  EXPECT_NEAR(DiffusionReflectance(0.99, 1.0), 0.746469, 1e-5);
  double previous = -1.0;
  for (int i = 0; i <= 100; ++i) {
    const double r = DiffusionReflectance(i / 100.0, 1.33);
    EXPECT_GT(r, previous);
    previous = r;
  }
}

TEST(LiteratureTest, CavityIsRedDominatedAndDarkerThanTeeth) {
  const Rgb cavity = LiteratureCavityAlbedo();
  EXPECT_GT(cavity[0], cavity[1]);
  EXPECT_GT(cavity[0], cavity[2]);
  EXPECT_LT(cavity.mean(), 0.5);
}

TEST(LiteratureTest, RefractiveIndices) {
  EXPECT_EQ(kEnamelEta, 1.631);
  EXPECT_EQ(kGumsEta, 1.33);
  EXPECT_EQ(Surface().eta, kEnamelEta);  // the Surface default is enamel's
}

}  // namespace
}  // namespace ivory
