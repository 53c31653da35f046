#include "model/literature.h"

#include <cmath>

#include "model/henyey_greenstein.h"

namespace ivory {
namespace {

// ---- The two-lobe shape shared by every literature medium ----
// A strong forward lobe plus a weak backward lobe. Zijp, ten Bosch & Groenhuis 1995, "HeNe-laser
// light scattering by human dental enamel", J. Dent. Res. 74(12), measured the scattering
// function of thin enamel slabs directly: g = 0.68 at 633 nm, forward-peaked (prisms) with a
// back-scattering part (crystals). beta = 0.85, g1 = 0.85, g2 = -0.3 has mean cosine
// 0.85 * 0.85 - 0.15 * 0.3 = 0.6775, that value. Dentin and gums reuse the shape: their sources
// report only a single g, which the similarity relation absorbs into mu_s.
TwoLobePhase LiteraturePhase() {
  TwoLobePhase p;
  p.beta = Rgb::Constant(0.85);
  p.g1 = Rgb::Constant(0.85);
  p.g2 = Rgb::Constant(-0.3);
  return p;
}

// Fried, Glena, Featherstone & Seka 1995, "Nature of light scattering in dental enamel and
// dentin at visible and near-infrared wavelengths", Applied Optics 34(7) 1278-1285 (values as
// reported there in 1/cm, divided by 10 here for 1/mm):
//   enamel: mu_s ~ 105 /cm at 543 nm and ~ 60 /cm at 632 nm, g ~ 0.96-0.97, mu_a <~ 1 /cm;
//   dentin: mu_s ~ 260 /cm (543-632 nm), g ~ 0.93-0.94, mu_a ~ 3-4 /cm.
// Used directly with g ~ 0.96, these would make a photon scatter tens to hundreds of times per
// millimetre-scale crossing; the similarity relation keeps mu_s' and mu_a (what a photograph
// of multiply scattered light is sensitive to) with the moderate mean cosine above, cutting
// the number of scattering events by (1 - 0.6775) / (1 - 0.96) ~ 8.

// Enamel. R and G are Fried's 632 and 543 nm lines. B (460 nm) is the power law through those
// two values, mu_s ~ lambda^-3.69, extrapolated: enamel's short-wavelength scattering is what
// makes it look bluish and opalescent. Spitzer & ten Bosch 1975, "The absorption and scattering
// of light in bovine and human dental enamel", Calcif. Tissue Res. 17, 129-137, likewise find
// scattering rising towards short wavelengths and visible absorption small, its main band
// (organic component) at 270 nm in the UV; we take mu_a well under Fried's 1 /cm bound and
// rising towards blue (the tail of that UV band).
// 19.36 = 10.5 (543 / 460)^3.69, 3.69 = ln(10.5 / 6.0) / ln(632 / 543).
constexpr double kEnamelMuS[3] = {6.0, 10.5, 19.36};  // 1/mm
constexpr double kEnamelG[3] = {0.97, 0.96, 0.96};
constexpr double kEnamelMuA[3] = {0.02, 0.03, 0.05};  // 1/mm

// Dentin: Fried's mu_s and g at R and G; B takes G's values (not measured there). mu_a R, G
// from Fried's 3-4 /cm. Blue absorption is not measured there; dentin's yellow colour
// (the reason teeth look yellower where enamel is thin) requires it to be markedly higher,
// and we double it relative to green.
constexpr double kDentinMuS[3] = {26.0, 26.0, 26.0};  // 1/mm
constexpr double kDentinG[3] = {0.94, 0.93, 0.93};
constexpr double kDentinMuA[3] = {0.3, 0.4, 0.8};  // 1/mm

// Gums (oral mucosa). Jacques 2013, "Optical properties of biological tissues: a review",
// Phys. Med. Biol. 58 R37, and Bashkatov, Genina & Tuchin 2011 (J. Innov. Opt. Health Sci. 4)
// give soft-tissue reduced scattering of ~1-3 /mm in the visible, falling as a power law
// mu_s' = a (lambda / 500 nm)^-b with b ~ 1-1.5. We take a = 2.0 /mm, b = 1.4.
constexpr double kGumsReducedScatteringAt500 = 2.0;  // 1/mm
constexpr double kGumsScatteringPower = 1.4;
// Absorption: blood (gingiva is highly vascular) over a small bloodless baseline. Molar
// extinction of oxy-/deoxy-haemoglobin (Prahl's compilation, omlc.org/spectra/hemoglobin,
// cm^-1/M) at 630, 540, 460 nm; 150 g/L haemoglobin of 64500 g/mol; saturation 0.8;
// blood volume fraction 2%; mu_a = ln(10) eps C. Green absorbs most (Q bands), red least:
// that is what makes gums pink-red.
constexpr double kHbO2Extinction[3] = {610.0, 53236.0, 33209.2};
constexpr double kHbExtinction[3] = {5148.8, 46592.0, 16156.4};
constexpr double kHaemoglobinMolar = 150.0 / 64500.0;  // mol/L
constexpr double kOxygenSaturation = 0.8;
constexpr double kBloodVolumeFraction = 0.02;
constexpr double kTissueBaselineMuA = 0.01;  // 1/mm

Rgb FromArray(const double (&v)[3]) { return Rgb(v[0], v[1], v[2]); }

Rgb ReducedScattering(const double (&mu_s)[3], const double (&g)[3]) {
  return FromArray(mu_s) * (1.0 - FromArray(g));
}

}  // namespace

Medium SimilarMedium(const Rgb& reduced_scattering, const Rgb& absorption,
                     const TwoLobePhase& phase) {
  const Rgb mu_s = reduced_scattering / (1.0 - TwoLobeMeanCosine(phase));
  Medium m;
  m.sigma_t = mu_s + absorption;
  m.albedo = mu_s / m.sigma_t;
  m.phase = phase;
  return m;
}

Rgb ReducedAlbedo(const Medium& m) {
  const Rgb reduced_scattering = m.albedo * m.sigma_t * (1.0 - TwoLobeMeanCosine(m.phase));
  const Rgb absorption = (1.0 - m.albedo) * m.sigma_t;
  return reduced_scattering / (reduced_scattering + absorption);
}

double DiffusionReflectance(double reduced_albedo, double eta) {
  const double f_dr = -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta;
  const double a = (1.0 + f_dr) / (1.0 - f_dr);
  const double s = std::sqrt(3.0 * (1.0 - reduced_albedo));
  return 0.5 * reduced_albedo * (1.0 + std::exp(-4.0 / 3.0 * a * s)) * std::exp(-s);
}

Medium LiteratureEnamel() {
  return SimilarMedium(ReducedScattering(kEnamelMuS, kEnamelG), FromArray(kEnamelMuA),
                       LiteraturePhase());
}

Medium LiteratureDentin() {
  return SimilarMedium(ReducedScattering(kDentinMuS, kDentinG), FromArray(kDentinMuA),
                       LiteraturePhase());
}

Medium LiteratureGums() {
  Rgb reduced_scattering, absorption;
  for (int c = 0; c < 3; ++c) {
    reduced_scattering[c] = kGumsReducedScatteringAt500 *
                            std::pow(kChannelWavelengthNm[c] / 500.0, -kGumsScatteringPower);
    const double eps =
        kOxygenSaturation * kHbO2Extinction[c] + (1.0 - kOxygenSaturation) * kHbExtinction[c];
    const double blood_mu_a_per_cm = std::log(10.0) * eps * kHaemoglobinMolar;
    absorption[c] = kTissueBaselineMuA + kBloodVolumeFraction * blood_mu_a_per_cm / 10.0;
  }
  return SimilarMedium(reduced_scattering, absorption, LiteraturePhase());
}

Rgb LiteratureCavityAlbedo() {
  const Rgb reduced_albedo = ReducedAlbedo(LiteratureGums());
  Rgb albedo;
  for (int c = 0; c < 3; ++c) albedo[c] = DiffusionReflectance(reduced_albedo[c], kGumsEta);
  return albedo;
}

}  // namespace ivory
