// Literature defaults for the appearance parameters (physical values, lengths in mm, RGB),
// the optimiser's starting point and the base the synthetic generator perturbs for its truth.
// The published measurements (sources and numbers in literature.cc) are single wavelengths with
// a single-lobe asymmetry g; they are mapped to our RGB two-lobe media by the documented
// similarity relation below, which keeps the absorption and the reduced scattering coefficient.
#ifndef IVORY_MODEL_LITERATURE_H_
#define IVORY_MODEL_LITERATURE_H_

#include "model/medium.h"
#include "model/rgb.h"

namespace ivory {

// Refractive indices of the thin outer layers: enamel (Meng et al., as used by Velinov et al.
// 2018 §4.1) and gums (Velinov et al. 2018 §4.3, the index of water / soft tissue).
constexpr double kEnamelEta = 1.631;
constexpr double kGumsEta = 1.33;

// Representative wavelengths of the R, G, B channels, nm (the published lines at 632.8 and
// 543 nm fall on R and G).
inline constexpr double kChannelWavelengthNm[3] = {630.0, 540.0, 460.0};

// Similarity relation (e.g. Wyman, Patterson & Wilson 1989; Jensen et al. 2001): media with the
// same absorption mu_a and the same reduced scattering coefficient mu_s' = mu_s (1 - g) have
// nearly the same multiple-scattering appearance. Returns the medium with phase `phase`
// (mean cosine gbar = TwoLobeMeanCosine) and mu_s = mu_s' / (1 - gbar):
// sigma_t = mu_s + mu_a, albedo = mu_s / sigma_t. All inputs per channel, 1/mm.
Medium SimilarMedium(const Rgb& reduced_scattering, const Rgb& absorption,
                     const TwoLobePhase& phase);

// Reduced scattering albedo alpha' = mu_s' / (mu_s' + mu_a) of a medium, per channel.
Rgb ReducedAlbedo(const Medium& m);

// Total diffuse reflectance of a semi-infinite medium with reduced albedo alpha' under a
// boundary of index eta (classical dipole diffusion, Jensen et al. 2001 eq. for R_d with the
// Egan–Hilgeman fit of the diffuse Fresnel reflectance F_dr):
//   R_d = alpha'/2 (1 + exp(-4/3 A sqrt(3 (1 - alpha')))) exp(-sqrt(3 (1 - alpha'))),
//   A = (1 + F_dr) / (1 - F_dr), F_dr = -1.440/eta^2 + 0.710/eta + 0.668 + 0.0636 eta.
double DiffusionReflectance(double reduced_albedo, double eta);

Medium LiteratureEnamel();
Medium LiteratureDentin();
Medium LiteratureGums();
// Lambertian albedo of the oral-cavity proxy: the diffuse reflectance of the literature gums
// (Velinov et al. 2018 §4.3 derive the cavity's starting point "by using similarity theory"
// from the gingiva's scattering parameters).
Rgb LiteratureCavityAlbedo();

}  // namespace ivory

#endif  // IVORY_MODEL_LITERATURE_H_
