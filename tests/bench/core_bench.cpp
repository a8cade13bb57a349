// SPDX-License-Identifier: Apache-2.0
// Per-frame cost of the tracker core: predict + blob-KL likelihood + resample,
// against the particle count (100 ... 2000) and the latent dimension, at the
// paper's jumping-jack sizes (M = 100 pseudo-inputs, K = 15 prototypes, 41
// features, 15 blobs on the 19-DOF body). The model is synthetic (a trained
// one has the same sizes and the same cost). docs/results.md quotes it.
#include <array>

#include <benchmark/benchmark.h>

#include "pirouette/core/blob_scorer.h"
#include "pirouette/core/model_adapter.h"
#include "pirouette/core/particle_filter.h"

#include "../tracker/core/synthetic_model.h"

using namespace pirouette;
using namespace pirouette::core;

namespace {

struct Setup {
	coretest::SyntheticModel sm;
	body::BodyModelF body = body::defaultBodyModel().cast<float>();
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes{};
	evidence::AppearanceModel appearance;
	evidence::BlobMixture observed;
	BlobKlScorer scorer;

	Setup(int q, int M, int K) : sm(q, M, K)
	{
		const int n = defaultBlobShapes(body, shapes);
		(void)appearance.init({ shapes.data(), size_t(n) }, body::kNumSegments);
		body::Pose<float> p;
		p.rootPos = Eigen::Vector3f(0.f, 1000.f, 0.f);
		std::array<body::BoneFrame<float>, body::kNumSegments> bones;
		body::boneFrames(body, p, bones);
		std::array<evidence::BoneFrame, body::kNumSegments> eb;
		for (int i = 0; i < body::kNumSegments; ++i) {
			eb[i].rotation = bones[i].rotation;
			eb[i].origin = bones[i].origin;
		}
		appearance.generate(eb, observed);
		(void)scorer.init(body, appearance);
		scorer.setEvidence(observed);
	}
};

void BM_Frame(benchmark::State &state)
{
	const int particles = int(state.range(0));
	const int q = int(state.range(1));
	Setup s(q, 100, 15);
	FilterConfig c;
	c.particles = particles;
	LatentParticleFilter pf;
	if (!pf.init(s.sm.model, c)) {
		state.SkipWithError("init failed");
		return;
	}
	for (auto _ : state) {
		(void)pf.predict();
		(void)pf.update(s.scorer);
		benchmark::DoNotOptimize(pf.estimate().confidence);
	}
	state.counters["us_per_frame"] = benchmark::Counter(double(state.iterations()) * 1e-6,
							    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
	state.counters["ns_per_particle"] =
		benchmark::Counter(double(state.iterations()) * particles * 1e-9,
				   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_PredictOnly(benchmark::State &state)
{
	Setup s(3, 100, 15);
	FilterConfig c;
	c.particles = int(state.range(0));
	LatentParticleFilter pf;
	(void)pf.init(s.sm.model, c);
	for (auto _ : state)
		(void)pf.predict();
}

void BM_ScoreOnly(benchmark::State &state)
{
	Setup s(3, 100, 15);
	FilterConfig c;
	c.particles = int(state.range(0));
	LatentParticleFilter pf;
	(void)pf.init(s.sm.model, c);
	(void)pf.predict();
	std::vector<float> d(size_t(c.particles));
	for (auto _ : state)
		(void)s.scorer.score(pf.poses(), d.data());
}

} // namespace

BENCHMARK(BM_Frame)
	->ArgsProduct({ { 100, 200, 500, 1000, 2000 }, { 3 } })
	->ArgsProduct({ { 500 }, { 2, 5, 8 } })
	->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictOnly)->Arg(500)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScoreOnly)->Arg(500)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
