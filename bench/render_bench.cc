// Throughput of the image pass against Embree's own ceiling (ARCHITECTURE.md §8): the raw
// incoherent rtcIntersect1 rate on the same geometry and thread count, and the image pass of the
// volumetric path tracer in camera paths and Embree queries per second.
//
//   BM_EmbreeRaw/TEETH/THREADS   raw rtcIntersect1 rate ("rays/s")
//   BM_ImagePass/TEETH/THREADS   RenderRadiance of camera "center", light 0 ("Mpaths/s",
//                                "Mrays/s", "fraction_of_embree")
//   BM_ReplayedRays/TEETH        the image pass's own rays replayed with bare Embree ("ceiling")
//   BM_DentinPointQuery/TEETH    the blend's closest-point query to the dentin ("queries/s")
//   BM_SetDentinWeights/TEETH/BATCH  moving every tooth's dentin, as a fit's evaluation point does
// TEETH is 1 (single incisor + backdrop) or 14 (upper jaw + gums + cavity); THREADS is 1 and
// every core. A summary table follows the benchmark output.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "bench/bench_scenes.h"

namespace ivory {
namespace bench {
namespace {

void SceneThreadArgs(benchmark::internal::Benchmark* b) {
  for (int teeth : {1, 14}) {
    for (int threads : ThreadCounts()) b->Args({teeth, threads});
  }
}

void BM_EmbreeRaw(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  TraceRawBatch(teeth, threads);  // builds the scene and the rays outside the timed loop
  RawBatch total;
  for (auto _ : state) total.Merge(TraceRawBatch(teeth, threads));
  state.counters["rays/s"] = total.RaysPerSecond();
  state.counters["rays/cpu_s"] = total.RaysPerCpuSecond();
  state.counters["hit_fraction"] = double(total.hits) / total.rays;
  state.counters["cpu_ns/ray"] = total.cpu_seconds / total.rays * 1e9;
  state.counters["cpu_util"] = total.cpu_seconds / (total.seconds * threads);
}
BENCHMARK(BM_EmbreeRaw)->Apply(SceneThreadArgs)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_ImagePass(benchmark::State& state) {
  RunImagePass(state, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_ImagePass)->Apply(SceneThreadArgs)->UseRealTime()->Unit(benchmark::kMillisecond);

// The image pass's own Embree queries replayed with nothing between them: what Embree spends on
// exactly the rays the pass asks for (Intersect without its refinement, IntersectAll with its
// hit-collecting filter), one thread, by CPU time. Its rate over the raw rate is the most that
// BM_ImagePass's fraction_of_embree could reach if the tracer's own work (the dentin queries,
// refinement, shading, sampling, scores) cost nothing: the pass's rays start inside nested
// closed meshes and its shadow rays collect every crossing, which raw rays from outside do not.
struct ReplayRecord {
  double replay_rays_per_cpu_s, image_rays_per_cpu_s, raw_rays_per_cpu_s;
};
std::map<int, std::vector<ReplayRecord>>& ReplayRecords() {
  static std::map<int, std::vector<ReplayRecord>> records;
  return records;
}

void BM_ReplayedRays(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const BenchScene& s = GetScene(teeth);
  EmbreeScene* embree = s.tracer->mutable_embree();
  const RenderOptions options = BenchOptions(1);
  // The pass once with the log, then unlogged for its own rate in this invocation.
  EmbreeScene::RayLog log;
  embree->set_ray_log(&log);
  RenderStats logged;
  s.tracer->RenderRadiance(0, 0, options, &logged);
  embree->set_ray_log(nullptr);
  if (log.rays.size() != logged.rays) {
    state.SkipWithError("RenderStats::rays does not count the pass's Embree queries");
    return;
  }
  PassTotals image;
  while (image.cpu_seconds < 0.3) {
    const double cpu_start = ProcessCpuSeconds();
    RenderStats stats;
    benchmark::DoNotOptimize(s.tracer->RenderRadiance(0, 0, options, &stats).data());
    image.cpu_seconds += ProcessCpuSeconds() - cpu_start;
    image.Add(stats);
  }
  TraceRawBatch(teeth, 1);
  RawBatch raw = MeasureEmbreeRaw(teeth, 1, 0.1);
  // The two kinds apart: nearest hits (camera rays, flights to the next surface) and the shadow
  // segments' gathering queries, each timed on its own.
  std::vector<EmbreeScene::LoggedRay> nearest, gathering;
  int capacity = 1;
  for (const EmbreeScene::LoggedRay& r : log.rays) {
    (r.capacity == 0 ? nearest : gathering).push_back(r);
    capacity = std::max(capacity, r.capacity);
  }
  std::vector<EmbreeScene::RawHit> hits(capacity);
  uint64_t replayed = 0, found = 0, crossings = 0;
  double cpu_seconds = 0, nearest_seconds = 0, gathering_seconds = 0;
  for (auto _ : state) {
    const double cpu_start = ProcessCpuSeconds();
    for (const EmbreeScene::LoggedRay& r : nearest) {
      EmbreeScene::RawHit hit;
      found += embree->IntersectUnrefined(r.origin, r.dir, r.t_min, r.t_max, &hit);
    }
    const double cpu_middle = ProcessCpuSeconds();
    for (const EmbreeScene::LoggedRay& r : gathering) {
      const int n =
          embree->IntersectAll(r.origin, r.dir, r.t_min, r.t_max, hits.data(), r.capacity);
      crossings += n < 0 ? r.capacity : n;
    }
    const double cpu_end = ProcessCpuSeconds();
    nearest_seconds += cpu_middle - cpu_start;
    gathering_seconds += cpu_end - cpu_middle;
    cpu_seconds += cpu_end - cpu_start;
    replayed += log.rays.size();
  }
  const double passes = static_cast<double>(replayed) / log.rays.size();
  state.counters["nearest_Mrays/cpu_s"] = nearest.size() * passes / nearest_seconds * 1e-6;
  state.counters["gathering_Mrays/cpu_s"] = gathering.size() * passes / gathering_seconds * 1e-6;
  state.counters["gathering_share"] = static_cast<double>(gathering.size()) / log.rays.size();
  state.counters["crossings/gathering"] = crossings / (gathering.size() * passes);
  benchmark::DoNotOptimize(found);
  raw.Merge(MeasureEmbreeRaw(teeth, 1, 0.1));
  const ReplayRecord record{replayed / cpu_seconds, image.rays / image.cpu_seconds,
                            raw.RaysPerCpuSecond()};
  ReplayRecords()[teeth].push_back(record);
  state.counters["replay_Mrays/cpu_s"] = record.replay_rays_per_cpu_s * 1e-6;
  state.counters["image_Mrays/cpu_s"] = record.image_rays_per_cpu_s * 1e-6;
  state.counters["embree_Mrays/cpu_s"] = record.raw_rays_per_cpu_s * 1e-6;
  state.counters["ceiling"] = record.replay_rays_per_cpu_s / record.raw_rays_per_cpu_s;
  state.counters["image_share_in_embree"] =
      record.image_rays_per_cpu_s / record.replay_rays_per_cpu_s;
  state.counters["rays/pass"] = static_cast<double>(log.rays.size());
}
BENCHMARK(BM_ReplayedRays)->Arg(1)->Arg(14)->UseRealTime()->Unit(benchmark::kMillisecond);

// Wall-clock scaling with threads where a user sees it: one 128x96 photo of the incisor.
void BM_CaptureImagePass(benchmark::State& state) {
  RunCaptureImagePass(state, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_CaptureImagePass)
    ->Apply([](benchmark::internal::Benchmark* b) {
      for (int threads : ThreadCounts()) b->Arg(threads);
    })
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The closest-point query of the sigmoid blend (EmbreeScene::ClosestDentinPoint, radius 8 s)
// that the tracer runs at every scattering vertex inside a tooth; RenderStats::rays does not
// count it. Points uniform in tooth 0's enamel bounding box, one thread. The tracer answers
// these from its candidate grids: the first iteration fills the points' cells, so the rate is
// that of queries in filled cells (the fills show in the image pass).
void BM_DentinPointQuery(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const BenchScene& s = GetScene(teeth);
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& p : s.scene.teeth[0].enamel_mesh.positions) box.extend(p);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> points(4096);
  for (Eigen::Vector3d& p : points) {
    p = box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
  }
  const double radius = 8.0 * s.scene.render.blend_scale;
  uint64_t queries = 0, found = 0;
  double seconds = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (const Eigen::Vector3d& p : points) {
      DentinClosestPoint c;
      found += s.tracer->embree().ClosestDentinPoint(0, p, radius, &c);
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    queries += points.size();
  }
  state.counters["queries/s"] = queries / seconds;
  state.counters["found_fraction"] = double(found) / queries;
  // What the queries did, counted in one untimed pass over the same points.
  DentinQueryCounts counts;
  for (const Eigen::Vector3d& p : points) {
    DentinClosestPoint c;
    s.tracer->embree().ClosestDentinPoint(0, p, radius, &c, &counts);
  }
  state.counters["callbacks/query"] = double(counts.callbacks) / counts.queries;
  state.counters["bound_rejects"] = double(counts.rejected_by_bound) / counts.callbacks;
}
BENCHMARK(BM_DentinPointQuery)->Arg(1)->Arg(14)->UseRealTime()->Unit(benchmark::kMillisecond);

// What a fit pays per evaluation point that moves the dentin: every tooth's blend weights set
// anew (the deformed mesh, its distance bounds, Embree's commits, the candidate grid emptied),
// BATCH 1 with one commit of the scene as SceneEvaluator::SetUnconstrained does, 0 one tooth at a
// time (a commit per tooth); the time is per move of every tooth. The grids' refills show in the
// next passes.
void BM_SetDentinWeights(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const bool batch = state.range(1) != 0;
  const BenchScene& s = GetScene(teeth);
  EmbreeScene* embree = s.tracer->mutable_embree();
  int step = 0;
  for (auto _ : state) {
    const double w = 0.01 * (++step % 2);
    std::vector<std::pair<int, Eigen::Vector3d>> moves;
    for (int t = 0; t < teeth; ++t) {
      moves.emplace_back(t, s.scene.teeth[t].dentin_weights + Eigen::Vector3d::Constant(w));
    }
    if (batch) {
      embree->SetDentinWeights(moves);
    } else {
      for (const auto& [t, weights] : moves) embree->SetDentinWeights(t, weights);
    }
  }
  for (int t = 0; t < teeth; ++t) embree->SetDentinWeights(t, s.scene.teeth[t].dentin_weights);
}
BENCHMARK(BM_SetDentinWeights)
    ->Args({1, 1})
    ->Args({14, 0})
    ->Args({14, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void PrintSummary() {
  std::printf(
      "\nImage pass vs Embree's raw incoherent rtcIntersect1 (%dx%d, %d spp). The raw rate is "
      "measured in each invocation of BM_ImagePass,\njust before and after its passes (same "
      "scene, same threads); ratio = by wall time, ratio_cpu = by process CPU time. Medians over "
      "n invocations.\n",
      kWidth, kHeight, kSpp);
  std::printf("%-6s %7s %3s %14s %14s %14s %14s %8s %10s\n", "teeth", "threads", "n",
              "embree_Mrays/s", "embree_M/cpu_s", "image_Mpaths/s", "image_Mrays/s", "ratio",
              "ratio_cpu");
  for (const auto& [key, r] : Results()) {
    const auto& [kind, teeth, threads] = key;
    if (kind != "image" && kind != "capture") continue;
    if (kind == "capture") continue;  // its own table below
    std::printf(
        "%-6d %7d %3d %14.3f %14.3f %14.4f %14.3f %8.3f %10.3f\n", teeth, threads, r.invocations(),
        r.MedianOf([](const PassTotals&, const RawBatch& e) { return e.RaysPerSecond() * 1e-6; }),
        r.MedianOf(
            [](const PassTotals&, const RawBatch& e) { return e.RaysPerCpuSecond() * 1e-6; }),
        r.MedianOf([](const PassTotals& p, const RawBatch&) { return p.MpathsPerSecond(); }),
        r.MedianOf([](const PassTotals& p, const RawBatch&) { return p.MraysPerSecond(); }),
        r.MedianOf([](const PassTotals& p, const RawBatch& e) {
          return p.MraysPerSecond() * 1e6 / e.RaysPerSecond();
        }),
        r.MedianOf([](const PassTotals& p, const RawBatch& e) {
          return p.MraysPerCpuSecond() * 1e6 / e.RaysPerCpuSecond();
        }));
  }
  // The ceiling of the ratio: the pass's own rays replayed (BM_ReplayedRays), and what the
  // tracer's work per ray beside Embree's may cost for the pass to reach 0.6 of the raw rate.
  if (!ReplayRecords().empty()) {
    std::printf(
        "\nThe image pass's own rays replayed with bare Embree (BM_ReplayedRays, one thread, CPU "
        "time; medians over n invocations)\n%-6s %3s %14s %14s %14s %8s %8s %13s %13s %15s\n",
        "teeth", "n", "embree_Mrays/s", "replay_Mrays/s", "image_Mrays/s", "ceiling", "ratio",
        "replay_ns/ray", "tracer_ns/ray", "budget_ns@0.6");
    for (const auto& [teeth, records] : ReplayRecords()) {
      const auto median = [&](auto f) {
        std::vector<double> v;
        for (const ReplayRecord& r : records) v.push_back(f(r));
        return Median(v);
      };
      const double raw = median([](const ReplayRecord& r) { return r.raw_rays_per_cpu_s; });
      const double replay = median([](const ReplayRecord& r) { return r.replay_rays_per_cpu_s; });
      const double image = median([](const ReplayRecord& r) { return r.image_rays_per_cpu_s; });
      std::printf("%-6d %3zu %14.3f %14.3f %14.3f %8.3f %8.3f %13.1f %13.1f %15.1f\n", teeth,
                  records.size(), raw * 1e-6, replay * 1e-6, image * 1e-6, replay / raw,
                  image / raw, 1e9 / replay, 1e9 / image - 1e9 / replay,
                  1e9 / (0.6 * raw) - 1e9 / replay);
    }
  }
  // Thread scaling of the 128x96 incisor photo against one thread, and Embree's own scaling on
  // the same scene measured in the same invocations (the machine's ceiling).
  const auto one = Results().find(ResultKey{"capture", 1, 1});
  if (one == Results().end()) return;
  const auto paths = [](const PassTotals& p, const RawBatch&) { return p.MpathsPerSecond(); };
  const auto raw = [](const PassTotals&, const RawBatch& e) { return e.RaysPerSecond() * 1e-6; };
  const double base = one->second.MedianOf(paths), base_raw = one->second.MedianOf(raw);
  std::printf(
      "\nThread scaling, incisor at %dx%d, %d spp (BM_CaptureImagePass; medians over n "
      "invocations)\n%7s %3s %14s %10s %16s %10s\n",
      kCaptureWidth, kCaptureHeight, kSpp, "threads", "n", "image_Mpaths/s", "speedup",
      "embree_Mrays/s", "speedup");
  for (const auto& [key, r] : Results()) {
    const auto& [kind, teeth, threads] = key;
    if (kind != "capture") continue;
    std::printf("%7d %3d %14.4f %10.3f %16.3f %10.3f\n", threads, r.invocations(),
                r.MedianOf(paths), r.MedianOf(paths) / base, r.MedianOf(raw),
                r.MedianOf(raw) / base_raw);
  }
}

}  // namespace
}  // namespace bench
}  // namespace ivory

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  ivory::bench::PrintSummary();
  benchmark::Shutdown();
  return 0;
}
