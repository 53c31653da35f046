// Fresnel reflectance of the thin dielectric layer on enamel and gums (ARCHITECTURE.md §3,
// paper eq. 1-2).
#ifndef IVORY_MODEL_FRESNEL_H_
#define IVORY_MODEL_FRESNEL_H_

namespace ivory {

// Exact unpolarised dielectric Fresnel reflectance (Rs + Rp) / 2 for light entering a medium
// of index eta >= 1 from index 1, with cos_i = |cos of the incidence angle| (clamped to [0, 1]).
// The thin layer does not refract, so the same value is used from either side and there is no
// total internal reflection. eta == 1 gives 0; cos_i == 0 (grazing) gives 1.
double FresnelDielectric(double cos_i, double eta);

}  // namespace ivory

#endif  // IVORY_MODEL_FRESNEL_H_
