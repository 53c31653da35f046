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
  GradientPass(const BenchScene& s, int threads)
      : s_(s),
        options_(BenchOptions(threads)),
        adjoint_(size_t(s.scene.cameras[0].width) * s.scene.cameras[0].height,
                 Rgb::Constant(1.0 / (3.0 * s.scene.cameras[0].width * s.scene.cameras[0].height))),
        gradient_(s.layout.size(), 0.0) {}
  RenderStats operator()() {
    std::fill(gradient_.begin(), gradient_.end(), 0.0);
    RenderStats stats;
    s_.tracer->RenderGradient(0, 0, adjoint_, s_.layout, options_, GradientPassOptions(),
                              &gradient_, &stats);
    benchmark::DoNotOptimize(gradient_.data());
    return stats;
  }

 private:
  const BenchScene& s_;
  const RenderOptions options_;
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

double PassMs(const PassTotals& p, const RawBatch&) { return p.SecondsPerPass() * 1e3; }
double PassCpuMs(const PassTotals& p, const RawBatch&) { return p.cpu_seconds / p.calls * 1e3; }

void PrintSummary() {
  std::printf(
      "\nGradient pass vs image pass (%dx%d, %d spp). Medians over n invocations; *_ms: wall time "
      "per pass; *_cpu_ms: process CPU time per pass;\nus/path and ns/ray: CPU time per camera "
      "path and per Embree query of ours (gradient pass); embree_ns/ray: raw rtcIntersect1, CPU "
      "time\n",
      kWidth, kHeight, kSpp);
  std::printf("%-5s %7s %3s %9s %11s %8s %12s %15s %8s %9s %10s %9s %11s %13s\n", "teeth",
              "threads", "n", "image_ms", "gradient_ms", "grad/img", "image_cpu_ms",
              "gradient_cpu_ms", "grad/img", "Mpaths/s", "rays/path", "us/path", "grad_ns/ray",
              "embree_ns/ray");
  for (const auto& [key, g] : Results()) {
    const auto& [kind, teeth, threads] = key;
    if (kind != "gradient") continue;
    const auto it = Results().find(ResultKey{"image", teeth, threads});
    const Result image = it != Results().end() ? it->second : Result();
    const double image_ms = image.MedianOf(PassMs), image_cpu_ms = image.MedianOf(PassCpuMs);
    const double grad_ms = g.MedianOf(PassMs), grad_cpu_ms = g.MedianOf(PassCpuMs);
    std::printf(
        "%-5d %7d %3d %9s %11.1f %8s %12s %15.1f %8s %9.4f %10.2f %9.2f %11.1f %13.1f\n", teeth,
        threads, g.invocations(), Ratio(image_ms, 1, "%.1f").c_str(), grad_ms,
        Ratio(grad_ms, image_ms).c_str(), Ratio(image_cpu_ms, 1, "%.1f").c_str(), grad_cpu_ms,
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
  benchmark::Shutdown();
  return 0;
}
