// Cost of the gradient pass (analytic per-path scores, ARCHITECTURE.md §5, §8): against the image
// pass on the same scene, against the texture resolution (scores are sparse, so the cost must not
// grow with texels a path does not touch), and per path and per Embree query on one tooth and
// on the 14-tooth jaw.
//
//   BM_ImagePass/TEETH/THREADS     RenderRadiance, the reference of the gradient/image ratio
//   BM_GradientPass/TEETH/THREADS  RenderGradient with the adjoint 1/M on every pixel
//   BM_GradientTexture/N/THREADS   one tooth with an N x N absorption texture of 0.95, each pass
//                                  paired with one of the constant absorption 0.95 (same paths)
// A summary follows the benchmark output.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>

#include "bench/bench_scenes.h"

namespace ivory {
namespace bench {
namespace {

void SceneThreadArgs(benchmark::internal::Benchmark* b) {
  for (int teeth : {1, 14}) {
    for (int threads : ThreadCounts()) b->Args({teeth, threads});
  }
}

// One gradient pass of a scene, with the adjoint 1/M on every pixel (ρ's 2 (C − Cref)/M
// replaced by a constant: every pixel active, no dependence on C).
class GradientPass {
 public:
  GradientPass(const BenchScene& s, int threads,
               const GradientPassOptions& gradient_options = GradientPassOptions())
      : s_(s),
        options_(BenchOptions(threads)),
        gradient_options_(gradient_options),
        adjoint_(size_t(s.scene.cameras[0].width) * s.scene.cameras[0].height,
                 Rgb::Constant(1.0 / (3.0 * s.scene.cameras[0].width * s.scene.cameras[0].height))),
        gradient_(s.layout.size(), 0.0) {}
  RenderStats operator()() {
    std::fill(gradient_.begin(), gradient_.end(), 0.0);
    RenderStats stats;
    s_.tracer->RenderGradient(0, 0, adjoint_, s_.layout, options_, gradient_options_, &gradient_,
                              &stats);
    benchmark::DoNotOptimize(gradient_.data());
    return stats;
  }

 private:
  const BenchScene& s_;
  const RenderOptions options_;
  const GradientPassOptions gradient_options_;
  const std::vector<Rgb> adjoint_;
  std::vector<double> gradient_;
};

void BM_ImagePass(benchmark::State& state) {
  RunImagePass(state, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_ImagePass)->Apply(SceneThreadArgs)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_GradientPass(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  GradientPass pass(GetScene(teeth), threads);
  RunPass(state, ResultKey{"gradient", teeth, threads}, teeth, threads, pass);
}
BENCHMARK(BM_GradientPass)->Apply(SceneThreadArgs)->UseRealTime()->Unit(benchmark::kMillisecond);

// The same pass without the dentin interface term (the biased estimator before issue 13): what
// the term costs.
void BM_GradientPassWithoutInterfaceTerm(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  GradientPassOptions without;
  without.dentin_interface_term = false;
  GradientPass pass(GetScene(teeth), threads, without);
  RunPass(state, ResultKey{"gradient_without_interface", teeth, threads}, teeth, threads, pass);
}
BENCHMARK(BM_GradientPassWithoutInterfaceTerm)
    ->Apply(SceneThreadArgs)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void TextureArgs(benchmark::internal::Benchmark* b) {
  for (int threads : ThreadCounts()) {
    for (int n : {8, 32, 128, 256}) b->Args({n, threads});
  }
}

// Each iteration runs the textured pass and the constant-absorption pass back to back (in
// alternating order), so that their ratio is paired against the load of a shared machine.
void BM_GradientTexture(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const BenchScene& textured = GetScene(1, n);
  GradientPass pass(textured, threads);
  GradientPass constant(GetScene(1, kConstantAbsorption), threads);
  PassTotals t, c;
  auto run = [](GradientPass& p, PassTotals* totals) {
    const double cpu_start = ProcessCpuSeconds();
    totals->Add(p());
    totals->cpu_seconds += ProcessCpuSeconds() - cpu_start;
  };
  bool textured_first = true;
  for (auto _ : state) {
    if (textured_first) {
      run(pass, &t);
      run(constant, &c);
    } else {
      run(constant, &c);
      run(pass, &t);
    }
    textured_first = !textured_first;
  }
  state.counters["Mpaths/s"] = t.MpathsPerSecond();
  state.counters["rays/path"] = t.RaysPerPath();
  state.counters["parameters"] = textured.layout.size();
  state.counters["wall_vs_constant"] = t.seconds / c.seconds;
  state.counters["cpu_vs_constant"] = t.cpu_seconds / c.cpu_seconds;
  // Same index in both: invocation i of the textured pass is paired with invocation i here.
  Results()[ResultKey{"texture", n, threads}].Add(t, RawBatch());
  Results()[ResultKey{"texture_constant", n, threads}].Add(c, RawBatch());
}
BENCHMARK(BM_GradientTexture)->Apply(TextureArgs)->UseRealTime()->Unit(benchmark::kMillisecond);

// "a / b" of two figures, or "-" when b is missing.
std::string Ratio(double a, double b, const char* format = "%.3f") {
  if (!(b > 0)) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), format, a / b);
  return text;
}

// Efficiency of the dentin-weight derivative against the interface term's continuation: per
// invocation, gradient passes of one scene with 8 independent seeds; the sample variance of
// each dentin weight's derivative times the wall time per pass (lower is better: the variance a
// second of passes leaves). Arguments: teeth, P, the interface term's continuation probability
// in percent (GradientPassOptions::interface_continuation_probability = P/100). P = 0 is the
// pass without the interface term (biased: for the cost).
struct EfficiencyEntry {
  double seconds_per_pass = 0;
  Eigen::VectorXd variance;
};
using EfficiencyKey = std::pair<int, int>;  // teeth, P
std::map<EfficiencyKey, std::vector<EfficiencyEntry>>& EfficiencyResults() {
  static std::map<EfficiencyKey, std::vector<EfficiencyEntry>> results;
  return results;
}

void BM_DentinWeightEfficiency(benchmark::State& state) {
  const int teeth = static_cast<int>(state.range(0));
  const int percent = static_cast<int>(state.range(1));
  const BenchScene& s = GetScene(teeth);
  GradientPassOptions gradient_options;
  gradient_options.dentin_interface_term = percent > 0;
  gradient_options.interface_continuation_probability = percent / 100.0;
  RenderOptions options = BenchOptions(AllThreads());
  const Camera& camera = s.scene.cameras[0];
  const size_t n = size_t(camera.width) * camera.height;
  const std::vector<Rgb> adjoint(n, Rgb::Constant(1.0 / (3.0 * n)));
  std::vector<int> weights;  // every tooth's dentin weights
  for (int t = 0; t < teeth; ++t) {
    for (int k = 0; k < 3; ++k) weights.push_back(s.layout.ToothDentinWeights(t) + k);
  }
  constexpr int kSeeds = 8;
  EfficiencyEntry entry;
  const int m = static_cast<int>(weights.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m), sum2 = Eigen::VectorXd::Zero(m);
  int passes = 0;
  // Fresh seeds in every invocation (repetitions would otherwise repeat the same passes).
  static std::map<EfficiencyKey, uint64_t> next_seed;
  uint64_t& seed = next_seed.emplace(EfficiencyKey{teeth, percent}, 1).first->second;
  for (auto _ : state) {
    for (int k = 0; k < kSeeds; ++k) {
      options.seed = seed++;
      std::vector<double> g(s.layout.size(), 0.0);
      RenderStats stats;
      s.tracer->RenderGradient(0, 0, adjoint, s.layout, options, gradient_options, &g, &stats);
      for (int i = 0; i < m; ++i) {
        sum[i] += g[weights[i]];
        sum2[i] += g[weights[i]] * g[weights[i]];
      }
      entry.seconds_per_pass += stats.seconds;
      ++passes;
    }
  }
  entry.seconds_per_pass /= passes;
  entry.variance = (sum2 - sum.cwiseProduct(sum) / passes) / (passes - 1);
  EfficiencyResults()[EfficiencyKey{teeth, percent}].push_back(entry);
  state.counters["ms/pass"] = entry.seconds_per_pass * 1e3;
  state.counters["var_x_s"] = entry.variance.mean() * entry.seconds_per_pass;
}
void EfficiencyArgs(benchmark::internal::Benchmark* b) {
  for (int teeth : {1, 14}) {
    for (int percent : {100, 50, 25, 10, 0}) b->Args({teeth, percent});
  }
}
BENCHMARK(BM_DentinWeightEfficiency)
    ->Apply(EfficiencyArgs)
    ->Iterations(8)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void PrintEfficiency() {
  if (EfficiencyResults().empty()) return;
  std::printf(
      "\nDentin-weight derivatives vs the interface term's continuation probability P (%dx%d, %d "
      "spp, every "
      "core; sample variances over all seeds of all invocations' passes; sd w0..w2: tooth 0's, "
      "var x s: the variance averaged over every tooth's weights x wall seconds per pass, lower is "
      "better, "
      "relative to P = 100; P = 0: no interface term, biased)\n%5s %5s %9s %12s %12s %12s "
      "%12s\n",
      kWidth, kHeight, kSpp, "teeth", "P", "ms/pass", "sd w0", "sd w1", "sd w2", "var x s rel.");
  auto pooled = [](const std::vector<EfficiencyEntry>& v) {
    EfficiencyEntry e;
    e.variance = Eigen::VectorXd::Zero(v.front().variance.size());
    for (const EfficiencyEntry& x : v) {
      e.seconds_per_pass += x.seconds_per_pass / v.size();
      e.variance += x.variance / v.size();
    }
    return e;
  };
  for (auto it = EfficiencyResults().rbegin(); it != EfficiencyResults().rend(); ++it) {
    const auto& [teeth, percent] = it->first;
    const auto base = EfficiencyResults().find(EfficiencyKey{teeth, 100});
    const EfficiencyEntry e = pooled(it->second);
    double rel = 0;
    if (base != EfficiencyResults().end()) {
      const EfficiencyEntry b = pooled(base->second);
      rel = (e.variance.mean() * e.seconds_per_pass) / (b.variance.mean() * b.seconds_per_pass);
    }
    std::printf("%5d %5d %9.1f %12.3g %12.3g %12.3g %12.3f\n", teeth, percent,
                e.seconds_per_pass * 1e3, std::sqrt(e.variance[0]), std::sqrt(e.variance[1]),
                std::sqrt(e.variance[2]), rel);
  }
}

double PassMs(const PassTotals& p, const RawBatch&) { return p.SecondsPerPass() * 1e3; }
double PassCpuMs(const PassTotals& p, const RawBatch&) { return p.cpu_seconds / p.calls * 1e3; }

void PrintSummary() {
  std::printf(
      "\nGradient pass vs image pass (%dx%d, %d spp). Medians over n invocations; *_ms: wall time "
      "per pass; *_cpu_ms: process CPU time per pass;\nus/path and ns/ray: CPU time per camera "
      "path and per Embree query of ours (gradient pass); embree_ns/ray: raw rtcIntersect1, CPU "
      "time\n",
      kWidth, kHeight, kSpp);
  std::printf("%-9s %-5s %7s %3s %9s %11s %8s %12s %15s %8s %9s %10s %9s %11s %13s\n", "interface",
              "teeth", "threads", "n", "image_ms", "gradient_ms", "grad/img", "image_cpu_ms",
              "gradient_cpu_ms", "grad/img", "Mpaths/s", "rays/path", "us/path", "grad_ns/ray",
              "embree_ns/ray");
  for (const auto& [key, g] : Results()) {
    const auto& [kind, teeth, threads] = key;
    if (kind != "gradient" && kind != "gradient_without_interface") continue;
    const auto it = Results().find(ResultKey{"image", teeth, threads});
    const Result image = it != Results().end() ? it->second : Result();
    const double image_ms = image.MedianOf(PassMs), image_cpu_ms = image.MedianOf(PassCpuMs);
    const double grad_ms = g.MedianOf(PassMs), grad_cpu_ms = g.MedianOf(PassCpuMs);
    std::printf(
        "%-9s %-5d %7d %3d %9s %11.1f %8s %12s %15.1f %8s %9.4f %10.2f %9.2f %11.1f %13.1f\n",
        kind == "gradient" ? "with" : "without", teeth, threads, g.invocations(),
        Ratio(image_ms, 1, "%.1f").c_str(), grad_ms, Ratio(grad_ms, image_ms).c_str(),
        Ratio(image_cpu_ms, 1, "%.1f").c_str(), grad_cpu_ms,
        Ratio(grad_cpu_ms, image_cpu_ms).c_str(),
        g.MedianOf([](const PassTotals& p, const RawBatch&) { return p.MpathsPerSecond(); }),
        g.MedianOf([](const PassTotals& p, const RawBatch&) { return p.RaysPerPath(); }),
        g.MedianOf([](const PassTotals& p, const RawBatch&) { return p.CpuMicrosecondsPerPath(); }),
        g.MedianOf([](const PassTotals& p, const RawBatch&) { return p.CpuNanosecondsPerRay(); }),
        g.MedianOf(
            [](const PassTotals&, const RawBatch& e) { return 1e9 / e.RaysPerCpuSecond(); }));
  }

  std::printf(
      "\nGradient pass vs absorption texture size (one tooth; each pass with the N x N texture is "
      "paired with one of the constant\nabsorption 0.95, same paths, run back to back; "
      "*_vs_constant = median over n invocations of textured time / constant time)\n");
  std::printf("%-5s %7s %3s %10s %11s %15s %9s %10s %16s %15s\n", "N", "threads", "n", "parameters",
              "gradient_ms", "gradient_cpu_ms", "Mpaths/s", "rays/path", "wall_vs_constant",
              "cpu_vs_constant");
  for (const auto& [key, t] : Results()) {
    const auto& [kind, n, threads] = key;
    if (kind != "texture") continue;
    const Result& c = Results()[ResultKey{"texture_constant", n, threads}];
    std::vector<double> wall, cpu;
    for (int i = 0; i < t.invocations() && i < c.invocations(); ++i) {
      wall.push_back(t.passes[i].seconds / c.passes[i].seconds);
      cpu.push_back(t.passes[i].cpu_seconds / c.passes[i].cpu_seconds);
    }
    std::printf(
        "%-5d %7d %3d %10d %11.1f %15.1f %9.4f %10.2f %16.3f %15.3f\n", n, threads, t.invocations(),
        GetScene(1, n).layout.size(), t.MedianOf(PassMs), t.MedianOf(PassCpuMs),
        t.MedianOf([](const PassTotals& p, const RawBatch&) { return p.MpathsPerSecond(); }),
        t.MedianOf([](const PassTotals& p, const RawBatch&) { return p.RaysPerPath(); }),
        Median(wall), Median(cpu));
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
  ivory::bench::PrintEfficiency();
  benchmark::Shutdown();
  return 0;
}
