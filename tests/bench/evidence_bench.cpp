// SPDX-License-Identifier: Apache-2.0
// Speed of the image-evidence stage on the synthetic 5-camera 320x240 rig
// (tests/tracker/evidence/synthetic_scene.h): silhouettes, voxels, blob fit and
// the whole stage, plus the per-frame time distribution (p50/p99/max) over a
// 32-frame sequence. `evidence_bench --frames=N` skips Google Benchmark and just
// runs N whole-stage frames (for valgrind --tool=callgrind).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "../tracker/evidence/synthetic_scene.h"
#include "pirouette/evidence/evidence.h"

using namespace pirouette;
using namespace pirouette::evidence;
using namespace pirouette::evidence::testing;

namespace {

constexpr int kFrames = 32;

struct Fixture {
	common::Rig rig = makeRig(5);
	AppearanceModel model;
	std::vector<Frame> frames;
	std::vector<std::vector<ImageView>> views;
	std::vector<std::array<BlobMixture, 3>> cands;
	Frame empty;
	std::vector<Frame> learn; // empty scenes, independent noise

	Fixture()
	{
		Renderer renderer(rig);
		if (!model.init(makeShapes(renderer.parts(), 0.02f), kBones).isOk())
			std::abort();
		BoneFrame bones[kBones];
		poseBones(motion(0), bones);
		RenderOptions o;
		o.subject = false;
		o.noiseSigma = 3.f;
		renderer.render(bones, o, empty);
		learn.resize(8);
		for (int i = 0; i < 8; i++) {
			o.seed = uint64_t(1000 + i);
			renderer.render(bones, o, learn[size_t(i)]);
		}
		frames.resize(kFrames);
		for (int f = 0; f < kFrames; f++) {
			poseBones(motion(f), bones);
			RenderOptions so;
			so.noiseSigma = 3.f;
			so.seed = uint64_t(f + 1);
			renderer.render(bones, so, frames[size_t(f)]);
			views.push_back(frames[size_t(f)].views());
			// Candidates: last pose, and two "VLMM predictions".
			std::array<BlobMixture, 3> c;
			for (int k = 0; k < 3; k++) {
				PoseParams p = motion(f - 1);
				p.phase = std::fmod(p.phase + 0.03f * float(k) + 1.f, 1.f);
				poseBones(p, bones);
				model.generate(bones, c[size_t(k)]);
			}
			cands.push_back(c);
		}
	}

	std::unique_ptr<EvidenceStage> makeStage(int candidates) const
	{
		(void)candidates;
		auto stage = std::make_unique<EvidenceStage>();
		EvidenceConfig cfg;
		cfg.silhouette.learnFrames = int(learn.size());
		if (!stage->init(rig, model.blobCount(), cfg).isOk())
			std::abort();
		EvidenceOutput out;
		for (const Frame &l : learn) {
			const std::vector<ImageView> e = l.views();
			stage->step(e, {}, out);
		}
		return stage;
	}
};

Fixture &fixture()
{
	static Fixture f;
	return f;
}

void BM_Silhouettes5(benchmark::State &state)
{
	Fixture &fx = fixture();
	std::vector<BackgroundModel> bg(5);
	std::vector<uint8_t> mask(320 * 240);
	SilhouetteConfig cfg;
	cfg.learnFrames = int(fx.learn.size());
	for (int c = 0; c < 5; c++) {
		bg[size_t(c)].init(320, 240, cfg);
		for (const Frame &l : fx.learn)
			bg[size_t(c)].step(l.views()[size_t(c)], mask.data());
	}
	int f = 0;
	for (auto _ : state) {
		for (int c = 0; c < 5; c++)
			benchmark::DoNotOptimize(bg[size_t(c)].step(fx.views[size_t(f)][size_t(c)], mask.data()));
		f = (f + 1) % kFrames;
	}
}
BENCHMARK(BM_Silhouettes5)->Unit(benchmark::kMillisecond);

void BM_Voxels5(benchmark::State &state)
{
	Fixture &fx = fixture();
	VoxelCarver carver;
	if (!carver.init(fx.rig, VoxelConfig{}).isOk())
		std::abort();
	VoxelSet set;
	carver.initOutput(set);
	int f = 0;
	double voxels = 0, points = 0;
	for (auto _ : state) {
		const uint8_t *masks[5];
		for (int c = 0; c < 5; c++)
			masks[c] = fx.frames[size_t(f)].mask[size_t(c)].data();
		carver.step(masks, fx.views[size_t(f)], set);
		voxels += set.count;
		points += set.fit.count;
		f = (f + 1) % kFrames;
	}
	state.counters["voxels"] = voxels / double(state.iterations());
	state.counters["fit_points"] = points / double(state.iterations());
}
BENCHMARK(BM_Voxels5)->Unit(benchmark::kMillisecond);

void BM_Fit(benchmark::State &state)
{
	Fixture &fx = fixture();
	const int candidates = int(state.range(0));
	VoxelCarver carver;
	carver.init(fx.rig, VoxelConfig{});
	std::vector<VoxelSet> sets(kFrames);
	for (int f = 0; f < kFrames; f++) {
		carver.initOutput(sets[size_t(f)]);
		const uint8_t *masks[5];
		for (int c = 0; c < 5; c++)
			masks[c] = fx.frames[size_t(f)].mask[size_t(c)].data();
		carver.step(masks, fx.views[size_t(f)], sets[size_t(f)]);
	}
	BlobFitter fitter;
	fitter.init(sets[0].fit.capacity, FitConfig{});
	FitResult r;
	int f = 0;
	for (auto _ : state) {
		fitter.fit(sets[size_t(f)].fit, { fx.cands[size_t(f)].data(), size_t(candidates) }, r);
		benchmark::DoNotOptimize(r.quality);
		f = (f + 1) % kFrames;
	}
}
BENCHMARK(BM_Fit)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

// The whole stage per frame set: 5 silhouettes + voxels + fit (3 candidates).
void BM_WholeStage(benchmark::State &state)
{
	Fixture &fx = fixture();
	const int candidates = int(state.range(0));
	std::unique_ptr<EvidenceStage> stage = fx.makeStage(candidates);
	EvidenceOutput out;
	std::vector<double> ms;
	ms.reserve(1 << 16);
	int f = 0, tracking = 0;
	for (auto _ : state) {
		const auto t0 = std::chrono::steady_clock::now();
		stage->step(fx.views[size_t(f)], { fx.cands[size_t(f)].data(), size_t(candidates) }, out);
		const auto t1 = std::chrono::steady_clock::now();
		if (ms.size() < ms.capacity())
			ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
		tracking += out.state == EvidenceState::Tracking;
		f = (f + 1) % kFrames;
	}
	std::sort(ms.begin(), ms.end());
	if (!ms.empty()) {
		state.counters["p50_ms"] = ms[ms.size() / 2];
		state.counters["p99_ms"] = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
		state.counters["max_ms"] = ms.back();
	}
	state.counters["tracking"] = double(tracking) / double(state.iterations());
}
BENCHMARK(BM_WholeStage)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

int runFrames(int n)
{
	Fixture &fx = fixture();
	std::unique_ptr<EvidenceStage> stage = fx.makeStage(3);
	EvidenceOutput out;
	std::vector<double> ms;
	int tracking = 0;
	for (int i = 0; i < n; i++) {
		const int f = i % kFrames;
		const auto t0 = std::chrono::steady_clock::now();
		stage->step(fx.views[size_t(f)], { fx.cands[size_t(f)].data(), 3 }, out);
		const auto t1 = std::chrono::steady_clock::now();
		ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
		tracking += out.state == EvidenceState::Tracking;
		if (i < 3)
			std::printf("frame %d: %.3f ms, %d voxels, %d fit points, fg %.3f %.3f %.3f %.3f %.3f, cells %u\n", i,
				    ms.back(), out.voxels, out.fitPoints, double(out.foreground[0]), double(out.foreground[1]),
				    double(out.foreground[2]), double(out.foreground[3]), double(out.foreground[4]),
				    stage->carver().stats().cellsTested);
	}
	std::sort(ms.begin(), ms.end());
	std::printf("%d frames (3 candidates): p50 %.3f ms, p99 %.3f ms, max %.3f ms, tracking %d\n", n,
		    ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 99 / 100)], ms.back(), tracking);
	return 0;
}

} // namespace

int main(int argc, char **argv)
{
	for (int i = 1; i < argc; i++)
		if (std::strncmp(argv[i], "--frames=", 9) == 0)
			return runFrames(std::max(1, std::atoi(argv[i] + 9)));
	benchmark::Initialize(&argc, argv);
	if (benchmark::ReportUnrecognizedArguments(argc, argv))
		return 1;
	benchmark::RunSpecifiedBenchmarks();
	benchmark::Shutdown();
	return 0;
}
