#include "solver/scene_evaluator.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "model/parameter_transforms.h"
#include "render/path_sampler.h"
#include "solver/distributed.h"

namespace ivory {

SceneEvaluator::SceneEvaluator(Scene scene, const SceneEvaluatorOptions& options)
    : options_(options), scene_(std::make_unique<Scene>(std::move(scene))) {
  layout_ = LayoutOf(*scene_);
  tracer_ = std::make_unique<VolumePathTracer>(*scene_);
  u_ = ToUnconstrained(PackParameters(*scene_, layout_), layout_);
  // A value on a bound that the transform reaches only at infinity (absorption 1, a clear
  // layer) would start where the sigmoid is flat to 1e-9 and never move: start such variables
  // inside |u| <= kMaxStartMagnitude instead (absorption 1 -> 0.9933).
  for (int i = 0; i < layout_.size(); ++i) {
    const ParameterKind kind = layout_.kind(i);
    if (kind == ParameterKind::kAbsorption || kind == ParameterKind::kBeta ||
        kind == ParameterKind::kDiffuseAlbedo || kind == ParameterKind::kG) {
      u_[i] = std::clamp(u_[i], -kMaxStartMagnitude, kMaxStartMagnitude);
    }
  }
  // The scene's values become exactly ToPhysical(u).
  std::vector<double> start = u_;
  u_.clear();
  SetUnconstrained(start.data());
  std::vector<int> all(num_photos());
  for (int i = 0; i < num_photos(); ++i) all[i] = i;
  normaliser_ = std::max(1.0, CountValid(all));
}

double SceneEvaluator::CountValid(const std::vector<int>& photos) const {
  double m = 0;
  for (int i : photos) {
    const Photo& photo = scene_->images[i];
    const size_t pixels = size_t(photo.image.width) * photo.image.height;
    if (photo.mask.pixels.empty()) {
      m += 3.0 * pixels;
      continue;
    }
    for (size_t p = 0; p < pixels; ++p) m += photo.mask.pixels[p] != 0 ? 3 : 0;
  }
  return m;
}

std::vector<double> SceneEvaluator::Unconstrained() const { return u_; }

void SceneEvaluator::set_dentin_interface_term(bool on) {
  if (on != options_.dentin_interface_term) ForgetEvaluations();
  options_.dentin_interface_term = on;
}

void SceneEvaluator::set_normaliser(double m) {
  if (m != normaliser_) ForgetEvaluations();
  normaliser_ = m;
}

void SceneEvaluator::set_seed(uint64_t seed) {
  if (seed != options_.render.seed) ForgetEvaluations();
  options_.render.seed = seed;
}

void SceneEvaluator::set_spp(int spp) {
  if (spp != options_.render.spp) ForgetEvaluations();
  options_.render.spp = spp;
}

void SceneEvaluator::SetUnconstrained(const double* u) {
  std::vector<double> new_u(u, u + layout_.size());
  if (new_u.size() != u_.size() ||
      std::memcmp(new_u.data(), u_.data(), new_u.size() * sizeof(double)) != 0) {
    ForgetEvaluations();
  }
  const std::vector<double> x = ToPhysical(new_u, layout_);
  std::vector<Eigen::Vector3d> old_weights;
  for (const Tooth& t : scene_->teeth) old_weights.push_back(t.dentin_weights);
  UnpackParameters(x, layout_, scene_.get());
  std::vector<std::pair<int, Eigen::Vector3d>> moves;  // one commit for all (EmbreeScene)
  for (size_t t = 0; t < scene_->teeth.size(); ++t) {
    if (scene_->teeth[t].dentin_weights != old_weights[t] || u_.empty()) {
      moves.emplace_back(static_cast<int>(t), scene_->teeth[t].dentin_weights);
    }
  }
  tracer_->mutable_embree()->SetDentinWeights(moves);
  u_ = std::move(new_u);
}

double BatchSumStandardError(const std::array<double, kLossBatches>& batches) {
  double mean = 0;
  for (double v : batches) mean += v / kLossBatches;
  double ss = 0;
  for (double v : batches) ss += (v - mean) * (v - mean);
  return std::sqrt(kLossBatches * ss / (kLossBatches - 1));
}

int SceneEvaluator::NumChunks(int photo) const {
  const Camera& camera = scene_->cameras[scene_->images[photo].camera_index];
  return RenderChunkCount(camera.width, camera.height, options_.chunk_tiles);
}

std::vector<PhotoEvaluation> SceneEvaluator::EvaluateChunks(int index,
                                                            const std::vector<int>& chunks,
                                                            bool gradient, bool keep_render) const {
  const Photo& photo = scene_->images[index];
  CHECK(!photo.image.pixels.empty()) << "photo " << photo.file << " is not loaded";
  const int width = photo.image.width, height = photo.image.height;
  const int tiles = RenderTileCount(width, height), num_chunks = NumChunks(index);
  // The chunks' tiles are traced in one pass of each kind (all threads busy however small a
  // chunk); a pixel's estimate and a tile's gradient do not depend on which others are traced.
  std::vector<int> slot(num_chunks, -1);  // chunk -> its place in `chunks`
  std::vector<char> traced(tiles, 0);
  for (size_t i = 0; i < chunks.size(); ++i) {
    CHECK(chunks[i] >= 0 && chunks[i] < num_chunks && slot[chunks[i]] < 0)
        << "chunk " << chunks[i] << " of " << num_chunks;
    slot[chunks[i]] = static_cast<int>(i);
    for (int t = chunks[i]; t < tiles; t += num_chunks) traced[t] = 1;
  }
  RenderOptions render = options_.render;
  render.traced_tiles = &traced;
  RenderStats image_stats, gradient_stats;
  const std::vector<Rgb> rendered =
      tracer_->RenderRadiance(photo.camera_index, photo.light_index, render, &image_stats);
  CHECK_EQ(rendered.size(), size_t(width) * height) << "photo " << photo.file;
  std::vector<PhotoEvaluation> out(chunks.size());
  std::vector<double> sums(chunks.size(), 0.0);
  std::vector<uint64_t> pixels(chunks.size(), 0);
  std::vector<Rgb> adjoint(rendered.size(), Rgb::Zero());
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int i = slot[RenderTileOf(x, y, width) % num_chunks];
      if (i < 0) continue;
      ++pixels[i];
      const size_t p = size_t(y) * width + x;
      if (keep_render) out[i].rendered.push_back(rendered[p]);
      if (!photo.mask.pixels.empty() && photo.mask.pixels[p] == 0) continue;
      const Rgb ref(photo.image.pixels[3 * p], photo.image.pixels[3 * p + 1],
                    photo.image.pixels[3 * p + 2]);
      const Rgb diff = rendered[p] - ref;
      const double term = diff.square().sum();
      sums[i] += term;
      out[i].batch_loss[p % kLossBatches] += term / normaliser_;
      adjoint[p] = 2.0 * diff / normaliser_;
    }
  }
  VolumePathTracer::TileGradients tile_gradients;
  if (gradient) {
    RenderOptions grad_options = render;
    if (options_.gradient_spp > 0) grad_options.spp = options_.gradient_spp;
    GradientPassOptions gopts;
    gopts.reuse_image_samples = options_.reuse_image_samples;
    gopts.dentin_interface_term = options_.dentin_interface_term;
    tracer_->RenderGradientByTile(photo.camera_index, photo.light_index, adjoint, layout_,
                                  grad_options, gopts, &tile_gradients, &gradient_stats);
  }
  uint64_t all_pixels = 0;
  for (uint64_t n : pixels) all_pixels += n;
  // A chunk's share of the passes' time and Embree queries: its share of the pixels.
  auto share = [&](const RenderStats& s, size_t i) {
    RenderStats c;
    const double f = all_pixels > 0 ? double(pixels[i]) / all_pixels : 0.0;
    c.seconds = s.seconds * f;
    c.rays = static_cast<uint64_t>(std::llround(double(s.rays) * f));
    c.paths = all_pixels > 0 ? s.paths / all_pixels * pixels[i] : 0;  // spp per pixel: exact
    c.threads_used = s.threads_used;
    return c;
  };
  for (size_t i = 0; i < chunks.size(); ++i) {
    out[i].loss = sums[i] / normaliser_;
    out[i].image_stats = share(image_stats, i);
    if (!gradient) continue;
    out[i].gradient_stats = share(gradient_stats, i);
    // The chunk's tiles' sums in tile order (for a photo of one chunk: RenderGradient's sum).
    std::vector<double> physical(layout_.size(), 0.0);
    for (int t = chunks[i]; t < tiles; t += num_chunks) {
      for (const auto& [index_in_layout, value] : tile_gradients[t]) {
        physical[index_in_layout] += value;
      }
      if (!tile_gradients[t].empty()) out[i].tile_gradients.push_back(tile_gradients[t]);
    }
    out[i].gradient_physical = std::move(physical);
  }
  return out;
}

namespace {

void AddStats(const RenderStats& s, RenderStats* total) {
  total->seconds += s.seconds;
  total->paths += s.paths;
  total->rays += s.rays;
  total->threads_used = std::max(total->threads_used, s.threads_used);
}

}  // namespace

PhotoEvaluation SceneEvaluator::CombineChunks(int index, std::vector<PhotoEvaluation> chunks,
                                              bool gradient, bool keep_render) const {
  CHECK_EQ(static_cast<int>(chunks.size()), NumChunks(index)) << "photo " << index;
  std::vector<Rgb> rendered;
  if (keep_render && chunks.size() > 1) {
    // The chunks' pixels, each chunk's in row-major order, back in their places.
    const Photo& photo = scene_->images[index];
    const int width = photo.image.width, height = photo.image.height;
    rendered.assign(size_t(width) * height, Rgb::Zero());
    std::vector<size_t> next(chunks.size(), 0);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const int c = RenderTileOf(x, y, width) % static_cast<int>(chunks.size());
        rendered[size_t(y) * width + x] = chunks[c].rendered[next[c]++];
      }
    }
  }
  // The first chunk's sums are the start, so that a photo of one chunk is that chunk exactly.
  PhotoEvaluation out = std::move(chunks[0]);
  for (size_t c = 1; c < chunks.size(); ++c) {
    const PhotoEvaluation& e = chunks[c];
    out.loss += e.loss;
    for (int b = 0; b < kLossBatches; ++b) out.batch_loss[b] += e.batch_loss[b];
    for (size_t i = 0; i < e.gradient_physical.size(); ++i) {
      out.gradient_physical[i] += e.gradient_physical[i];
    }
    out.tile_gradients.insert(out.tile_gradients.end(), e.tile_gradients.begin(),
                              e.tile_gradients.end());
    AddStats(e.image_stats, &out.image_stats);
    AddStats(e.gradient_stats, &out.gradient_stats);
  }
  if (!rendered.empty()) out.rendered = std::move(rendered);
  if (gradient) out.gradient_u = ChainToUnconstrained(out.gradient_physical, u_, layout_);
  return out;
}

PhotoEvaluation SceneEvaluator::EvaluatePhoto(int index, bool gradient, bool keep_render) const {
  if (!keep_render) {
    const auto stored = stored_.find(index);
    if (stored != stored_.end() && (!gradient || !stored->second.gradient_u.empty())) {
      PhotoEvaluation e = stored->second;
      if (!gradient) e.gradient_u.clear(), e.gradient_physical.clear();
      return e;
    }
  }
  std::vector<int> all(NumChunks(index));
  for (int c = 0; c < NumChunks(index); ++c) all[c] = c;
  return CombineChunks(index, EvaluateChunks(index, all, gradient, keep_render), gradient,
                       keep_render);
}

namespace {

void PackStats(const RenderStats& s, std::vector<double>* out) {
  out->insert(out->end(), {s.seconds, double(s.paths), double(s.rays), double(s.threads_used)});
}

RenderStats UnpackStats(const double* v) {
  RenderStats s;
  s.seconds = v[0];
  s.paths = static_cast<uint64_t>(v[1]);
  s.rays = static_cast<uint64_t>(v[2]);
  s.threads_used = static_cast<int>(v[3]);
  return s;
}

// One photo's evaluation as doubles: ρ_i, the batch losses, both passes' stats, then the
// physical gradient, its tiles' terms (the number of tiles, then each tile's length and
// (index, value) pairs) and the render when present (each after its length). ∂ρ_i/∂u is not sent:
// the receiver derives it from the physical gradient exactly as the sender did.
std::vector<double> Pack(const PhotoEvaluation& e) {
  std::vector<double> out;
  out.push_back(e.loss);
  out.insert(out.end(), e.batch_loss.begin(), e.batch_loss.end());
  PackStats(e.image_stats, &out);
  PackStats(e.gradient_stats, &out);
  out.push_back(static_cast<double>(e.gradient_physical.size()));
  out.insert(out.end(), e.gradient_physical.begin(), e.gradient_physical.end());
  out.push_back(static_cast<double>(e.tile_gradients.size()));
  for (const auto& tile : e.tile_gradients) {
    out.push_back(static_cast<double>(tile.size()));
    for (const auto& [index, value] : tile) out.insert(out.end(), {double(index), value});
  }
  out.push_back(static_cast<double>(e.rendered.size()));
  for (const Rgb& c : e.rendered) out.insert(out.end(), {c[0], c[1], c[2]});
  return out;
}

PhotoEvaluation Unpack(const std::vector<double>& v) {
  PhotoEvaluation e;
  size_t at = 0;
  e.loss = v[at++];
  for (int b = 0; b < kLossBatches; ++b) e.batch_loss[b] = v[at++];
  e.image_stats = UnpackStats(&v[at]);
  e.gradient_stats = UnpackStats(&v[at + 4]);
  at += 8;
  const size_t gradient = static_cast<size_t>(v[at++]);
  e.gradient_physical.assign(v.begin() + at, v.begin() + at + gradient);
  at += gradient;
  e.tile_gradients.resize(static_cast<size_t>(v[at++]));
  for (auto& tile : e.tile_gradients) {
    tile.resize(static_cast<size_t>(v[at++]));
    for (auto& [index, value] : tile) {
      index = static_cast<int>(v[at]);
      value = v[at + 1];
      at += 2;
    }
  }
  const size_t pixels = static_cast<size_t>(v[at++]);
  e.rendered.resize(pixels);
  for (size_t p = 0; p < pixels; ++p, at += 3) e.rendered[p] = Rgb(v[at], v[at + 1], v[at + 2]);
  CHECK_EQ(at, v.size()) << "PhotoEvaluation: malformed message";
  return e;
}

}  // namespace

Eigen::MatrixXd SceneEvaluator::GradientNoiseCovariance(const std::vector<int>& photos,
                                                        const std::vector<int>& parameters) const {
  const int n = static_cast<int>(parameters.size());
  std::vector<int> column(layout_.size(), -1);  // layout index -> its place in `parameters`
  for (int a = 0; a < n; ++a) column[parameters[a]] = a;
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g(n);
  std::vector<int> touched;
  for (const PhotoEvaluation& e : EvaluatePhotos(photos, true)) {
    for (const auto& tile : e.tile_gradients) {
      touched.clear();
      for (const auto& [index, value] : tile) {
        const int a = column[index];
        if (a < 0) continue;
        g[a] = value * PhysicalDerivative(layout_.kind(index), u_[index]);
        touched.push_back(a);
      }
      for (int a : touched) {
        for (int b : touched) covariance(a, b) += g[a] * g[b];
      }
    }
  }
  return covariance;
}

std::vector<PhotoEvaluation> SceneEvaluator::EvaluatePhotos(const std::vector<int>& photos,
                                                            bool gradient, bool keep_render) const {
  // Every process holds the same stored results, so all agree on what is missing.
  std::vector<int> missing;
  for (int photo : photos) {
    const auto stored = stored_.find(photo);
    const bool listed = std::find(missing.begin(), missing.end(), photo) != missing.end();
    if (!listed && (keep_render || stored == stored_.end() ||
                    (gradient && stored->second.gradient_u.empty()))) {
      missing.push_back(photo);
    }
  }
  // The items shared out: every chunk of every missing photo, photo by photo.
  std::vector<std::pair<int, int>> items;  // (photo, chunk)
  for (int photo : missing) {
    for (int c = 0; c < NumChunks(photo); ++c) items.emplace_back(photo, c);
  }
  // This process's chunks of each photo, evaluated together when the first is asked for.
  const ProcessGroup& group = ProcessGroup::World();
  std::map<int, std::vector<int>> mine;  // photo -> this process's chunks, ascending
  for (size_t k = 0; k < items.size(); ++k) {
    if (group.OwnerOf(static_cast<int>(k)) == group.rank()) {
      mine[items[k].first].push_back(items[k].second);
    }
  }
  std::map<int, std::vector<PhotoEvaluation>> evaluated;
  const std::vector<std::vector<double>> messages =
      group.GatherItems(static_cast<int>(items.size()), [&](int k) {
        const auto [photo, chunk] = items[k];
        const std::vector<int>& chunks = mine.at(photo);
        if (!evaluated.count(photo)) {
          evaluated[photo] = EvaluateChunks(photo, chunks, gradient, keep_render);
        }
        const size_t at = std::find(chunks.begin(), chunks.end(), chunk) - chunks.begin();
        return Pack(evaluated[photo][at]);
      });
  std::map<int, PhotoEvaluation> fresh;
  for (size_t k = 0; k < items.size();) {
    const int photo = items[k].first;
    std::vector<PhotoEvaluation> chunks;
    for (; k < items.size() && items[k].first == photo; ++k) chunks.push_back(Unpack(messages[k]));
    fresh[photo] = CombineChunks(photo, std::move(chunks), gradient, keep_render);
  }
  std::vector<PhotoEvaluation> out;
  for (int photo : photos) {
    const auto f = fresh.find(photo);
    out.push_back(f != fresh.end() ? f->second : EvaluatePhoto(photo, gradient));
  }
  if (!keep_render) {
    for (auto& [photo, e] : fresh) stored_[photo] = std::move(e);
  }
  return out;
}

std::array<double, kLossBatches> SceneEvaluator::VarianceFreeBatchLoss(
    const std::vector<int>& photos, bool* finite) {
  const uint64_t seed = options_.render.seed;
  const int spp = options_.render.spp;
  std::vector<std::vector<PhotoEvaluation>> halves;
  set_spp(std::max(1, spp / 2));
  for (uint64_t stream : {0x5851f42d4c957f2dull, 0x14057b7ef767814full}) {
    set_seed(MixBits(seed ^ stream));
    halves.push_back(EvaluatePhotos(photos, false, /*keep_render=*/true));
  }
  set_spp(spp);
  set_seed(seed);
  std::array<double, kLossBatches> batches{};
  for (size_t i = 0; i < photos.size(); ++i) {
    const Photo& photo = scene_->images[photos[i]];
    const std::vector<Rgb>& a = halves[0][i].rendered;
    const std::vector<Rgb>& b = halves[1][i].rendered;
    CHECK(a.size() == b.size() && a.size() * 3 == photo.image.pixels.size())
        << "photo " << photo.file << ": the renders do not match the photo";
    for (size_t p = 0; p < a.size(); ++p) {
      if (!photo.mask.pixels.empty() && photo.mask.pixels[p] == 0) continue;
      const Rgb ref(photo.image.pixels[3 * p], photo.image.pixels[3 * p + 1],
                    photo.image.pixels[3 * p + 2]);
      const double term = ((a[p] - ref) * (b[p] - ref)).sum();
      *finite = *finite && std::isfinite(term);
      batches[p % kLossBatches] += term / normaliser_;
    }
  }
  return batches;
}

}  // namespace ivory
