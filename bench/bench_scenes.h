// Scenes and measurements shared by render_bench and gradient_bench: synthetic captures built in
// memory (no disk), Embree's raw incoherent ray rate on the same geometry (the ceiling of
// ARCHITECTURE.md §8), and per-benchmark totals for the summary tables printed after the run.
#ifndef IVORY_BENCH_BENCH_SCENES_H_
#define IVORY_BENCH_BENCH_SCENES_H_

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>

#include "data/scene.h"
#include "data/scene_parameters.h"
#include "data/synthetic_capture.h"
#include "model/constants.h"
#include "model/parameter_layout.h"
#include "render/renderer.h"
#include "render/volume_path_tracer.h"

namespace ivory {
namespace bench {

// Small images so that one pass takes a fraction of a second on a laptop core.
constexpr int kWidth = 64;
constexpr int kHeight = 48;
constexpr int kSpp = 4;
// ivory_synth's default photo size: BM_CaptureImagePass renders the incisor at it.
constexpr int kCaptureWidth = 128;
constexpr int kCaptureHeight = 96;
constexpr uint64_t kSeed = 1;
// Rays per thread and batch of the raw Embree measurement.
constexpr int kRawRaysPerThread = 1 << 16;

// Every core, as the renderer's threads = 0 means.
inline int AllThreads() { return std::max(1, tbb::this_task_arena::max_concurrency()); }

// The thread counts benchmarked: 1 and every core (once when there is only one).
inline std::vector<int> ThreadCounts() {
  std::vector<int> t = {1};
  if (AllThreads() > 1) t.push_back(AllThreads());
  return t;
}

struct BenchScene {
  Scene scene;
  ParameterLayout layout;
  std::unique_ptr<VolumePathTracer> tracer;
  Eigen::AlignedBox3d teeth_box;  // of the enamel meshes
  int texture_size = 0;           // N of an N x N absorption texture on every tooth; 0: none
};

// texture_size of GetScene: a constant absorption of 0.95 (the value of the textures' texels),
// so that its paths are those of the textured scenes.
constexpr int kConstantAbsorption = -1;
constexpr double kTexelAbsorption = 0.95;

// The synthetic capture of `teeth` (1 or 14) at the bench resolution, one camera ("center")
// and one light, with the literature parameters; with texture_size > 0 every tooth's surface
// gets an N x N absorption texture of 0.95 (the synthetic teeth have UVs), with
// kConstantAbsorption the constant absorption 0.95. Built once, cached.
// width x height other than the bench resolution: the capture at that size (kCapture*).
inline const BenchScene& GetScene(int teeth, int texture_size = 0, int width = kWidth,
                                  int height = kHeight) {
  static std::map<std::tuple<int, int, int, int>, std::unique_ptr<BenchScene>> cache;
  auto& slot = cache[{teeth, texture_size, width, height}];
  if (slot) return *slot;
  SyntheticCaptureOptions options;
  options.teeth = teeth;
  options.cameras = 1;
  options.lights = 1;
  options.width = width;
  options.height = height;
  options.spp = kSpp;
  options.seed = kSeed;
  auto bench = std::make_unique<BenchScene>();
  Scene truth;
  std::string error;
  if (!BuildSyntheticCapture(options, &bench->scene, &truth, &error)) {
    std::fprintf(stderr, "BuildSyntheticCapture(teeth=%d): %s\n", teeth, error.c_str());
    std::exit(1);
  }
  for (Tooth& tooth : bench->scene.teeth) {
    if (texture_size > 0) {
      if (!tooth.enamel_mesh.has_uvs()) {
        std::fprintf(stderr, "tooth %s has no UVs: cannot texture it\n", tooth.name.c_str());
        std::exit(1);
      }
      Surface& s = tooth.surface;
      s.texture_file = "bench_" + std::to_string(texture_size) + ".exr";  // never read
      s.texture.width = s.texture.height = texture_size;
      s.texture.texels.assign(size_t(texture_size) * texture_size, Rgb::Constant(kTexelAbsorption));
    } else if (texture_size == kConstantAbsorption) {
      tooth.surface.absorption = Rgb::Constant(kTexelAbsorption);
    }
    for (const Eigen::Vector3d& p : tooth.enamel_mesh.positions) bench->teeth_box.extend(p);
  }
  bench->texture_size = texture_size;
  bench->layout = LayoutOf(bench->scene);
  bench->tracer = std::make_unique<VolumePathTracer>(bench->scene);
  slot = std::move(bench);
  return *slot;
}

inline RenderOptions BenchOptions(int threads) {
  RenderOptions o;
  o.spp = kSpp;
  o.seed = kSeed;
  o.threads = threads;
  return o;
}

// ---- Embree's raw rate: incoherent rays from random points on a sphere around the teeth toward
// random points in their bounding box, traced with bare rtcIntersect1 (no refinement, no
// shading). Rays are generated before timing, so only Embree is measured.

struct RawRay {
  float org[3];
  float dir[3];
};

inline std::vector<RawRay> MakeRawRays(const Eigen::AlignedBox3d& box, uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d center = box.center();
  const double radius = box.diagonal().norm();  // the sphere encloses the box with room
  std::vector<RawRay> rays(count);
  for (RawRay& r : rays) {
    const double z = 1 - 2 * u(rng), phi = 2 * kPi * u(rng);
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    const Eigen::Vector3d o =
        center + radius * Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z);
    const Eigen::Vector3d target =
        box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const Eigen::Vector3d d = (target - o).normalized();
    for (int k = 0; k < 3; ++k) {
      r.org[k] = static_cast<float>(o[k]);
      r.dir[k] = static_cast<float>(d[k]);
    }
  }
  return rays;
}

// Traces every ray once; returns the number of hits.
inline uint64_t TraceRaw(RTCScene scene, const std::vector<RawRay>& rays) {
  uint64_t hits = 0;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (const RawRay& r : rays) {
    RTCRayHit rh;
    rh.ray.org_x = r.org[0];
    rh.ray.org_y = r.org[1];
    rh.ray.org_z = r.org[2];
    rh.ray.dir_x = r.dir[0];
    rh.ray.dir_y = r.dir[1];
    rh.ray.dir_z = r.dir[2];
    rh.ray.tnear = 0.f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.time = 0.f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

// Per-thread ray sets of one scene (each thread its own random stream), built once.
inline const std::vector<std::vector<RawRay>>& RawRays(int teeth, int threads) {
  static std::map<std::pair<int, int>, std::vector<std::vector<RawRay>>> cache;
  auto& rays = cache[{teeth, threads}];
  if (rays.empty()) {
    const BenchScene& s = GetScene(teeth);
    for (int t = 0; t < threads; ++t) {
      rays.push_back(MakeRawRays(s.teeth_box, 1000 + t, kRawRaysPerThread));
    }
  }
  return rays;
}

// CPU time of the whole process (every thread): on a shared machine the wall-clock rates
// depend on what else runs, rates per CPU-second much less.
inline double ProcessCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct RawBatch {
  double seconds = 0;      // wall
  double cpu_seconds = 0;  // process CPU
  uint64_t rays = 0;
  uint64_t hits = 0;
  void Merge(const RawBatch& o) {
    seconds += o.seconds;
    cpu_seconds += o.cpu_seconds;
    rays += o.rays;
    hits += o.hits;
  }
  double RaysPerSecond() const { return rays / seconds; }
  double RaysPerCpuSecond() const { return rays / cpu_seconds; }
};

// One batch: every thread traces its own rays; wall time of the whole.
inline RawBatch TraceRawBatch(int teeth, int threads) {
  const std::vector<std::vector<RawRay>>& rays = RawRays(teeth, threads);
  const RTCScene scene = GetScene(teeth).tracer->embree().handle();
  std::vector<uint64_t> hits(threads, 0);
  const double cpu_start = ProcessCpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  if (threads == 1) {
    hits[0] = TraceRaw(scene, rays[0]);
  } else {
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t) {
      workers.emplace_back([&, t] { hits[t] = TraceRaw(scene, rays[t]); });
    }
    for (std::thread& w : workers) w.join();
  }
  RawBatch b;
  b.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  b.cpu_seconds = ProcessCpuSeconds() - cpu_start;
  for (int t = 0; t < threads; ++t) {
    b.rays += rays[t].size();
    b.hits += hits[t];
  }
  return b;
}

// Raw batches for at least `min_seconds` of wall time.
inline RawBatch MeasureEmbreeRaw(int teeth, int threads, double min_seconds) {
  RawBatch total;
  while (total.seconds < min_seconds) total.Merge(TraceRawBatch(teeth, threads));
  return total;
}

// ---- Totals of the passes run by the benchmarks, for the summaries.

struct PassTotals {
  double seconds = 0;      // wall time of the passes (RenderStats::seconds)
  double cpu_seconds = 0;  // process CPU time around the passes
  uint64_t paths = 0;
  uint64_t rays = 0;
  int calls = 0;
  void Add(const RenderStats& s) {
    seconds += s.seconds;
    paths += s.paths;
    rays += s.rays;
    ++calls;
  }
  void Merge(const PassTotals& o) {
    seconds += o.seconds;
    cpu_seconds += o.cpu_seconds;
    paths += o.paths;
    rays += o.rays;
    calls += o.calls;
  }
  double MpathsPerSecond() const { return paths / seconds * 1e-6; }
  double MraysPerSecond() const { return rays / seconds * 1e-6; }
  double MraysPerCpuSecond() const { return rays / cpu_seconds * 1e-6; }
  double RaysPerPath() const { return double(rays) / paths; }
  double SecondsPerPass() const { return seconds / calls; }
  // CPU time per Embree query of ours, and per camera path.
  double CpuNanosecondsPerRay() const { return cpu_seconds / rays * 1e9; }
  double CpuMicrosecondsPerPath() const { return cpu_seconds / paths * 1e6; }
};

// Median of a list of values (the mean of the two middle ones for an even count).
inline double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Keyed by (benchmark kind, teeth or texture size, threads).
using ResultKey = std::tuple<std::string, int, int>;
// One entry per invocation of a benchmark function (the library invokes it several times:
// while it sizes the iteration count, and once per repetition). The summaries report medians
// over invocations: on a shared machine a burst of load then spoils one entry, not the figure.
struct Result {
  std::vector<PassTotals> passes;
  std::vector<RawBatch> embree;  // raw Embree batches of the same invocation (may be empty)
  void Add(const PassTotals& pass, const RawBatch& raw) {
    if (pass.calls == 0) return;
    passes.push_back(pass);
    embree.push_back(raw);
  }
  int invocations() const { return static_cast<int>(passes.size()); }
  // Median over the invocations of f(pass, embree).
  template <class F>
  double MedianOf(F&& f) const {
    std::vector<double> v;
    for (size_t i = 0; i < passes.size(); ++i) v.push_back(f(passes[i], embree[i]));
    return Median(v);
  }
};
inline std::map<ResultKey, Result>& Results() {
  static std::map<ResultKey, Result> results;
  return results;
}

// Counters of a pass. With `embree` (measured on the same scene and thread count, just before
// and after the pass), its ratios to the raw rate: by wall time, and by CPU time.
inline void SetPassCounters(benchmark::State& state, const PassTotals& t, int threads,
                            const RawBatch* embree) {
  state.counters["Mpaths/s"] = t.MpathsPerSecond();
  state.counters["Mrays/s"] = t.MraysPerSecond();
  state.counters["rays/path"] = t.RaysPerPath();
  state.counters["cpu_ns/ray"] = t.CpuNanosecondsPerRay();
  state.counters["cpu_us/path"] = t.CpuMicrosecondsPerPath();
  state.counters["cpu_util"] = t.cpu_seconds / (t.seconds * threads);
  if (embree) {
    state.counters["fraction_of_embree"] = t.MraysPerSecond() * 1e6 / embree->RaysPerSecond();
    state.counters["fraction_of_embree_cpu"] =
        t.MraysPerCpuSecond() * 1e6 / embree->RaysPerCpuSecond();
  }
}

// Runs `pass` (returning its RenderStats) until the state stops, with raw Embree measurements
// of the scene just before and after (outside the timed loop); records the totals under `key`.
template <class Pass>
void RunPass(benchmark::State& state, const ResultKey& key, int teeth, int threads, Pass&& pass) {
  RawBatch embree;
  if (teeth > 0) {
    TraceRawBatch(teeth, threads);  // build the rays, warm the caches
    embree.Merge(MeasureEmbreeRaw(teeth, threads, 0.1));
  }
  PassTotals totals;
  for (auto _ : state) {
    const double cpu_start = ProcessCpuSeconds();
    const RenderStats stats = pass();
    totals.cpu_seconds += ProcessCpuSeconds() - cpu_start;
    totals.Add(stats);
  }
  // After the loop the benchmark's timer is stopped.
  if (teeth > 0) embree.Merge(MeasureEmbreeRaw(teeth, threads, 0.1));
  SetPassCounters(state, totals, threads, teeth > 0 ? &embree : nullptr);
  Results()[key].Add(totals, embree);
}

// The image pass of the center camera lit by the first light.
inline void RunImagePass(benchmark::State& state, int teeth, int threads) {
  const BenchScene& s = GetScene(teeth);
  const RenderOptions options = BenchOptions(threads);
  RunPass(state, ResultKey{"image", teeth, threads}, teeth, threads, [&] {
    RenderStats stats;
    std::vector<Rgb> image = s.tracer->RenderRadiance(0, 0, options, &stats);
    benchmark::DoNotOptimize(image.data());
    return stats;
  });
}

// The same pass on the single incisor at ivory_synth's default 128x96 (48 tiles of 16 x 16),
// what `ivory_render --threads=T` does per photo: the wall-clock scaling with threads.
inline void RunCaptureImagePass(benchmark::State& state, int threads) {
  const BenchScene& s = GetScene(1, 0, kCaptureWidth, kCaptureHeight);
  const RenderOptions options = BenchOptions(threads);
  RunPass(state, ResultKey{"capture", 1, threads}, 1, threads, [&] {
    RenderStats stats;
    std::vector<Rgb> image = s.tracer->RenderRadiance(0, 0, options, &stats);
    benchmark::DoNotOptimize(image.data());
    return stats;
  });
}

}  // namespace bench
}  // namespace ivory

#endif  // IVORY_BENCH_BENCH_SCENES_H_
